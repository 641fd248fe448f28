// ROS shell of one leg module: AntState (+ predicted dV) -> shared actor -> LegCommand.
#include <agsp_msgs/AntState.h>
#include <agsp_msgs/LegCommand.h>
#include <agsp_msgs/LoadPolicy.h>
#include <agsp_msgs/PolicyUpdate.h>
#include <agsp_msgs/PredictedDv.h>
#include <agsp_msgs/params.h>
#include <agsp_msgs/validate.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <std_msgs/Float64MultiArray.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <pluginlib/class_list_macros.hpp>
#include <sstream>
#include <vector>

#include "agsp_leg_controller/background_loader.h"
#include "agsp_leg_controller/command_timing.h"
#include "agsp_leg_controller/leg_controller.h"
#include "agsp_leg_controller/plausibility.h"
#include "agsp_leg_controller/ros/conversions.h"
#include "agsp_leg_controller/ros/params.h"

namespace agsp::leg_controller {

/// \brief The same class is loaded once per leg with `~leg_index`.
///
/// Subscribes `state` (agsp_msgs/AntState) and, with `~use_prediction`, `predicted_dv`
/// (waits up to `~prediction_timeout` for the prediction of the same step, then uses zeros; the
/// wait runs from the first unanswered state, so states arriving faster than the timeout while
/// the predictor is silent still get answers); publishes `leg_commands` (agsp_msgs/LegCommand).
/// A policy whose method does not fit `~use_prediction` (agsp <-> true) is refused. `policy_update`
/// (agsp_msgs/PolicyUpdate) loads new weights on a thread of its own and swaps a pointer (the
/// control callback never waits for a load); the `~load_policy` service loads synchronously on the
/// multi-threaded queue and answers whether the file was accepted. Watchdog: no state for
/// `~watchdog_timeout` seconds of the monotonic clock (a wall-clock step cannot silence or trip
/// it) -> zero-torque commands and a throttled warning; unloading the nodelet commands zero
/// torque once more on its way out.
/// The wait and the watchdog are CommandTiming's rules (ROS-free, unit-tested with a given clock).
/// `~latency` (std_msgs/Float64MultiArray: p50, p99, max in microseconds, count) every 5 s.
/// Safety of finite input: a state outside the plausibility limits (~max_linear_velocity, ...)
/// or stamped older than ~max_state_age or more than ~max_stamp_lead ahead of ros::Time::now()
/// (sim time under /use_sim_time) is answered with zero torque and a throttled error naming the
/// field and value. Parameters: README_params.md.
class LegControllerNodelet : public nodelet::Nodelet {
 public:
  ~LegControllerNodelet() override {
    // Unloaded (or the manager shuts down): the last effort must not stay on the actuators.
    timer_.stop();
    report_timer_.stop();
    if (command_pub_ && controller_) {
      try {
        publishZero();
      } catch (const std::exception&) {  // best effort: ROS may be going down already
      }
    }
  }

 private:
  void onInit() override {
    agsp::params::reportStartupErrors(getName(), [this] { setUp(); });
  }

  void setUp() {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    namespace P = agsp::params;
    LegController::Options o;
    // LegCommand.leg_index is a uint16.
    o.leg = P::require<int>(pnh, "leg_index", "an integer in [0, 65535)",
                            [](const int& v) { return v >= 0 && v < 65535; });
    o.training = P::get<bool>(pnh, "training", false, "true | false");
    o.exploration_noise = P::get<double>(pnh, "exploration_noise", 0.1, "a number >= 0", [](const double& v) { return v >= 0; });
    o.seed = static_cast<std::uint64_t>(P::get<int>(pnh, "seed", 0, "an integer >= 0", [](const int& v) { return v >= 0; })) * 1000 + o.leg;
    legs_ = P::get<int>(pnh, "legs", 0, "an even integer >= 4 (0: from the policy)", [](const int& v) { return v == 0 || (v >= 4 && v % 2 == 0); });
    use_prediction_ = P::get<bool>(pnh, "use_prediction", false, "true | false");
    // The robot's leg geometry: a local-view policy runs on this body whatever body it was
    // trained on; without it the policy's own geometry is the body.
    geometry_ = readRobotGeometry(pnh, legs_);
    const auto finite_positive = [](const double& v) { return std::isfinite(v) && v > 0; };
    prediction_timeout_ =
        P::get<double>(pnh, "prediction_timeout", 0.05, "finite seconds > 0", finite_positive);
    watchdog_timeout_ =
        P::get<double>(pnh, "watchdog_timeout", 0.5, "finite seconds > 0", finite_positive);
    // A state waiting for its prediction is answered before the watchdog could call it stale.
    if (use_prediction_ && !(prediction_timeout_ < watchdog_timeout_)) {
      std::ostringstream m;
      m << pnh.resolveName("prediction_timeout") << " is " << prediction_timeout_
        << ": expected seconds below " << pnh.resolveName("watchdog_timeout") << " ("
        << watchdog_timeout_ << ")";
      throw P::ParamError(m.str());
    }
    o.limits = readPlausibilityLimits(pnh);
    stamp_limits_.max_age = P::get<double>(pnh, "max_state_age", watchdog_timeout_,
                                           "finite seconds > 0 (default ~watchdog_timeout)",
                                           finite_positive);
    stamp_limits_.max_lead =
        P::get<double>(pnh, "max_stamp_lead", stamp_limits_.max_lead, "finite seconds >= 0",
                       [](const double& v) { return std::isfinite(v) && v >= 0; });
    const std::string check = P::get<std::string>(
        pnh, "stamp_check", "auto", "auto | on | off", [](const std::string& v) {
          return v == "auto" || v == "on" || v == "off";
        });
    stamp_check_ = check == "on" ? StampCheck::kOn : check == "off" ? StampCheck::kOff : StampCheck::kAuto;
    const std::string policy = P::get<std::string>(pnh, "policy", "", "a run directory or policy.json");
    const int body_legs = legs_ > 0 ? legs_ : static_cast<int>(geometry_.size());
    if (body_legs > 0 && o.leg >= body_legs) {
      throw P::ParamError(pnh.resolveName("leg_index") + " is " + std::to_string(o.leg) +
                          ": expected an integer in [0, " + std::to_string(body_legs) +
                          ") (the robot's legs)");
    }
    controller_ = std::make_unique<LegController>(o);
    if (!policy.empty()) {
      // Refused at start-up (also a policy for another ~legs): the nodelet fails to load.
      std::string why;
      if (!load(policy, &why))
        throw P::ParamError(pnh.resolveName("policy") + " '" + policy + "' cannot be used: " + why);
      NODELET_INFO("leg %d: policy %s (%d legs)", o.leg, policy.c_str(), controller_->policy()->runtime->info().legs);
    } else if (!o.training) {
      NODELET_WARN("leg %d: no ~policy and not training: commanding zero torque until one is loaded", o.leg);
    }
    // Everything the callbacks touch is set before the first subscription: nodelet callbacks may
    // run on the manager's threads while onInit is still going.
    timing_ = std::make_unique<Timing>(prediction_timeout_, watchdog_timeout_, use_prediction_,
                                       ros::SteadyTime::now().toSec());
    latencies_.reserve(4096);
    command_pub_ = nh.advertise<agsp_msgs::LegCommand>("leg_commands", 8);
    latency_pub_ = pnh.advertise<std_msgs::Float64MultiArray>("latency", 2);
    state_sub_ = nh.subscribe("state", 2, &LegControllerNodelet::onState, this, ros::TransportHints().tcpNoDelay());
    if (use_prediction_) {
      dv_sub_ = nh.subscribe("predicted_dv", 2, &LegControllerNodelet::onDv, this, ros::TransportHints().tcpNoDelay());
    }
    // Loads run on the multi-threaded queue, off the control path.
    ros::NodeHandle& mt = getMTNodeHandle();
    ros::NodeHandle& mtp = getMTPrivateNodeHandle();
    loader_ = std::make_unique<BackgroundLoader>([this](const std::string& dir) { loadUpdate(dir); });
    update_sub_ = mt.subscribe("policy_update", 2, &LegControllerNodelet::onPolicyUpdate, this);
    load_srv_ = mtp.advertiseService("load_policy", &LegControllerNodelet::onLoadPolicy, this);
    timer_ = nh.createSteadyTimer(ros::WallDuration(std::min(0.01, prediction_timeout_ / 2)),
                                  &LegControllerNodelet::onTimer, this);
    report_timer_ =
        nh.createWallTimer(ros::WallDuration(5.0), &LegControllerNodelet::onReport, this);
  }

  void onState(const agsp_msgs::AntState::ConstPtr& s) {
    const double now = ros::SteadyTime::now().toSec();
    timing_->heard(now);
    const int expected =
        legs_ > 0 ? legs_ : (controller_->policy() ? controller_->policy()->view->legs() : 0);
    const std::string err = agsp::msgs::validate(*s, expected);
    if (!err.empty()) {
      NODELET_ERROR_THROTTLE(1.0, "leg %d: rejected state (%s): zero torque", controller_->options().leg, err.c_str());
      // An older state still waiting for its prediction must not be answered after the zero.
      timing_->drop();
      publish(*s, 0.0, 0.0);
      return;
    }
    if (!stampUsable(*s)) {
      timing_->drop();
      publish(*s, 0.0, 0.0);
      return;
    }
    if (controller_->options().leg >= s->legs) {
      NODELET_ERROR_THROTTLE(1.0, "leg %d: the state has only %u legs: zero torque",
                             controller_->options().leg, s->legs);
      timing_->drop();
      publish(*s, 0.0, 0.0);
      return;
    }
    timing_->wait(s, now);  // replaces a stale waiting state; the wait runs from the first
    if (!use_prediction_) {
      act(nullptr);
    } else if (dv_ && dv_->step == s->step && dv_->episode == s->episode) {
      act(dv_.get());
    }
  }

  void onDv(const agsp_msgs::PredictedDv::ConstPtr& d) {
    dv_ = d;
    timing_->dropIfStale(ros::SteadyTime::now().toSec());  // the watchdog's, not answered
    const auto& pending = timing_->pending();
    if (pending && d->step == pending->step && d->episode == pending->episode) act(d.get());
  }

  void onTimer(const ros::SteadyTimerEvent&) {
    const auto t = timing_->tick(ros::SteadyTime::now().toSec());
    if (t.prediction_late) {
      NODELET_WARN_THROTTLE(
          5.0, "leg %d: no prediction for step %u within %.3f s: acting with zeros",
          controller_->options().leg, timing_->pending()->step, prediction_timeout_);
      act(nullptr);
    }
    if (t.watchdog) {  // the waiting state, if any, was dropped: never answered this late
      if (t.tripped_now) {
        NODELET_WARN("leg %d: no state for %.3f s: zero torque", controller_->options().leg, watchdog_timeout_);
      }
      NODELET_WARN_THROTTLE(10.0, "leg %d: still no state: zero torque",
                            controller_->options().leg);
      publishZero();
    }
  }

  /// False (after a throttled error) for a state whose stamp is too old or too far ahead.
  bool stampUsable(const agsp_msgs::AntState& s) {
    if (stamp_check_ == StampCheck::kOff) return true;
    const double stamp = s.header.stamp.toSec(), now = ros::Time::now().toSec();
    const StampVerdict v = checkStamp(stamp, now, ros::Time::isSimTime(), stamp_limits_);
    if (v == StampVerdict::kOk) return true;
    const int leg = controller_->options().leg;
    if (v == StampVerdict::kNotComparable && stamp_check_ == StampCheck::kAuto) {
      // A simulator's own clock (/use_sim_time false), or sim time before the first /clock:
      // there is no "now" to hold the stamp against; the watchdog still guards silence.
      NODELET_WARN_ONCE(
          "leg %d: state stamp %.3f and the node's clock (%s, now %.3f) are not comparable: no "
          "stamp check (set /use_sim_time true when a simulator stamps with its /clock)",
          leg, stamp, ros::Time::isSimTime() ? "sim time" : "wall time", now);
      return true;
    }
    NODELET_ERROR_THROTTLE(1.0,
                           "leg %d: rejected state (stamp %s: %.3f, now %.3f on %s, max age %.3f, "
                           "max lead %.3f): zero torque",
                           leg, toString(v), stamp, now, ros::Time::isSimTime() ? "sim time" : "wall time",
                           stamp_limits_.max_age, stamp_limits_.max_lead);
    return false;
  }

  /// Zero torque that answers no state (a lock-step sim must not take it for an answer).
  void publishZero() {
    auto c = boost::make_shared<agsp_msgs::LegCommand>();
    c->header.stamp = ros::Time::now();
    c->leg_index = static_cast<std::uint16_t>(controller_->options().leg);
    c->step = agsp_msgs::LegCommand::NO_STATE;
    command_pub_.publish(c);
  }

  void act(const agsp_msgs::PredictedDv* d) {
    const agsp_msgs::AntState::ConstPtr state = timing_->pending();  // held: drop() releases it
    const agsp_msgs::AntState& s = *state;
    const auto t0 = std::chrono::steady_clock::now();
    fromMsg(s, &robot_);
    if (!episode_started_ || s.episode != episode_) {
      controller_->startEpisode(s.episode);
      episode_ = s.episode;
      episode_started_ = true;
    }
    double dv[3] = {0, 0, 0};
    if (d && d->valid) {
      dv[0] = d->dv.x;
      dv[1] = d->dv.y;
      dv[2] = d->dv.z;
    }
    const LegController::Command c = controller_->compute(robot_, use_prediction_ ? dv : nullptr);
    const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    if (latencies_.size() < latencies_.capacity()) latencies_.push_back(us);
    if (!c.accepted) NODELET_ERROR_THROTTLE(1.0, "leg %d: rejected input (%s): zero torque", controller_->options().leg, c.error.c_str());
    publish(s, c.accepted ? c.hip : 0.0, c.accepted ? c.knee : 0.0);
    timing_->drop();
  }

  void publish(const agsp_msgs::AntState& s, double hip, double knee) {
    auto c = boost::make_shared<agsp_msgs::LegCommand>();
    c->header.stamp = s.header.stamp;
    c->header.frame_id = s.header.frame_id;
    c->leg_index = static_cast<std::uint16_t>(controller_->options().leg);
    c->episode = s.episode;
    c->step = s.step;
    // Last line of defence: std::clamp passes NaN through.
    c->hip_effort = std::isfinite(hip) ? std::clamp(hip, -1.0, 1.0) : 0.0;
    c->knee_effort = std::isfinite(knee) ? std::clamp(knee, -1.0, 1.0) : 0.0;
    command_pub_.publish(c);
  }

  bool load(const std::string& path, std::string* why) {
    try {
      auto p = LoadedPolicy::load(path, controller_->options().leg, geometry_);
      LoadedPolicy::requirePredictionInput(p->runtime->info(), use_prediction_, path);
      if (legs_ > 0 && p->view->legs() != legs_) {
        // Without the robot's geometry the policy's is the body: a local-view policy of another
        // leg count needs ~leg_angles_deg and ~knee_sign.
        throw std::runtime_error(
            path + " is a " + std::to_string(p->runtime->info().legs) + "-leg policy (" +
            p->runtime->info().module_view + " module view), this controller has ~legs " +
            std::to_string(legs_) +
            (p->runtime->info().neighbours > 0
                 ? ": set ~leg_angles_deg and ~knee_sign (the robot's geometry, e.g. the "
                   "launch files' geometry:=) to run it on this body"
                 : ""));
      }
      controller_->setPolicy(std::move(p));
      return true;
    } catch (const std::exception& e) {
      *why = e.what();
      return false;
    }
  }

  void onPolicyUpdate(const agsp_msgs::PolicyUpdate::ConstPtr& u) {
    // The learner's exploration noise: one value for the whole run (its config's), so it may
    // apply before the weights it came with have loaded.
    try {
      controller_->setExplorationNoise(u->exploration_noise);
    } catch (const std::invalid_argument& e) {
      NODELET_ERROR_THROTTLE(1.0, "leg %d: policy update's %s: keeping %g",
                             controller_->options().leg, e.what(), controller_->explorationNoise());
    }
    loader_->request(u->policy_dir);
  }

  void loadUpdate(const std::string& dir) {
    std::lock_guard<std::mutex> lock(load_mutex_);
    std::string why;
    if (!load(dir, &why)) NODELET_ERROR("leg %d: policy update refused: %s", controller_->options().leg, why.c_str());
  }

  bool onLoadPolicy(agsp_msgs::LoadPolicy::Request& req, agsp_msgs::LoadPolicy::Response& res) {
    std::lock_guard<std::mutex> lock(load_mutex_);
    std::string why;
    res.success = load(req.path, &why);
    res.message = res.success ? "loaded " + req.path : why;
    if (!res.success) NODELET_ERROR("leg %d: load_policy refused: %s", controller_->options().leg, why.c_str());
    return true;
  }

  void onReport(const ros::WallTimerEvent&) {
    if (latencies_.empty()) return;
    std::vector<double>& v = latencies_;
    std::sort(v.begin(), v.end());
    std_msgs::Float64MultiArray m;
    m.data = {v[v.size() / 2], v[std::min(v.size() - 1, v.size() * 99 / 100)], v.back(), static_cast<double>(v.size())};
    latency_pub_.publish(m);
    NODELET_DEBUG("leg %d: inference p50 %.1f us, p99 %.1f us over %zu steps", controller_->options().leg, m.data[0], m.data[1], v.size());
    v.clear();
  }

  std::unique_ptr<LegController> controller_;
  int legs_ = 0;
  std::vector<LegGeometry> geometry_;  // the robot's (empty: the policy's)
  bool use_prediction_ = false;
  double prediction_timeout_ = 0.05, watchdog_timeout_ = 0.5;
  enum class StampCheck { kAuto, kOn, kOff };
  StampCheck stamp_check_ = StampCheck::kAuto;
  StampLimits stamp_limits_;
  // Which state waits for its prediction, and the watchdog (ros::SteadyTime seconds).
  using Timing = CommandTiming<agsp_msgs::AntState::ConstPtr>;
  std::unique_ptr<Timing> timing_;
  agsp_msgs::PredictedDv::ConstPtr dv_;
  RobotState robot_;
  std::uint32_t episode_ = 0;  // the episode whose exploration stream runs
  bool episode_started_ = false;
  std::vector<double> latencies_;
  std::mutex load_mutex_;
  std::unique_ptr<BackgroundLoader> loader_;  // declared last: joined before the members it uses go
  ros::Publisher command_pub_, latency_pub_;
  ros::Subscriber state_sub_, dv_sub_, update_sub_;
  ros::ServiceServer load_srv_;
  ros::SteadyTimer timer_;
  ros::WallTimer report_timer_;
};

}  // namespace agsp::leg_controller

PLUGINLIB_EXPORT_CLASS(agsp::leg_controller::LegControllerNodelet, nodelet::Nodelet)
