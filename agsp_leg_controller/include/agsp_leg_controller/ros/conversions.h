#pragma once
// Messages <-> the package's ROS-free structs (ROS shells only; header only, tf2 toMsg/fromMsg
// style). The JointState view keeps pointers into the message: use it while the message lives.
#include <agsp_msgs/AntState.h>
#include <nav_msgs/Odometry.h>
#include <sensor_msgs/JointState.h>

#include "agsp_leg_controller/module_view.h"
#include "agsp_leg_controller/state_aggregator.h"

namespace agsp::leg_controller {

/// \brief Copies a (validated, see agsp::msgs::validate) AntState into `out`; no allocation
/// once out's vectors have N entries.
inline void fromMsg(const agsp_msgs::AntState& m, RobotState* out) {
  out->z = m.torso_pose.position.z;
  out->quaternion = {m.torso_pose.orientation.w, m.torso_pose.orientation.x,
                     m.torso_pose.orientation.y, m.torso_pose.orientation.z};
  out->linear_velocity = {m.linear_velocity.x, m.linear_velocity.y, m.linear_velocity.z};
  out->angular_velocity = {m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z};
  out->hip_angle.assign(m.hip_position.begin(), m.hip_position.end());
  out->knee_angle.assign(m.knee_position.begin(), m.knee_position.end());
  out->hip_velocity.assign(m.hip_velocity.begin(), m.hip_velocity.end());
  out->knee_velocity.assign(m.knee_velocity.begin(), m.knee_velocity.end());
}

/// \brief A view of a JointState's arrays (not copied); stamp 0 when unstamped.
inline JointInput fromMsg(const sensor_msgs::JointState& m) {
  JointInput j;
  j.stamp = m.header.stamp.toSec();
  j.name = {m.name.data(), m.name.size()};
  j.position = {m.position.data(), m.position.size()};
  j.velocity = {m.velocity.data(), m.velocity.size()};
  return j;
}

/// \brief Odometry's pose and (body-frame) twist; stamp 0 when unstamped.
inline OdometryInput fromMsg(const nav_msgs::Odometry& m) {
  OdometryInput o;
  o.stamp = m.header.stamp.toSec();
  const auto& p = m.pose.pose.position;
  const auto& q = m.pose.pose.orientation;
  const auto& v = m.twist.twist.linear;
  const auto& w = m.twist.twist.angular;
  o.position = {p.x, p.y, p.z};
  o.orientation = {q.w, q.x, q.y, q.z};
  o.linear_velocity = {v.x, v.y, v.z};
  o.angular_velocity = {w.x, w.y, w.z};
  return o;
}

/// \brief The aggregator's state as an AntState for `legs` legs (episode 0; no foot forces:
/// nothing measures contact here). Stamps and frame come from the caller.
inline void toMsg(const AggregatedState& s, agsp_msgs::AntState* m) {
  const RobotState& r = s.robot;
  m->episode = 0;
  m->step = s.step;
  m->legs = static_cast<std::uint16_t>(r.hip_angle.size());
  m->torso_pose.position.x = s.position[0];
  m->torso_pose.position.y = s.position[1];
  m->torso_pose.position.z = s.position[2];
  m->torso_pose.orientation.w = r.quaternion[0];
  m->torso_pose.orientation.x = r.quaternion[1];
  m->torso_pose.orientation.y = r.quaternion[2];
  m->torso_pose.orientation.z = r.quaternion[3];
  m->linear_velocity.x = r.linear_velocity[0];
  m->linear_velocity.y = r.linear_velocity[1];
  m->linear_velocity.z = r.linear_velocity[2];
  m->angular_velocity.x = r.angular_velocity[0];
  m->angular_velocity.y = r.angular_velocity[1];
  m->angular_velocity.z = r.angular_velocity[2];
  m->hip_position = r.hip_angle;
  m->knee_position = r.knee_angle;
  m->hip_velocity = r.hip_velocity;
  m->knee_velocity = r.knee_velocity;
  m->last_action = s.last_action;
}

}  // namespace agsp::leg_controller
