// The AGSP predictor's ROS shell: AntState -> token window -> PredictedDv, weights hot-swapped.
#include <agsp_msgs/AntState.h>
#include <agsp_msgs/LoadPolicy.h>
#include <agsp_msgs/PolicyUpdate.h>
#include <agsp_msgs/PredictedDv.h>
#include <agsp_msgs/params.h>
#include <agsp_msgs/validate.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>

#include <atomic>
#include <fstream>
#include <mutex>

#include "agsp_learner/env_adapter.h"
#include "agsp_learner/global_predictor.h"
#include "agsp_learner/predictor_feed.h"
#include "agsp_learner/trainer.h"
#include "agsp_leg_controller/background_loader.h"
#include "agsp_sim/ant_model.h"
#include "agsp_sim/ros/conversions.h"

namespace agsp::learner {

/// \brief Keeps the last seq_len tokens of the state stream and publishes one PredictedDv per
/// AntState (valid = false and zeros until trained weights are loaded).
///
/// Parameters: `~legs` (even >= 4), `~policy` (a run directory with policy.json + predictor,
/// optional), `~seq_len` (5; the loaded run's own value wins). Topics: `state` in,
/// `predicted_dv` out, `policy_update` (loads on a thread of its own and swaps a pointer;
/// the prediction path never waits), service `~load_policy`. The token of a state needs the
/// previous actions: AntState.last_action.
/// (It lives in agsp_learner because the token feed and the exported-predictor loader do.)
class PredictorNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    agsp::params::reportStartupErrors(getName(), [this] { setUp(); });
  }

  void setUp() {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    namespace P = agsp::params;
    legs_ = P::require<int>(pnh, "legs", "an even integer >= 4", [](const int& v) { return v >= 4 && v % 2 == 0; });
    seq_len_ = P::get<int>(pnh, "seq_len", 5, "an integer >= 1", [](const int& v) { return v >= 1; });
    sim::AntModelSpec spec;
    spec.legs = legs_;
    view_ = std::make_unique<leg_controller::ModuleView>(makeModuleView(sim::legLayout(spec)));
    const std::string policy = P::get<std::string>(pnh, "policy", "", "a run directory of an agsp run");
    if (!policy.empty()) {
      std::string why;
      if (!load(policy, &why)) throw std::runtime_error("~policy: " + why);
    }
    if (!feed_) feed_ = std::make_unique<PredictorFeed>(*view_, seq_len_, foot_force_);
    pub_ = nh.advertise<agsp_msgs::PredictedDv>("predicted_dv", 4);
    sub_ = nh.subscribe("state", 4, &PredictorNodelet::onState, this, ros::TransportHints().tcpNoDelay());
    loader_ = std::make_unique<leg_controller::BackgroundLoader>([this](const std::string& dir) {
      std::string why;
      if (!load(dir, &why)) NODELET_ERROR("predictor: policy update refused: %s", why.c_str());
    });
    update_sub_ = getMTNodeHandle().subscribe("policy_update", 2, &PredictorNodelet::onPolicyUpdate, this);
    load_srv_ = getMTPrivateNodeHandle().advertiseService("load_policy", &PredictorNodelet::onLoadPolicy, this);
    actions_.assign(2 * legs_, 0.0f);
  }

  bool load(const std::string& dir, std::string* why) {
    // The background loader and the service may load at once: one at a time, the later wins.
    std::lock_guard<std::mutex> serial(load_mutex_);
    try {
      const TrainConfig cfg = loadRunConfig(dir);
      if (cfg.method != "agsp") throw std::runtime_error(dir + " is a '" + cfg.method + "' run: no predictor");
      if (cfg.legs != legs_) throw std::runtime_error(dir + " has " + std::to_string(cfg.legs) + " legs, ~legs is " + std::to_string(legs_));
      // Its tokens need each module's provisional action before the prediction of the step,
      // which the ROS step (state -> prediction -> actions) does not carry.
      if (cfg.agsp_provisional_action)
        throw std::runtime_error(dir +
                                 "'s predictor needs the modules' provisional actions "
                                 "(agsp_provisional_action), which the ROS nodes do not publish; "
                                 "evaluate it with agsp_eval");
      PredictorFeed probe(*view_, cfg);
      std::shared_ptr<const GlobalPredictor> p = GlobalPredictor::fromRun(dir, cfg, probe.tokenDim());
      std::lock_guard<std::mutex> lock(swap_mutex_);
      if (cfg.agsp_seq_len != seq_len_ || cfg.agsp_foot_force != foot_force_ || !feed_) {
        seq_len_ = cfg.agsp_seq_len;
        foot_force_ = cfg.agsp_foot_force;
        next_feed_ = true;
      }
      std::atomic_store(&predictor_, p);
      return true;
    } catch (const std::exception& e) {
      *why = e.what();
      return false;
    }
  }

  void onState(const agsp_msgs::AntState::ConstPtr& m) {
    const std::string err = agsp::msgs::validate(*m, legs_);
    if (!err.empty()) {
      NODELET_ERROR_THROTTLE(1.0, "predictor: state rejected (%s)", err.c_str());
      return;
    }
    // The controllers share this process: an exception must not take them down with it. The
    // step gets no valid prediction (the modules act on zeros) and the next state starts a new
    // window.
    try {
      predict(m);
    } catch (const std::exception& e) {
      NODELET_ERROR_THROTTLE(1.0, "predictor: step %u failed (%s): no prediction", m->step,
                             e.what());
      running_ = false;
      auto out = boost::make_shared<agsp_msgs::PredictedDv>();
      out->header = m->header;
      out->episode = m->episode;
      out->step = m->step;
      out->valid = false;
      pub_.publish(out);
    }
  }

  void predict(const agsp_msgs::AntState::ConstPtr& m) {
    {
      std::lock_guard<std::mutex> lock(swap_mutex_);
      if (next_feed_) {
        feed_ = std::make_unique<PredictorFeed>(*view_, seq_len_, foot_force_);
        next_feed_ = false;
        running_ = false;
      }
    }
    if (feed_->footForce() && m->foot_force.size() != static_cast<std::size_t>(legs_)) {
      NODELET_ERROR_THROTTLE(
          1.0,
          "predictor: state rejected (this predictor's tokens need AntState.foot_force, "
          "%d values; got %zu)",
          legs_, m->foot_force.size());
      return;
    }
    sim::fromMsg(*m, &state_);
    const bool continues = running_ && m->episode == episode_ && m->step == step_ + 1;
    if (!continues) {
      feed_->start(state_);
      unknown_actions_ = 0;
    } else {
      if (!m->last_action.empty()) {
        view_->envToLegActions(m->last_action.data(), actions_.data());
      } else {
        // The actions that led here are unknown: zeros in this token (not the previous step's),
        // and no prediction while a window holds it.
        std::fill(actions_.begin(), actions_.end(), 0.0f);
        unknown_actions_ = feed_->seqLen();
        NODELET_WARN_THROTTLE(
            5.0,
            "predictor: AntState.last_action is empty; no prediction (valid = false) "
            "for the %d steps whose window holds those unknown actions",
            feed_->seqLen());
      }
      feed_->advance(actions_.data(), state_);
    }
    running_ = true;
    episode_ = m->episode;
    step_ = m->step;
    auto out = boost::make_shared<agsp_msgs::PredictedDv>();
    out->header = m->header;
    out->episode = m->episode;
    out->step = m->step;
    const bool actions_known = unknown_actions_ == 0;
    if (unknown_actions_ > 0) --unknown_actions_;
    const auto p = std::atomic_load(&predictor_);
    // A predictor swapped in after this state's feed was chosen may want other tokens: skip
    // one step (valid = false); the next state builds the matching feed. A non-finite
    // prediction throws in predictWorld and is answered by onState's handler.
    if (actions_known && p && p->ready() && p->accepts(*feed_)) {
      float dv[3];
      p->predictWorld(*feed_, dv);
      out->valid = true;
      out->dv.x = dv[0];
      out->dv.y = dv[1];
      out->dv.z = dv[2];
    }
    pub_.publish(out);
  }

  void onPolicyUpdate(const agsp_msgs::PolicyUpdate::ConstPtr& u) { loader_->request(u->policy_dir); }

  bool onLoadPolicy(agsp_msgs::LoadPolicy::Request& req, agsp_msgs::LoadPolicy::Response& res) {
    std::string why;
    res.success = load(req.path, &why);
    res.message = res.success ? "loaded " + req.path : why;
    return true;
  }

  int legs_ = 8, seq_len_ = 5;  // seq_len_ and foot_force_: under swap_mutex_ once running
  std::mutex load_mutex_;
  bool foot_force_ = false;
  std::unique_ptr<leg_controller::ModuleView> view_;
  std::unique_ptr<PredictorFeed> feed_;
  std::shared_ptr<const GlobalPredictor> predictor_;  // std::atomic_load / store
  std::mutex swap_mutex_;
  bool next_feed_ = false, running_ = false;
  std::uint32_t episode_ = 0, step_ = 0;
  int unknown_actions_ = 0;  // steps left whose window holds a token of unknown actions
  sim::AntState state_;
  std::vector<float> actions_;
  ros::Publisher pub_;
  ros::Subscriber sub_, update_sub_;
  ros::ServiceServer load_srv_;
  std::unique_ptr<leg_controller::BackgroundLoader> loader_;  // last: joined first
};

}  // namespace agsp::learner

PLUGINLIB_EXPORT_CLASS(agsp::learner::PredictorNodelet, nodelet::Nodelet)
