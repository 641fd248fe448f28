#pragma once
// AntState message -> the module view's RobotState (ROS shells only; header only).
#include <agsp_msgs/AntState.h>

#include "agsp_leg_controller/module_view.h"

namespace agsp::leg_controller {

/// \brief Copies a (validated, see agsp::msgs::validate) AntState into `out`; no allocation
/// once out's vectors have N entries.
inline void fromMsg(const agsp_msgs::AntState& m, RobotState* out) {
  out->z = m.torso_pose.position.z;
  out->quaternion = {m.torso_pose.orientation.w, m.torso_pose.orientation.x, m.torso_pose.orientation.y,
                     m.torso_pose.orientation.z};
  out->linear_velocity = {m.linear_velocity.x, m.linear_velocity.y, m.linear_velocity.z};
  out->angular_velocity = {m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z};
  out->hip_angle.assign(m.hip_position.begin(), m.hip_position.end());
  out->knee_angle.assign(m.knee_position.begin(), m.knee_position.end());
  out->hip_velocity.assign(m.hip_velocity.begin(), m.hip_velocity.end());
  out->knee_velocity.assign(m.knee_velocity.begin(), m.knee_velocity.end());
}

}  // namespace agsp::leg_controller
