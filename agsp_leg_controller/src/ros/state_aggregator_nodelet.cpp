// Hardware input: sensor_msgs/JointState + nav_msgs/Odometry (+ the legs' own commands) ->
// AntState.
#include <agsp_msgs/AntState.h>
#include <agsp_msgs/LegCommand.h>
#include <agsp_msgs/params.h>
#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>

#include <cmath>
#include <memory>
#include <pluginlib/class_list_macros.hpp>

#include "agsp_leg_controller/ros/conversions.h"
#include "agsp_leg_controller/ros/params.h"
#include "agsp_leg_controller/state_aggregator.h"

namespace agsp::leg_controller {

/// \brief Builds AntState for the controllers from standard robot topics (ROS shell of
/// StateAggregator, which holds the rules: control period, frames, rejections).
///
/// Subscribes `joint_states` (sensor_msgs/JointState), `odom` (nav_msgs/Odometry, twist in the
/// body frame) and `leg_commands` (agsp_msgs/LegCommand); publishes `state` (agsp_msgs/AntState,
/// stamped with its JointState, or its arrival time when unstamped; frame of the Odometry) and
/// `joint_commands` (sensor_msgs/JointState: the leg's hip and knee names, effort = the
/// normalized command in the robot's knee sign; the watchdogs' zero commands go through too).
/// Parameters: README_params.md. A rejected input gives no AntState and a throttled error.
class StateAggregatorNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    agsp::params::reportStartupErrors(getName(), [this] { setUp(); });
  }

  void setUp() {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    namespace P = agsp::params;
    const int legs = P::require<int>(pnh, "legs", "an even integer >= 4",
                                     [](const int& v) { return v >= 4 && v % 2 == 0; });
    StateAggregator::Config c = StateAggregator::Config::defaults(legs);
    const auto n_names = [legs](const std::vector<std::string>& v) {
      return static_cast<int>(v.size()) == legs;
    };
    c.hip_joints = P::get<std::vector<std::string>>(pnh, "hip_joints", c.hip_joints,
                                                    "a list of ~legs joint names", n_names);
    c.knee_joints = P::get<std::vector<std::string>>(pnh, "knee_joints", c.knee_joints,
                                                     "a list of ~legs joint names", n_names);
    c.knee_sign_flip = P::get<std::vector<double>>(pnh, "knee_sign_flip", c.knee_sign_flip,
                                                   "a list of ~legs values, each 1 or -1",
                                                   [legs](const std::vector<double>& v) {
                                                     if (static_cast<int>(v.size()) != legs)
                                                       return false;
                                                     for (double x : v) {
                                                       if (x != 1.0 && x != -1.0) return false;
                                                     }
                                                     return true;
                                                   });
    c.odom_timeout = P::get<double>(pnh, "odom_timeout", c.odom_timeout, "finite seconds > 0",
                                    [](const double& v) { return std::isfinite(v) && v > 0; });
    // The policies were trained on measured joint velocities: zeros instead is a degraded mode,
    // opt-in.
    c.allow_missing_velocity = P::get<bool>(pnh, "allow_missing_velocity", false, "true | false");
    c.control_period = P::get<double>(pnh, "control_period", c.control_period,
                                      "seconds >= 0 (0: one AntState per JointState)",
                                      [](const double& v) { return v >= 0 && std::isfinite(v); });
    c.limits = readPlausibilityLimits(pnh);
    core_ = std::make_unique<StateAggregator>(std::move(c));
    const auto& cfg = core_->config();
    pub_ = nh.advertise<agsp_msgs::AntState>("state", 4);
    joint_cmd_pub_ = nh.advertise<sensor_msgs::JointState>("joint_commands", 4 * legs);
    joint_sub_ = nh.subscribe("joint_states", 4, &StateAggregatorNodelet::onJoints, this,
                              ros::TransportHints().tcpNoDelay());
    odom_sub_ = nh.subscribe("odom", 4, &StateAggregatorNodelet::onOdom, this,
                             ros::TransportHints().tcpNoDelay());
    cmd_sub_ = nh.subscribe("leg_commands", 4 * legs, &StateAggregatorNodelet::onCommand, this);
    NODELET_INFO("state aggregator: %d legs, hips %s..., knees %s...", legs,
                 cfg.hip_joints[0].c_str(), cfg.knee_joints[0].c_str());
  }

  void onOdom(const nav_msgs::Odometry::ConstPtr& o) {
    core_->setOdometry(fromMsg(*o), ros::Time::now().toSec());
    frame_id_ = o->header.frame_id;  // same string each time: no allocation after the first
  }

  void onCommand(const agsp_msgs::LegCommand::ConstPtr& c) {
    double hip = 0.0, knee = 0.0;
    if (!core_->recordCommand(c->leg_index, c->hip_effort, c->knee_effort, &hip, &knee)) {
      NODELET_ERROR_THROTTLE(1.0,
                             "LegCommand rejected (leg %u of %d, efforts %g / %g): not relayed",
                             c->leg_index, core_->config().legs, c->hip_effort, c->knee_effort);
      return;
    }
    auto j = boost::make_shared<sensor_msgs::JointState>();
    j->header = c->header;
    j->name = {core_->config().hip_joints[c->leg_index], core_->config().knee_joints[c->leg_index]};
    j->effort = {hip, knee};
    joint_cmd_pub_.publish(j);
  }

  void onJoints(const sensor_msgs::JointState::ConstPtr& j) {
    switch (core_->update(fromMsg(*j), ros::Time::now().toSec(), &state_)) {
      case StateAggregator::Result::kNotDue:
        return;
      case StateAggregator::Result::kNoOdometry:
        NODELET_WARN_THROTTLE(2.0, "%s", core_->error().c_str());
        return;
      case StateAggregator::Result::kRejected:
        logRejection();
        return;
      case StateAggregator::Result::kPublish:
        break;
    }
    auto msg = boost::make_shared<agsp_msgs::AntState>();
    toMsg(state_, msg.get());
    msg->header.stamp = j->header.stamp.isZero() ? ros::Time(state_.stamp) : j->header.stamp;
    msg->header.frame_id = frame_id_;
    pub_.publish(msg);
  }

  /// One throttle per cause: a frequent cause must not hide another.
  void logRejection() {
    using R = StateAggregator::Rejection;
    const char* e = core_->error().c_str();
    switch (core_->rejection()) {
      case R::kMalformed:
        NODELET_ERROR_THROTTLE(1.0, "%s", e);
        break;
      case R::kNoVelocity:
        NODELET_ERROR_THROTTLE(1.0, "%s", e);
        break;
      case R::kStaleOdometry:
        NODELET_ERROR_THROTTLE(1.0, "%s", e);
        break;
      case R::kOrientation:
        NODELET_ERROR_THROTTLE(1.0, "%s", e);
        break;
      case R::kMissingJoint:
        NODELET_ERROR_THROTTLE(1.0, "%s", e);
        break;
      case R::kNonFinite:
        NODELET_ERROR_THROTTLE(1.0, "%s", e);
        break;
      case R::kImplausible:
        NODELET_ERROR_THROTTLE(1.0, "%s", e);
        break;
      case R::kNone:
        break;
    }
  }

  std::unique_ptr<StateAggregator> core_;
  AggregatedState state_;
  std::string frame_id_;
  ros::Publisher pub_, joint_cmd_pub_;
  ros::Subscriber joint_sub_, odom_sub_, cmd_sub_;
};

}  // namespace agsp::leg_controller

PLUGINLIB_EXPORT_CLASS(agsp::leg_controller::StateAggregatorNodelet, nodelet::Nodelet)
