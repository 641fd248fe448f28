// Hardware input: sensor_msgs/JointState + nav_msgs/Odometry (+ the legs' own commands) -> AntState.
#include <agsp_msgs/AntState.h>
#include <agsp_msgs/LegCommand.h>
#include <agsp_msgs/params.h>
#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>

#include <algorithm>
#include <cmath>
#include <pluginlib/class_list_macros.hpp>
#include <unordered_map>

namespace agsp::leg_controller {

/// \brief Builds AntState for the controllers from standard robot topics.
///
/// Parameters: `~legs` (even >= 4), `~hip_joints` / `~knee_joints` (JointState names in the
/// suite's leg order, default hip_<i> / knee_<i>), `~knee_sign_flip` (list of +-1 to convert a
/// robot's knee convention to the model's, default all +1), `~odom_timeout` (s),
/// `~control_period` (s, default 0.05: the policies' step, Ant-v2's dt; 0 = every JointState).
/// At most one AntState per control period (by JointState stamp, or arrival time when
/// unstamped), stamped with its JointState: a driver publishing at 100-1000 Hz would otherwise
/// run the modules and the predictor's window at a step they were never trained on. The torso
/// pose and twist come from the latest Odometry (its twist is in the body frame: the linear part
/// is rotated into the world frame, the angular part kept).
/// A JointState that lacks a configured joint or has a non-finite value, or a stale or
/// non-finite Odometry, is rejected with a throttled error and no AntState. AntState.foot_force
/// stays empty (no contact sensing here): a predictor whose tokens need it refuses the states.
/// The way back: every LegCommand (model sign) is republished on `joint_commands`
/// (sensor_msgs/JointState: the leg's hip and knee joint names, effort = the normalized command
/// in the robot's sign, i.e. the knee times `~knee_sign_flip`), so a driver never has to know the
/// model's knee convention; the watchdogs' zero commands go through too.
class StateAggregatorNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    agsp::params::reportStartupErrors(getName(), [this] { setUp(); });
  }

  void setUp() {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    namespace P = agsp::params;
    legs_ = P::require<int>(pnh, "legs", "an even integer >= 4", [](const int& v) { return v >= 4 && v % 2 == 0; });
    std::vector<std::string> hips, knees;
    for (int i = 0; i < legs_; ++i) {
      hips.push_back("hip_" + std::to_string(i));
      knees.push_back("knee_" + std::to_string(i));
    }
    const auto n_names = [this](const std::vector<std::string>& v) { return static_cast<int>(v.size()) == legs_; };
    hip_names_ = P::get<std::vector<std::string>>(pnh, "hip_joints", hips, "a list of ~legs joint names", n_names);
    knee_names_ = P::get<std::vector<std::string>>(pnh, "knee_joints", knees, "a list of ~legs joint names", n_names);
    flip_ = P::get<std::vector<double>>(pnh, "knee_sign_flip", std::vector<double>(legs_, 1.0), "a list of ~legs values, each 1 or -1",
                                        [this](const std::vector<double>& v) {
                                          if (static_cast<int>(v.size()) != legs_) return false;
                                          for (double x : v) {
                                            if (x != 1.0 && x != -1.0) return false;
                                          }
                                          return true;
                                        });
    odom_timeout_ = P::get<double>(pnh, "odom_timeout", 0.2, "seconds > 0", [](const double& v) { return v > 0; });
    // The policies were trained on measured joint velocities: zeros instead is a degraded mode,
    // opt-in.
    allow_missing_velocity_ = P::get<bool>(pnh, "allow_missing_velocity", false, "true | false");
    control_period_ =
        P::get<double>(pnh, "control_period", 0.05, "seconds >= 0 (0: one AntState per JointState)",
                       [](const double& v) { return v >= 0 && std::isfinite(v); });
    last_action_.assign(2 * legs_, 0.0);
    pub_ = nh.advertise<agsp_msgs::AntState>("state", 4);
    joint_sub_ = nh.subscribe("joint_states", 4, &StateAggregatorNodelet::onJoints, this, ros::TransportHints().tcpNoDelay());
    odom_sub_ = nh.subscribe("odom", 4, &StateAggregatorNodelet::onOdom, this, ros::TransportHints().tcpNoDelay());
    joint_cmd_pub_ = nh.advertise<sensor_msgs::JointState>("joint_commands", 4 * legs_);
    cmd_sub_ = nh.subscribe("leg_commands", 4 * legs_, &StateAggregatorNodelet::onCommand, this);
    NODELET_INFO("state aggregator: %d legs, hips %s..., knees %s...", legs_, hip_names_[0].c_str(), knee_names_[0].c_str());
  }

  void onOdom(const nav_msgs::Odometry::ConstPtr& o) {
    odom_ = o;
    odom_received_ = ros::Time::now();
  }

  void onCommand(const agsp_msgs::LegCommand::ConstPtr& c) {
    if (!(c->leg_index < legs_ && std::isfinite(c->hip_effort) && std::isfinite(c->knee_effort))) {
      NODELET_ERROR_THROTTLE(1.0,
                             "LegCommand rejected (leg %u of %d, efforts %g / %g): not relayed",
                             c->leg_index, legs_, c->hip_effort, c->knee_effort);
      return;
    }
    const int i = c->leg_index;
    // What the actuators get, a watchdog's zero included (model sign, as the policies saw it).
    last_action_[2 * i] = c->hip_effort;
    last_action_[2 * i + 1] = c->knee_effort;
    auto j = boost::make_shared<sensor_msgs::JointState>();
    j->header = c->header;
    j->name = {hip_names_[i], knee_names_[i]};
    // Normalized [-1, 1] (the controllers clamp); the model's knee sign converted back.
    j->effort = {std::clamp(c->hip_effort, -1.0, 1.0),
                 flip_[i] * std::clamp(c->knee_effort, -1.0, 1.0)};
    joint_cmd_pub_.publish(j);
  }

  void onJoints(const sensor_msgs::JointState::ConstPtr& j) {
    if (j->name.size() != j->position.size() || (!j->velocity.empty() && j->velocity.size() != j->name.size())) {
      NODELET_ERROR_THROTTLE(1.0, "JointState rejected: %zu names, %zu positions, %zu velocities", j->name.size(),
                             j->position.size(), j->velocity.size());
      return;
    }
    if (!odom_) {
      NODELET_WARN_THROTTLE(2.0, "no Odometry yet: no AntState");
      return;
    }
    if (j->velocity.empty() && !allow_missing_velocity_) {
      NODELET_ERROR_THROTTLE(1.0,
                             "JointState rejected: it has no velocities (set "
                             "~allow_missing_velocity to run on zeros)");
      return;
    }
    if (j->header.stamp.isZero() || odom_->header.stamp.isZero()) {
      // Unstamped: the Odometry's age on arrival is all there is to tell a dead odometry source by.
      const double age = (ros::Time::now() - odom_received_).toSec();
      if (age > odom_timeout_) {
        NODELET_ERROR_THROTTLE(
            1.0, "no Odometry for %.3f s (odom_timeout %.3f, unstamped messages): no AntState", age,
            odom_timeout_);
        return;
      }
    } else if (std::abs((j->header.stamp - odom_->header.stamp).toSec()) > odom_timeout_) {
      NODELET_ERROR_THROTTLE(1.0, "Odometry is %.3f s away from the JointState (odom_timeout %.3f): no AntState",
                             (j->header.stamp - odom_->header.stamp).toSec(), odom_timeout_);
      return;
    }
    const auto& q = odom_->pose.pose.orientation;
    const double q_norm = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
    if (!(std::abs(q_norm - 1.0) <= 0.01)) {  // also NaN; all zeros is nav_msgs' "no orientation"
      NODELET_ERROR_THROTTLE(
          1.0, "Odometry orientation is not a unit quaternion (norm %.4f): no AntState", q_norm);
      return;
    }
    // Control period: a schedule of due times (not "period since the last one"), so a fast
    // driver gives the period on average; a tenth of a period early is on time (jitter).
    // A clock that jumps back (a looped bag, a restarted sim) starts a new schedule.
    const double t =
        j->header.stamp.isZero() ? ros::WallTime::now().toSec() : j->header.stamp.toSec();
    const bool restart = !have_due_ || t < next_due_ - 2 * control_period_;
    if (control_period_ > 0 && !restart && t < next_due_ - 0.1 * control_period_) return;
    index_.clear();
    for (std::size_t k = 0; k < j->name.size(); ++k) index_[j->name[k]] = k;
    auto msg = boost::make_shared<agsp_msgs::AntState>();
    msg->header.stamp = j->header.stamp;
    msg->header.frame_id = odom_->header.frame_id;
    msg->episode = 0;
    msg->step = step_++;
    msg->legs = static_cast<std::uint16_t>(legs_);
    msg->hip_position.resize(legs_);
    msg->knee_position.resize(legs_);
    msg->hip_velocity.resize(legs_);
    msg->knee_velocity.resize(legs_);
    for (int i = 0; i < legs_; ++i) {
      const auto h = index_.find(hip_names_[i]), k = index_.find(knee_names_[i]);
      if (h == index_.end() || k == index_.end()) {
        NODELET_ERROR_THROTTLE(1.0, "JointState rejected: it lacks joint '%s'",
                               (h == index_.end() ? hip_names_[i] : knee_names_[i]).c_str());
        return;
      }
      msg->hip_position[i] = j->position[h->second];
      msg->knee_position[i] = flip_[i] * j->position[k->second];
      msg->hip_velocity[i] = j->velocity.empty() ? 0.0 : j->velocity[h->second];
      msg->knee_velocity[i] = j->velocity.empty() ? 0.0 : flip_[i] * j->velocity[k->second];
    }
    const auto& v = odom_->twist.twist.linear;
    msg->torso_pose = odom_->pose.pose;
    // Body-frame linear velocity -> world: v_w = R(q) v_b (q normalized: estimators drift
    // slightly).
    const double w = q.w / q_norm, x = q.x / q_norm, y = q.y / q_norm, z = q.z / q_norm;
    msg->torso_pose.orientation.w = w;
    msg->torso_pose.orientation.x = x;
    msg->torso_pose.orientation.y = y;
    msg->torso_pose.orientation.z = z;
    msg->linear_velocity.x = (1 - 2 * (y * y + z * z)) * v.x + 2 * (x * y - w * z) * v.y + 2 * (x * z + w * y) * v.z;
    msg->linear_velocity.y = 2 * (x * y + w * z) * v.x + (1 - 2 * (x * x + z * z)) * v.y + 2 * (y * z - w * x) * v.z;
    msg->linear_velocity.z = 2 * (x * z - w * y) * v.x + 2 * (y * z + w * x) * v.y + (1 - 2 * (x * x + y * y)) * v.z;
    msg->angular_velocity = odom_->twist.twist.angular;
    msg->last_action = last_action_;
    for (double val : msg->hip_position) {
      if (!std::isfinite(val)) return rejectNonFinite();
    }
    for (const auto* arr : {&msg->knee_position, &msg->hip_velocity, &msg->knee_velocity}) {
      for (double val : *arr) {
        if (!std::isfinite(val)) return rejectNonFinite();
      }
    }
    const double body[] = {msg->torso_pose.position.x, msg->torso_pose.position.y, msg->torso_pose.position.z, w, x, y, z,
                           msg->linear_velocity.x, msg->linear_velocity.y, msg->linear_velocity.z,
                           msg->angular_velocity.x, msg->angular_velocity.y, msg->angular_velocity.z};
    for (double val : body) {
      if (!std::isfinite(val)) return rejectNonFinite();
    }
    if (control_period_ > 0) {  // only a published state moves the schedule on
      next_due_ = restart || t > next_due_ + control_period_ ? t + control_period_
                                                             : next_due_ + control_period_;
      have_due_ = true;
    }
    pub_.publish(msg);
  }

  void rejectNonFinite() { NODELET_ERROR_THROTTLE(1.0, "non-finite joint or odometry value: no AntState"); }

  int legs_ = 0;
  std::vector<std::string> hip_names_, knee_names_;
  std::vector<double> flip_, last_action_;
  double odom_timeout_ = 0.2;
  bool allow_missing_velocity_ = false;
  double control_period_ = 0.05, next_due_ = 0.0;
  bool have_due_ = false;
  ros::Time odom_received_;
  std::uint32_t step_ = 0;
  nav_msgs::Odometry::ConstPtr odom_;
  std::unordered_map<std::string, std::size_t> index_;
  ros::Publisher pub_, joint_cmd_pub_;
  ros::Subscriber joint_sub_, odom_sub_, cmd_sub_;
};

}  // namespace agsp::leg_controller

PLUGINLIB_EXPORT_CLASS(agsp::leg_controller::StateAggregatorNodelet, nodelet::Nodelet)
