// The simulator's ROS shell: AntEnv in lock-step or free-running mode (see README "ROS layer").
#include <agsp_msgs/AntState.h>
#include <agsp_msgs/LegCommand.h>
#include <agsp_msgs/PredictedDv.h>
#include <agsp_msgs/Reset.h>
#include <agsp_msgs/TrainingStatus.h>
#include <agsp_msgs/Transition.h>
#include <agsp_msgs/TransitionAck.h>
#include <agsp_msgs/params.h>
#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/TransformStamped.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/JointState.h>
#include <tf2_ros/transform_broadcaster.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <cstdio>
#include <deque>
#include <memory>
#include <mutex>
#include <pluginlib/class_list_macros.hpp>
#include <string>
#include <vector>

#include "agsp_sim/ant_env.h"
#include "agsp_sim/ant_model.h"
#include "agsp_sim/lockstep.h"
#include "agsp_sim/ros/conversions.h"
#include "agsp_sim/ros/markers.h"

namespace agsp::sim {

/// \brief Runs AntEnv for N legs and exchanges AntState / LegCommand / Transition with ROS.
///
/// The stepping rules (lock-step waits, resend of the first state, learner back-pressure,
/// transitions, timeouts; free-running) are LockstepProtocol's; this shell reads the parameters
/// once, converts messages and wires topics and timers. It publishes /clock (sim time, continuous
/// over episodes), joint_states, tf odom -> torso, transitions and markers, and a
/// diagnostic_msgs status on /diagnostics (step rate, zero-torque commands, rejected commands).
class SimNodelet : public nodelet::Nodelet, private LockstepShell {
 public:
  ~SimNodelet() override {
    if (timer_.isValid()) timer_.stop();
    if (diag_timer_.isValid()) diag_timer_.stop();
  }

 private:
  void onInit() override {
    agsp::params::reportStartupErrors(getName(), [this] { setUp(); });
  }

  void setUp() {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    namespace P = agsp::params;
    AntEnvConfig cfg;
    cfg.model.legs = P::get<int>(pnh, "legs", 8, "an even integer >= 4",
                                 [](const int& v) { return v >= 4 && v % 2 == 0; });
    cfg.max_steps = P::get<int>(pnh, "max_episode_steps", 1000, "an integer >= 1",
                                [](const int& v) { return v >= 1; });
    const std::string ctrl =
        P::get<std::string>(pnh, "ctrl_cost_mode", "thesis", "thesis | sum | per_leg");
    try {
      cfg.ctrl_cost_mode = parseCtrlCostMode(ctrl);
    } catch (const std::exception&) {
      throw P::ParamError("parameter '" + pnh.resolveName("ctrl_cost_mode") +
                          "' is malformed: expected thesis | sum | per_leg");
    }
    LockstepConfig lc;
    const auto seed = static_cast<std::uint64_t>(
        P::get<int>(pnh, "seed", 0, "an integer >= 0", [](const int& v) { return v >= 0; }));
    env_id_ = P::get<int>(pnh, "env_id", 0, "an integer in [0, 65535]",
                          [](const int& v) { return v >= 0 && v < 65536; });
    const std::string mode =
        P::get<std::string>(pnh, "mode", "lockstep", "lockstep | free",
                            [](const std::string& m) { return m == "lockstep" || m == "free"; });
    lc.lockstep = mode == "lockstep";
    const double rtf = P::get<double>(pnh, "real_time_factor", 1.0, "a number > 0 (free mode)",
                                      [](const double& v) { return v > 0; });
    lc.command_timeout = P::get<double>(pnh, "command_timeout", 0.5, "seconds > 0",
                                        [](const double& v) { return v > 0; });
    lc.learner_lag =
        P::get<int>(pnh, "learner_lag", 0, "an integer >= 0 (0: do not wait for the learner)",
                    [](const int& v) { return v >= 0; });
    lc.ack_timeout = P::get<double>(pnh, "ack_timeout", 10.0, "seconds > 0",
                                    [](const double& v) { return v > 0; });
    lc.wait_for_prediction = P::get<bool>(pnh, "wait_for_prediction", false, "true | false");
    viz_every_ = P::get<int>(pnh, "viz_every", 1,
                             "an integer >= 1 (publish joint_states, tf, markers every k steps)",
                             [](const int& v) { return v >= 1; });
    path_length_ = P::get<int>(pnh, "path_length", 300, "an integer >= 2",
                               [](const int& v) { return v >= 2; });
    publish_clock_ = P::get<bool>(pnh, "publish_clock", true, "true | false");
    publish_tf_ = P::get<bool>(pnh, "publish_tf", true, "true | false (odom -> torso)");
    frame_ = P::get<std::string>(pnh, "frame_id", "odom", "a tf frame name");
    const double diag_period =
        P::get<double>(pnh, "diagnostics_period", 1.0, "seconds > 0 (/diagnostics status period)",
                       [](const double& v) { return v > 0; });
    lc.max_episodes = P::get<int>(pnh, "max_episodes", 0, "an integer >= 0 (0: run forever)",
                                  [](const int& v) { return v >= 0; });
    log_episodes_ = P::get<bool>(pnh, "log_episodes", false,
                                 "true | false (one INFO line per finished episode)");

    env_ = std::make_unique<AntEnv>(cfg);
    lc.legs = env_->numLegs();
    // A failed leg (issue: walking on with a dead module): its motors give no torque from
    // step ~disabled_from_step of every episode, and the sim does not wait for its controller.
    const int n = lc.legs;
    lc.disabled_legs = P::get<std::vector<int>>(
        pnh, "disabled_legs", {},
        "a list of distinct leg indices in [0, " + std::to_string(n) + "), not every leg",
        [n](const std::vector<int>& v) { return validDisabledLegs(v, n); });
    lc.disabled_from_step = P::get<int>(pnh, "disabled_from_step", 0, "an integer >= 0",
                                        [](const int& v) { return v >= 0; });
    lc.seed = seed + 7919ULL * static_cast<std::uint64_t>(env_id_);
    lc.dt = env_->dt();
    protocol_ = std::make_unique<LockstepProtocol>(lc, static_cast<LockstepShell*>(this));
    if (!nh.hasParam("robot_description"))
      nh.setParam("robot_description", generateUrdf(cfg.model));

    state_pub_ = nh.advertise<agsp_msgs::AntState>("state", 4);
    transition_pub_ = nh.advertise<agsp_msgs::Transition>("transitions", 64);
    joint_pub_ = nh.advertise<sensor_msgs::JointState>("joint_states", 4);
    marker_pub_ = nh.advertise<visualization_msgs::MarkerArray>("markers", 4);
    if (publish_clock_) clock_pub_ = nh.advertise<rosgraph_msgs::Clock>("/clock", 4);
    command_sub_ = nh.subscribe("leg_commands", 4 * env_->numLegs(), &SimNodelet::onCommand, this,
                                ros::TransportHints().tcpNoDelay());
    dv_sub_ = nh.subscribe("predicted_dv", 4, &SimNodelet::onDv, this,
                           ros::TransportHints().tcpNoDelay());
    ack_sub_ = nh.subscribe("learner_ack", 64, &SimNodelet::onAck, this,
                            ros::TransportHints().tcpNoDelay());
    // The learner's latched status says it is ready (its checkpoint loaded, however long that
    // took) and how many episodes it has learned from: a resumed run's sim goes on from there.
    if (lc.learner_lag > 0)
      status_sub_ = nh.subscribe("learner_status", 2, &SimNodelet::onLearnerStatus, this);
    reset_srv_ = nh.advertiseService("reset", &SimNodelet::onReset, this);
    diag_pub_ = nh.advertise<diagnostic_msgs::DiagnosticArray>("/diagnostics", 4);
    hardware_id_ =
        "mujoco ant" + std::to_string(cfg.model.legs) + " env " + std::to_string(env_id_);
    joint_msg_.name = jointNames(cfg.model);
    joint_msg_.position.resize(joint_msg_.name.size());
    joint_msg_.velocity.resize(joint_msg_.name.size());

    const double period = lc.lockstep ? 0.002 : env_->dt() / rtf;
    timer_ = nh.createWallTimer(ros::WallDuration(period), &SimNodelet::onTimer, this);
    last_diag_wall_ = now();
    diag_timer_ =
        nh.createWallTimer(ros::WallDuration(diag_period), &SimNodelet::onDiagnostics, this);
    NODELET_INFO(
        "agsp sim: %d legs, %s mode%s, command timeout %.3f s, learner_lag %d, env_id %d, seed %lu",
        env_->numLegs(), mode.c_str(),
        lc.lockstep ? "" : (" at real-time factor " + std::to_string(rtf)).c_str(),
        lc.command_timeout, lc.learner_lag, env_id_, static_cast<unsigned long>(seed));
    if (!lc.disabled_legs.empty()) {
      std::string legs;
      for (int k : lc.disabled_legs) legs += (legs.empty() ? "" : ", ") + std::to_string(k);
      NODELET_WARN("agsp sim: leg(s) %s disabled (zero torque) from step %d of every episode",
                   legs.c_str(), lc.disabled_from_step);
    }
  }

  double now() const { return ros::WallTime::now().toSec(); }

  // --- ROS callbacks: convert, hand to the protocol (under the lock).
  void onCommand(const agsp_msgs::LegCommand::ConstPtr& c) {
    std::lock_guard<std::mutex> lock(mutex_);
    protocol_->command(c->leg_index, c->episode, c->step, c->hip_effort, c->knee_effort, now());
  }

  void onDv(const agsp_msgs::PredictedDv::ConstPtr& d) {
    std::lock_guard<std::mutex> lock(mutex_);
    protocol_->prediction(d->episode, d->step, {d->dv.x, d->dv.y, d->dv.z}, now());
  }

  void onLearnerStatus(const agsp_msgs::TrainingStatus::ConstPtr& s) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!learner_ready_) {
      learner_ready_ = true;
      protocol_->setFirstEpisode(static_cast<std::uint32_t>(s->episodes));
      if (s->episodes > 0)
        NODELET_INFO("agsp sim: the learner has learned from %lu episodes: episodes continue from %lu",
                     static_cast<unsigned long>(s->episodes), static_cast<unsigned long>(s->episodes));
    }
  }

  void onAck(const agsp_msgs::TransitionAck::ConstPtr& a) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (a->env_id != env_id_) return;
    protocol_->acknowledged(a->seq, now());
  }

  bool onReset(agsp_msgs::Reset::Request& req, agsp_msgs::Reset::Response& res) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!protocol_->reset(req.use_seed ? &req.seed : nullptr, now())) {
      res.success = false;
      res.message = "the sim stopped after its ~max_episodes (" +
                    std::to_string(protocol_->config().max_episodes) + ")";
      return true;
    }
    res.success = true;
    res.message = "episode " + std::to_string(protocol_->episode()) + " started";
    res.state = *current_msg_;
    return true;
  }

  void onTimer(const ros::WallTimerEvent&) {
    std::lock_guard<std::mutex> lock(mutex_);
    protocol_->tick(now(), command_sub_.getNumPublishers() > 0,
                    ack_sub_.getNumPublishers() > 0 && learner_ready_);
  }

  // --- LockstepShell: what the protocol asks for.
  const AntState& resetEnv(std::uint64_t seed) override { return env_->reset(seed); }

  const AntState& stepEnv(const std::vector<double>& action, StepResult* result) override {
    *result = env_->step(action.data(), action.size());
    return env_->state();
  }

  void publishState(const PublishedState& s, bool resend) override {
    if (resend) {
      state_pub_.publish(current_msg_);
      return;
    }
    if (s.state.step == 0) path_.clear();
    auto msg = boost::make_shared<agsp_msgs::AntState>();
    toMsg(s, frame_, msg.get());
    current_msg_ = msg;
    if (publish_clock_) {
      rosgraph_msgs::Clock c;
      c.clock = msg->header.stamp;
      clock_pub_.publish(c);
    }
    state_pub_.publish(msg);  // never modified after this point
    if (protocol_->stats().steps % viz_every_ == 0) publishViz(s, *msg);
  }

  void publishTransition(const PendingTransition& t) override {
    auto msg = boost::make_shared<agsp_msgs::Transition>();
    toMsg(t, static_cast<std::uint16_t>(env_id_), frame_, msg.get());
    transition_pub_.publish(msg);
  }

  void report(const LockstepEvent& e) override {
    using K = LockstepEvent::Kind;
    switch (e.kind) {
      case K::kWaitingForControllers:
        NODELET_INFO_THROTTLE(5.0, "waiting for the controllers of leg(s) %s",
                              protocol_->missingLegs().c_str());
        break;
      case K::kMissingCommands:
        NODELET_WARN_THROTTLE(
            2.0, "step %u: no command from leg(s) %s within %.3f s: zero torque for them", e.step,
            protocol_->missingLegs().c_str(), protocol_->config().command_timeout);
        break;
      case K::kLearnerAckTimeout:
        NODELET_WARN(
            "no acknowledgement from the learner for %.1f s: continuing (was it restarted?)",
            protocol_->config().ack_timeout);
        break;
      case K::kBadLeg:
        NODELET_ERROR_THROTTLE(1.0, "LegCommand for leg %d, but the sim has %d legs", e.leg,
                               env_->numLegs());
        break;
      case K::kNonFiniteCommand:
        NODELET_ERROR_THROTTLE(1.0, "leg %d sent a non-finite command: treated as zero torque",
                               e.leg);
        break;
      case K::kStepFailed:
        NODELET_ERROR("step failed (%s): resetting", e.what);
        break;
      case K::kEpisodeEnded:
        if (log_episodes_) {
          NODELET_INFO("episode %u: return %.2f, length %d steps, %s", e.episode, e.episode_return,
                       e.length, toString(e.end));
        }
        break;
      case K::kStopped:
        NODELET_INFO("agsp sim: %d episodes done, stopping", protocol_->config().max_episodes);
        break;
      case K::kLegSilent:
        NODELET_WARN("leg %d: no command for %.3f s: zero torque until it commands again", e.leg,
                     protocol_->config().command_timeout);
        break;
      case K::kLegBack:
        NODELET_INFO("leg %d commands again", e.leg);
        break;
    }
  }

  // One status per period: counters since start plus what changed in the period; WARN when a
  // command timed out (zero torque) or was rejected in the period.
  void onDiagnostics(const ros::WallTimerEvent&) {
    std::lock_guard<std::mutex> lock(mutex_);
    const LockstepStats& s = protocol_->stats();
    const bool lockstep = protocol_->config().lockstep;
    const double t = now();
    const double rate = (s.steps - last_diag_steps_) / std::max(1e-9, t - last_diag_wall_);
    const std::uint64_t new_zero = s.zero_torque_commands - last_diag_zero_;
    const std::uint64_t new_rejected = s.rejected_commands - last_diag_rejected_;
    diagnostic_msgs::DiagnosticStatus st;
    st.name = getName();
    st.hardware_id = hardware_id_;
    st.level = diagnostic_msgs::DiagnosticStatus::OK;
    char buf[160];
    if (protocol_->stopped()) {
      std::snprintf(buf, sizeof(buf), "stopped after %u episodes", protocol_->episode());
    } else if (protocol_->waitingForControllers()) {
      std::snprintf(buf, sizeof(buf), "waiting for the controllers%s",
                    protocol_->config().learner_lag > 0 ? " and the learner" : "");
    } else if (new_zero > 0 || new_rejected > 0) {
      st.level = diagnostic_msgs::DiagnosticStatus::WARN;
      std::snprintf(buf, sizeof(buf),
                    "%lu leg command(s) missing (zero torque), %lu rejected in the last %.1f s",
                    static_cast<unsigned long>(new_zero), static_cast<unsigned long>(new_rejected),
                    t - last_diag_wall_);
    } else {
      std::snprintf(buf, sizeof(buf), "stepping at %.1f steps/s", rate);
    }
    st.message = buf;
    auto kv = [&st](const std::string& k, const std::string& v) {
      diagnostic_msgs::KeyValue x;
      x.key = k;
      x.value = v;
      st.values.push_back(x);
    };
    kv("mode", lockstep ? "lockstep" : "free");
    kv("legs", std::to_string(env_->numLegs()));
    kv("episodes", std::to_string(protocol_->episode()));
    kv("steps", std::to_string(s.steps));
    kv("steps_per_s", std::to_string(rate));
    kv("zero_torque_commands", std::to_string(s.zero_torque_commands));
    kv("zero_torque_steps", std::to_string(s.zero_torque_steps));
    kv("rejected_commands", std::to_string(s.rejected_commands));
    kv("learner_ack_timeouts", std::to_string(s.ack_timeouts));
    kv("transitions_published", std::to_string(s.transitions_published));
    diagnostic_msgs::DiagnosticArray a;
    a.header.stamp = ros::Time::now();
    a.status.push_back(st);
    diag_pub_.publish(a);
    last_diag_wall_ = t;
    last_diag_steps_ = s.steps;
    last_diag_zero_ = s.zero_torque_commands;
    last_diag_rejected_ = s.rejected_commands;
  }

  void publishViz(const PublishedState& ps, const agsp_msgs::AntState& s) {
    const int n = env_->numLegs();
    if (joint_pub_.getNumSubscribers() > 0) {
      joint_msg_.header.stamp = s.header.stamp;
      for (int i = 0; i < n; ++i) {
        joint_msg_.position[2 * i] = s.hip_position[i];
        joint_msg_.position[2 * i + 1] = s.knee_position[i];
        joint_msg_.velocity[2 * i] = s.hip_velocity[i];
        joint_msg_.velocity[2 * i + 1] = s.knee_velocity[i];
      }
      joint_pub_.publish(joint_msg_);
    }
    geometry_msgs::TransformStamped tf;
    tf.header.stamp = s.header.stamp;
    tf.header.frame_id = frame_;
    tf.child_frame_id = "torso";
    tf.transform.translation.x = s.torso_pose.position.x;
    tf.transform.translation.y = s.torso_pose.position.y;
    tf.transform.translation.z = s.torso_pose.position.z;
    tf.transform.rotation = s.torso_pose.orientation;
    if (publish_tf_) tf_.sendTransform(tf);
    path_.push_back(s.torso_pose.position);
    while (static_cast<int>(path_.size()) > path_length_) path_.pop_front();
    if (marker_pub_.getNumSubscribers() == 0) return;
    visualization_msgs::MarkerArray m;
    fillMarkers(ps, s.header, path_, &m);
    marker_pub_.publish(m);
  }

  std::mutex mutex_;  // timer and subscriber callbacks may come from different threads
  std::unique_ptr<AntEnv> env_;
  std::unique_ptr<LockstepProtocol> protocol_;
  int env_id_ = 0;
  int viz_every_ = 1, path_length_ = 300;
  bool publish_clock_ = true, publish_tf_ = true, log_episodes_ = false;
  std::string frame_;
  // Diagnostics: counter values at the last report.
  std::uint64_t last_diag_zero_ = 0, last_diag_rejected_ = 0, last_diag_steps_ = 0;
  double last_diag_wall_ = 0.0;
  std::string hardware_id_;
  agsp_msgs::AntState::Ptr current_msg_;  // the open state, re-sent as is
  std::deque<geometry_msgs::Point> path_;
  sensor_msgs::JointState joint_msg_;
  ros::Publisher state_pub_, transition_pub_, joint_pub_, marker_pub_, clock_pub_, diag_pub_;
  ros::Subscriber command_sub_, dv_sub_, ack_sub_, status_sub_;
  bool learner_ready_ = false;  // a latched learner status arrived (learner_lag > 0)
  ros::ServiceServer reset_srv_;
  ros::WallTimer timer_, diag_timer_;
  tf2_ros::TransformBroadcaster tf_;
};

}  // namespace agsp::sim

PLUGINLIB_EXPORT_CLASS(agsp::sim::SimNodelet, nodelet::Nodelet)
