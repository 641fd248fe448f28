// The AGSP predictor's ROS shell: AntState -> token window -> PredictedDv, weights hot-swapped.
#include <agsp_msgs/AntState.h>
#include <agsp_msgs/LoadPolicy.h>
#include <agsp_msgs/PolicyUpdate.h>
#include <agsp_msgs/PredictedDv.h>
#include <agsp_msgs/params.h>
#include <agsp_msgs/validate.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <memory>
#include <mutex>
#include <pluginlib/class_list_macros.hpp>
#include <vector>

#include "agsp_leg_controller/background_loader.h"
#include "agsp_leg_controller/plausibility.h"
#include "agsp_leg_controller/policy_runtime.h"
#include "agsp_leg_controller/ros/conversions.h"
#include "agsp_leg_controller/ros/params.h"
#include "agsp_predictor/dv_predictor.h"
#include "agsp_predictor/token_feed.h"

namespace agsp::predictor {

/// \brief Keeps the last seq_len tokens of the state stream and publishes one PredictedDv per
/// AntState (valid = false and zeros until trained weights are loaded).
///
/// Parameters: `~legs` (even >= 4), `~policy` (a run directory with policy.json + predictor,
/// optional). Topics: `state` in, `predicted_dv` out, `policy_update` (loads on a thread of its
/// own and swaps a pointer; the prediction path never waits), service `~load_policy`. The
/// token of a state needs the previous actions: AntState.last_action. The leg geometry and the
/// window length come from the loaded export (policy.json), so a robot needs no training
/// config and no simulator.
class PredictorNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    agsp::params::reportStartupErrors(getName(), [this] { setUp(); });
  }

  void setUp() {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    namespace P = agsp::params;
    legs_ = P::require<int>(pnh, "legs", "an even integer >= 4",
                            [](const int& v) { return v >= 4 && v % 2 == 0; });
    // The leg controllers' limits (same parameters): an implausible state gets no prediction.
    limits_ = leg_controller::readPlausibilityLimits(pnh);
    // The robot's leg geometry (as the leg controllers'): a predictor with pooled tokens then
    // runs on this body whatever body it was trained on.
    geometry_ = leg_controller::readRobotGeometry(pnh, legs_);
    const std::string policy =
        P::get<std::string>(pnh, "policy", "", "a run directory of an agsp run");
    if (!policy.empty()) {
      std::string why;
      if (!load(policy, &why)) throw std::runtime_error("~policy: " + why);
    }
    pub_ = nh.advertise<agsp_msgs::PredictedDv>("predicted_dv", 4);
    sub_ = nh.subscribe("state", 4, &PredictorNodelet::onState, this,
                        ros::TransportHints().tcpNoDelay());
    loader_ = std::make_unique<leg_controller::BackgroundLoader>([this](const std::string& dir) {
      std::string why;
      if (!load(dir, &why)) NODELET_ERROR("predictor: policy update refused: %s", why.c_str());
    });
    update_sub_ =
        getMTNodeHandle().subscribe("policy_update", 2, &PredictorNodelet::onPolicyUpdate, this);
    load_srv_ = getMTPrivateNodeHandle().advertiseService("load_policy",
                                                          &PredictorNodelet::onLoadPolicy, this);
    actions_.assign(2 * legs_, 0.0f);
  }

  bool load(const std::string& dir, std::string* why) {
    // The background loader and the service may load at once: one at a time, the later wins.
    std::lock_guard<std::mutex> serial(load_mutex_);
    try {
      const leg_controller::PolicyInfo info = leg_controller::readPolicyInfo(dir);
      if (info.method != "agsp")
        throw std::runtime_error(dir + " is a '" + info.method + "' run: no predictor");
      const bool pooled = info.predictor_tokens == "pooled";
      if (info.legs != legs_ && !(pooled && !geometry_.empty()))
        throw std::runtime_error(
            dir + " has " + std::to_string(info.legs) + " legs, ~legs is " + std::to_string(legs_) +
            (pooled ? " (its pooled tokens fit any body: set ~leg_angles_deg and ~knee_sign)"
                    : " (its whole-body tokens are tied to its leg count)"));
      std::vector<leg_controller::LegGeometry> legs =
          leg_controller::legGeometry(info.leg_angles_deg, info.knee_sign);
      // Pooled tokens are built on the robot's body; whole-body ones on the policy's (equal).
      if (pooled && !geometry_.empty()) legs = geometry_;
      auto view = std::make_shared<const leg_controller::ModuleView>(legs);
      ExportedPredictor e = loadExportedPredictor(dir);
      if (e.token_dim != TokenFeed::tokenDimFor(legs_, pooled))
        throw std::runtime_error(dir + ": the predictor reads tokens of " +
                                 std::to_string(e.token_dim) + " values, " + std::to_string(legs_) +
                                 " legs make " +
                                 std::to_string(TokenFeed::tokenDimFor(legs_, pooled)));
      std::shared_ptr<const Loaded> l(new Loaded{view, std::move(e.predictor), e.config.seq_len});
      std::atomic_store(&loaded_, l);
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
    auto out = boost::make_shared<agsp_msgs::PredictedDv>();
    out->header = m->header;
    out->episode = m->episode;
    out->step = m->step;
    const auto l = std::atomic_load(&loaded_);
    if (!l) {  // nothing loaded yet: no prediction
      running_ = false;
      pub_.publish(out);
      return;
    }
    // A newly loaded export may want other tokens or geometry: a new window from this state on.
    if (l != feed_owner_) {
      feed_ = std::make_unique<TokenFeed>(*l->view, l->seq_len, l->predictor->tokens() == "pooled");
      feed_owner_ = l;
      running_ = false;
    }
    leg_controller::fromMsg(*m, &state_);
    if (const auto bad = leg_controller::checkPlausible(state_, limits_)) {
      // Not a state of this robot (a broken sensor): no prediction, and the next plausible
      // state starts a new window rather than joining one across the fault.
      NODELET_ERROR_THROTTLE(1.0, "predictor: implausible state (%s): no prediction",
                             bad.describe(limits_).c_str());
      running_ = false;
      pub_.publish(out);
      return;
    }
    const bool continues = running_ && m->episode == episode_ && m->step == step_ + 1;
    if (!continues) {
      feed_->start(state_);
      unknown_actions_ = 0;
    } else {
      if (!m->last_action.empty()) {
        l->view->envToLegActions(m->last_action.data(), actions_.data());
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
    const bool actions_known = unknown_actions_ == 0;
    if (unknown_actions_ > 0) --unknown_actions_;
    // A non-finite prediction throws in predictWorld and is answered by onState's handler.
    if (actions_known && l->predictor->ready()) {
      float dv[3];
      predictWorld(*l->predictor, *feed_, dv);
      out->valid = true;
      out->dv.x = dv[0];
      out->dv.y = dv[1];
      out->dv.z = dv[2];
    }
    pub_.publish(out);
  }

  void onPolicyUpdate(const agsp_msgs::PolicyUpdate::ConstPtr& u) {
    loader_->request(u->policy_dir);
  }

  bool onLoadPolicy(agsp_msgs::LoadPolicy::Request& req, agsp_msgs::LoadPolicy::Response& res) {
    std::string why;
    res.success = load(req.path, &why);
    res.message = res.success ? "loaded " + req.path : why;
    return true;
  }

  /// What one load produced: the geometry, the predictor and its window length.
  struct Loaded {
    std::shared_ptr<const leg_controller::ModuleView> view;
    std::unique_ptr<DvPredictor> predictor;
    int seq_len;
  };

  int legs_ = 8;
  std::vector<leg_controller::LegGeometry> geometry_;  // the robot's (empty: the policy's)
  leg_controller::PlausibilityLimits limits_;
  std::mutex load_mutex_;
  std::shared_ptr<const Loaded> loaded_;  // std::atomic_load / store
  // The state path's own (one subscriber thread): the feed of the export it was built for.
  std::shared_ptr<const Loaded> feed_owner_;
  std::unique_ptr<TokenFeed> feed_;
  bool running_ = false;
  std::uint32_t episode_ = 0, step_ = 0;
  int unknown_actions_ = 0;  // steps left whose window holds a token of unknown actions
  leg_controller::RobotState state_;
  std::vector<float> actions_;
  ros::Publisher pub_;
  ros::Subscriber sub_, update_sub_;
  ros::ServiceServer load_srv_;
  std::unique_ptr<leg_controller::BackgroundLoader> loader_;  // last: joined first
};

}  // namespace agsp::predictor

PLUGINLIB_EXPORT_CLASS(agsp::predictor::PredictorNodelet, nodelet::Nodelet)
