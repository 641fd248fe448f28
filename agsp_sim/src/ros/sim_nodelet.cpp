// The simulator's ROS shell: AntEnv in lock-step or free-running mode (see README "ROS layer").
#include <agsp_msgs/AntState.h>
#include <agsp_msgs/LegCommand.h>
#include <agsp_msgs/PredictedDv.h>
#include <agsp_msgs/Reset.h>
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

#include "agsp_sim/ant_env.h"
#include "agsp_sim/ant_model.h"
#include "agsp_sim/lockstep.h"
#include "agsp_sim/ros/conversions.h"

namespace agsp::sim {

/// \brief Runs AntEnv for N legs and exchanges AntState / LegCommand / Transition with ROS.
///
/// lockstep: publishes the state of step t, waits until every leg's command for t has arrived
/// (or command_timeout wall seconds have passed: missing legs get zero torque, logged), and --
/// when learner_lag > 0 -- until the learner has acknowledged all but learner_lag - 1 of its
/// transitions, then steps. free: steps every dt / real_time_factor wall seconds with the latest
/// command of each leg (zero when older than command_timeout). Both publish /clock (sim time,
/// continuous over episodes), joint_states, tf odom -> torso, transitions and markers, and a
/// diagnostic_msgs status on /diagnostics (step rate, zero-torque commands, rejected commands).
class SimNodelet : public nodelet::Nodelet {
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
    seed_ = static_cast<std::uint64_t>(
        P::get<int>(pnh, "seed", 0, "an integer >= 0", [](const int& v) { return v >= 0; }));
    env_id_ = P::get<int>(pnh, "env_id", 0, "an integer in [0, 65535]",
                          [](const int& v) { return v >= 0 && v < 65536; });
    const std::string mode =
        P::get<std::string>(pnh, "mode", "lockstep", "lockstep | free",
                            [](const std::string& m) { return m == "lockstep" || m == "free"; });
    lockstep_ = mode == "lockstep";
    rtf_ = P::get<double>(pnh, "real_time_factor", 1.0, "a number > 0 (free mode)",
                          [](const double& v) { return v > 0; });
    timeout_ = P::get<double>(pnh, "command_timeout", 0.5, "seconds > 0",
                              [](const double& v) { return v > 0; });
    learner_lag_ =
        P::get<int>(pnh, "learner_lag", 0, "an integer >= 0 (0: do not wait for the learner)",
                    [](const int& v) { return v >= 0; });
    ack_timeout_ = P::get<double>(pnh, "ack_timeout", 10.0, "seconds > 0",
                                  [](const double& v) { return v > 0; });
    wait_dv_ = P::get<bool>(pnh, "wait_for_prediction", false, "true | false");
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
    max_episodes_ = P::get<int>(pnh, "max_episodes", 0, "an integer >= 0 (0: run forever)",
                                [](const int& v) { return v >= 0; });

    env_ = std::make_unique<AntEnv>(cfg);
    gate_ = std::make_unique<LockstepGate>(env_->numLegs(), timeout_);
    latest_.assign(2 * env_->numLegs(), 0.0);
    latest_time_.assign(env_->numLegs(), -1e9);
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
    reset_srv_ = nh.advertiseService("reset", &SimNodelet::onReset, this);
    diag_pub_ = nh.advertise<diagnostic_msgs::DiagnosticArray>("/diagnostics", 4);
    hardware_id_ =
        "mujoco ant" + std::to_string(cfg.model.legs) + " env " + std::to_string(env_id_);
    joint_msg_.name = jointNames(cfg.model);
    joint_msg_.position.resize(joint_msg_.name.size());
    joint_msg_.velocity.resize(joint_msg_.name.size());

    const double period = lockstep_ ? 0.002 : env_->dt() / rtf_;
    timer_ = nh.createWallTimer(ros::WallDuration(period), &SimNodelet::onTimer, this);
    last_diag_wall_ = now();
    diag_timer_ =
        nh.createWallTimer(ros::WallDuration(diag_period), &SimNodelet::onDiagnostics, this);
    NODELET_INFO(
        "agsp sim: %d legs, %s mode%s, command timeout %.3f s, learner_lag %d, env_id %d, seed %lu",
        env_->numLegs(), mode.c_str(),
        lockstep_ ? "" : (" at real-time factor " + std::to_string(rtf_)).c_str(), timeout_,
        learner_lag_, env_id_, static_cast<unsigned long>(seed_));
  }

  double now() const { return ros::WallTime::now().toSec(); }

  void startEpisode(const std::uint64_t* seed) {
    env_->reset(seed ? *seed : episodeSeed(seed_ + 7919ULL * env_id_, episode_));
    path_.clear();
    have_dv_ = false;
    final_wait_ = false;
    publishState(nullptr);
  }

  void publishState(const double* last_action) {
    auto msg = boost::make_shared<agsp_msgs::AntState>();
    toMsg(env_->state(), episode_, last_action, msg.get());
    // A reset publishes its first state without a physics step: one dt more on the clock, so
    // every AntState, TF and /clock stamp increases (tf2 drops a repeated stamp, and rviz would
    // show the last pose of the previous episode).
    if (simTime() <= last_stamp_) ++reset_ticks_;
    msg->header.stamp = simTime();
    last_stamp_ = msg->header.stamp;
    msg->header.frame_id = frame_;
    current_ = msg;
    gate_->begin(msg->episode, msg->step, now());
    dv_ = {0, 0, 0};
    have_dv_ = false;
    if (publish_clock_) {
      rosgraph_msgs::Clock c;
      c.clock = msg->header.stamp;
      clock_pub_.publish(c);
    }
    state_pub_.publish(msg);  // never modified after this point
    if (total_steps_ % viz_every_ == 0) publishViz(*msg);
  }

  ros::Time simTime() const { return ros::Time(1.0 + (total_steps_ + reset_ticks_) * env_->dt()); }

  void onCommand(const agsp_msgs::LegCommand::ConstPtr& c) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!current_) return;
    if (c->leg_index >= env_->numLegs()) {  // both modes
      NODELET_ERROR_THROTTLE(1.0, "LegCommand for leg %u, but the sim has %d legs", c->leg_index,
                             env_->numLegs());
      ++rejected_commands_;
      return;
    }
    double hip = c->hip_effort, knee = c->knee_effort;
    if (!std::isfinite(hip) || !std::isfinite(knee)) {
      // Zero torque from now on, not the leg's previous command until ~command_timeout.
      NODELET_ERROR_THROTTLE(1.0, "leg %u sent a non-finite command: treated as zero torque",
                             c->leg_index);
      ++rejected_commands_;
      hip = knee = 0.0;
    }
    latest_[2 * c->leg_index] = std::clamp(hip, -1.0, 1.0);
    latest_[2 * c->leg_index + 1] = std::clamp(knee, -1.0, 1.0);
    latest_time_[c->leg_index] = now();
    if (!lockstep_) return;
    if (gate_->command(c->leg_index, c->episode, c->step, hip, knee) ==
        LockstepGate::Verdict::kAccepted) {
      tryStep();
    }
  }

  void onDv(const agsp_msgs::PredictedDv::ConstPtr& d) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!current_ || d->step != current_->step || d->episode != current_->episode) return;
    if (!std::isfinite(d->dv.x) || !std::isfinite(d->dv.y) || !std::isfinite(d->dv.z)) return;
    dv_ = {d->dv.x, d->dv.y, d->dv.z};
    have_dv_ = true;
    if (lockstep_) tryStep();
  }

  void onAck(const agsp_msgs::TransitionAck::ConstPtr& a) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (a->env_id != env_id_) return;
    if (a->seq + 1 > acked_) acked_ = a->seq + 1;
    last_ack_wall_ = now();
    if (lockstep_) tryStep();
  }

  bool onReset(agsp_msgs::Reset::Request& req, agsp_msgs::Reset::Response& res) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopped_) {
      res.success = false;
      res.message =
          "the sim stopped after its ~max_episodes (" + std::to_string(max_episodes_) + ")";
      return true;
    }
    // The last completed step is a transition (it only waited for the next prediction; a terminal
    // one is sent at once by doStep); the episode ends after it, so it is sent as truncated. The
    // step interrupted now never ran.
    if (pending_) {
      pending_->truncated = true;
      publishPending();
    }
    ++episode_;
    startEpisode(req.use_seed ? &req.seed : nullptr);
    res.success = true;
    res.message = "episode " + std::to_string(episode_) + " started";
    res.state = *current_;
    return true;
  }

  void onTimer(const ros::WallTimerEvent&) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopped_) return;
    if (!current_) {
      // Lock-step training waits for the controllers (and the learner) before the first state.
      if (lockstep_ && command_sub_.getNumPublishers() == 0) return;
      if (learner_lag_ > 0 && ack_sub_.getNumPublishers() == 0) return;
      last_ack_wall_ = now();
      startEpisode(nullptr);
      return;
    }
    if (lockstep_) {
      tryStep();
    } else {
      const double t = now();
      std::vector<double>& a = free_action_;
      a.assign(latest_.begin(), latest_.end());
      int stale = 0;
      for (int i = 0; i < env_->numLegs(); ++i) {
        if (t - latest_time_[i] > timeout_) {
          a[2 * i] = a[2 * i + 1] = 0.0;
          ++stale;
        }
      }
      countZeroTorque(stale);
      publishPending();
      doStep(a);
    }
  }

  // Lock-step: step once the commands (and prediction) for the current state are in.
  void tryStep() {
    if (stopped_) return;  // a late command or prediction after the last episode steps nothing
    const double t = now();
    if (!all_seen_) {
      // Until every controller has answered once (nodelets load one after the other), an
      // unanswered first state is re-sent instead of timing out into zero torque.
      if (gate_->complete()) {
        all_seen_ = true;
      } else {
        if (gate_->timedOut(t)) {
          NODELET_INFO_THROTTLE(5.0, "waiting for the controllers of leg(s) %s",
                                gate_->missing().c_str());
          state_pub_.publish(current_);
          gate_->begin(current_->episode, current_->step, t);
        }
        return;
      }
    }
    if (final_wait_) {
      // A truncated episode's last state only waits for its prediction (the learner bootstraps
      // from it, as agsp_train does); the legs' answers to it are never stepped.
      if (!have_dv_ && !gate_->timedOut(t)) return;
      final_wait_ = false;
      publishPending();
      endEpisode();
      return;
    }
    if (!gate_->ready(t)) return;
    if (wait_dv_ && !have_dv_ && !gate_->timedOut(t)) return;
    if (!gate_->complete() && !warned_step_) {
      countZeroTorque(gate_->missingCount());
      NODELET_WARN_THROTTLE(
          2.0, "step %u: no command from leg(s) %s within %.3f s: zero torque for them",
          gate_->step(), gate_->missing().c_str(), timeout_);
      warned_step_ = true;
    }
    publishPending();
    if (learner_lag_ > 0 && published_ - acked_ >= static_cast<std::uint64_t>(learner_lag_)) {
      if (t - last_ack_wall_ < ack_timeout_) return;  // the learner is behind: wait for its ack
      NODELET_WARN("no acknowledgement from the learner for %.1f s: continuing (was it restarted?)",
                   ack_timeout_);
      ++ack_timeouts_;
      acked_ = published_;
      last_ack_wall_ = t;
    }
    warned_step_ = false;
    doStep(gate_->action());
  }

  void countZeroTorque(int legs) {
    if (legs <= 0) return;
    zero_torque_commands_ += static_cast<std::uint64_t>(legs);
    ++zero_torque_steps_;
  }

  // One status per period: counters since start plus what changed in the period; WARN when a
  // command timed out (zero torque) or was rejected in the period.
  void onDiagnostics(const ros::WallTimerEvent&) {
    std::lock_guard<std::mutex> lock(mutex_);
    const double t = now();
    const double rate = (total_steps_ - last_diag_steps_) / std::max(1e-9, t - last_diag_wall_);
    const std::uint64_t new_zero = zero_torque_commands_ - last_diag_zero_;
    const std::uint64_t new_rejected = rejected_commands_ - last_diag_rejected_;
    diagnostic_msgs::DiagnosticStatus st;
    st.name = getName();
    st.hardware_id = hardware_id_;
    st.level = diagnostic_msgs::DiagnosticStatus::OK;
    char buf[160];
    if (stopped_) {
      std::snprintf(buf, sizeof(buf), "stopped after %u episodes", episode_);
    } else if (!current_ || (lockstep_ && !all_seen_)) {
      std::snprintf(buf, sizeof(buf), "waiting for the controllers%s",
                    learner_lag_ > 0 ? " and the learner" : "");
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
    kv("mode", lockstep_ ? "lockstep" : "free");
    kv("legs", std::to_string(env_->numLegs()));
    kv("episodes", std::to_string(episode_));
    kv("steps", std::to_string(total_steps_));
    kv("steps_per_s", std::to_string(rate));
    kv("zero_torque_commands", std::to_string(zero_torque_commands_));
    kv("zero_torque_steps", std::to_string(zero_torque_steps_));
    kv("rejected_commands", std::to_string(rejected_commands_));
    kv("learner_ack_timeouts", std::to_string(ack_timeouts_));
    kv("transitions_published", std::to_string(published_));
    diagnostic_msgs::DiagnosticArray a;
    a.header.stamp = ros::Time::now();
    a.status.push_back(st);
    diag_pub_.publish(a);
    last_diag_wall_ = t;
    last_diag_steps_ = total_steps_;
    last_diag_zero_ = zero_torque_commands_;
    last_diag_rejected_ = rejected_commands_;
  }

  // The transition of the previous step gets the prediction the modules saw at its next state.
  void publishPending() {
    if (!pending_) return;
    for (int k = 0; k < 3; ++k) pending_->next_predicted_dv[k] = dv_[k];
    pending_->seq = published_++;
    transition_pub_.publish(pending_);
    pending_.reset();
  }

  void doStep(const std::vector<double>& action) {
    auto tr = boost::make_shared<agsp_msgs::Transition>();
    tr->env_id = static_cast<std::uint16_t>(env_id_);
    tr->state = *current_;
    tr->action = action;
    for (int k = 0; k < 3; ++k) tr->predicted_dv[k] = dv_[k];
    const double v0[3] = {current_->linear_velocity.x, current_->linear_velocity.y,
                          current_->linear_velocity.z};
    StepResult r;
    try {
      r = env_->step(action.data(), action.size());
    } catch (const std::exception& e) {
      NODELET_ERROR("step failed (%s): resetting", e.what());
      ++episode_;
      startEpisode(nullptr);
      return;
    }
    ++total_steps_;
    last_true_dv_ = {env_->state().linear_velocity[0] - v0[0],
                     env_->state().linear_velocity[1] - v0[1],
                     env_->state().linear_velocity[2] - v0[2]};
    for (int k = 0; k < 3; ++k) tr->true_dv[k] = last_true_dv_[k];
    tr->reward = r.reward;
    tr->forward = r.forward;
    tr->healthy = r.healthy;
    tr->ctrl = r.ctrl;
    tr->contact = r.contact;
    tr->terminated = r.terminated;
    tr->truncated = r.truncated;
    tr->non_finite = r.non_finite;
    toMsg(env_->state(), episode_, action.data(), &tr->next_state);
    tr->next_state.header.stamp = simTime();
    tr->next_state.header.frame_id = frame_;
    tr->header.stamp = simTime();
    pending_ = tr;
    if (env_->done()) {
      if (lockstep_ && wait_dv_ && r.truncated && !r.terminated) {
        // Bootstrapped: its next observation needs the prediction of that state.
        final_wait_ = true;
        publishState(action.data());
        return;
      }
      dv_ = {0, 0, 0};
      publishPending();  // a terminal transition is never bootstrapped: no prediction to wait for
      endEpisode();
    } else {
      publishState(action.data());
    }
  }

  void endEpisode() {
    ++episode_;
    if (max_episodes_ > 0 && episode_ >= static_cast<std::uint32_t>(max_episodes_)) {
      NODELET_INFO("agsp sim: %d episodes done, stopping", max_episodes_);
      stopped_ = true;
      return;
    }
    startEpisode(nullptr);
  }

  void publishViz(const agsp_msgs::AntState& s) {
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
    geometry_msgs::Point p;
    p.x = s.torso_pose.position.x;
    p.y = s.torso_pose.position.y;
    p.z = s.torso_pose.position.z;
    path_.push_back(p);
    while (static_cast<int>(path_.size()) > path_length_) path_.pop_front();
    if (marker_pub_.getNumSubscribers() == 0) return;
    visualization_msgs::MarkerArray m;
    auto arrow = [&](int id, const char* ns, const std::array<double, 3>& dv, float r, float g) {
      visualization_msgs::Marker a;
      a.header = s.header;
      a.ns = ns;
      a.id = id;
      a.type = visualization_msgs::Marker::ARROW;
      a.action = visualization_msgs::Marker::ADD;
      a.pose.orientation.w = 1.0;
      geometry_msgs::Point tip = p;
      const double scale = 0.5;  // m per m/s
      tip.x += scale * dv[0];
      tip.y += scale * dv[1];
      tip.z += scale * dv[2];
      a.points = {p, tip};
      a.scale.x = 0.03;
      a.scale.y = 0.06;
      a.scale.z = 0.08;
      a.color.r = r;
      a.color.g = g;
      a.color.a = 1.0;
      m.markers.push_back(a);
    };
    arrow(0, "true_dv", last_true_dv_, 0.1f, 0.9f);
    arrow(1, "predicted_dv", dv_, 0.9f, 0.1f);
    visualization_msgs::Marker line;
    line.header = s.header;
    line.ns = "torso_path";
    line.id = 2;
    line.type = visualization_msgs::Marker::LINE_STRIP;
    line.action = visualization_msgs::Marker::ADD;
    line.pose.orientation.w = 1.0;
    line.scale.x = 0.02;
    line.color.b = 1.0;
    line.color.g = 0.6f;
    line.color.a = 1.0;
    line.points.assign(path_.begin(), path_.end());
    m.markers.push_back(line);
    marker_pub_.publish(m);
  }

  std::mutex mutex_;  // timer and subscriber callbacks may come from different threads
  std::unique_ptr<AntEnv> env_;
  std::unique_ptr<LockstepGate> gate_;
  std::uint64_t seed_ = 0;
  int env_id_ = 0;
  bool lockstep_ = true;
  double rtf_ = 1.0, timeout_ = 0.5, ack_timeout_ = 10.0;
  int learner_lag_ = 0, viz_every_ = 1, path_length_ = 300, max_episodes_ = 0;
  bool all_seen_ = false;  // every leg has answered once
  bool final_wait_ = false;  // lock-step: a truncated episode's last state awaits its prediction
  bool wait_dv_ = false, publish_clock_ = true, publish_tf_ = true, stopped_ = false,
       warned_step_ = false;
  std::string frame_;
  std::uint32_t episode_ = 0;
  long total_steps_ = 0;
  long reset_ticks_ = 0;  // clock ticks of resets that followed a published state directly
  ros::Time last_stamp_;  // of the last AntState; 0 before the first (sim time starts at 1 s)
  std::uint64_t published_ = 0, acked_ = 0;
  double last_ack_wall_ = 0.0;
  // Diagnostics counters since start, and their values at the last report.
  std::uint64_t zero_torque_commands_ = 0, zero_torque_steps_ = 0, rejected_commands_ = 0,
                ack_timeouts_ = 0;
  std::uint64_t last_diag_zero_ = 0, last_diag_rejected_ = 0;
  long last_diag_steps_ = 0;
  double last_diag_wall_ = 0.0;
  std::string hardware_id_;
  agsp_msgs::AntState::Ptr current_;
  agsp_msgs::Transition::Ptr pending_;
  std::array<double, 3> dv_{}, last_true_dv_{};
  bool have_dv_ = false;
  std::vector<double> latest_, latest_time_, free_action_;
  std::deque<geometry_msgs::Point> path_;
  sensor_msgs::JointState joint_msg_;
  ros::Publisher state_pub_, transition_pub_, joint_pub_, marker_pub_, clock_pub_, diag_pub_;
  ros::Subscriber command_sub_, dv_sub_, ack_sub_;
  ros::ServiceServer reset_srv_;
  ros::WallTimer timer_, diag_timer_;
  tf2_ros::TransformBroadcaster tf_;
};

}  // namespace agsp::sim

PLUGINLIB_EXPORT_CLASS(agsp::sim::SimNodelet, nodelet::Nodelet)
