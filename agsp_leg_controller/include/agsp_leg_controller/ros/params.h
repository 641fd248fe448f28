#pragma once
// Start-up parameters shared by the package's nodelets (ROS shells only; header only).
#include <agsp_msgs/params.h>
#include <ros/node_handle.h>

#include <cmath>
#include <string>

#include "agsp_leg_controller/plausibility.h"

namespace agsp::leg_controller {

/// \brief Reads the plausibility limits (~max_linear_velocity, ~max_angular_velocity,
/// ~max_joint_velocity, ~max_joint_position, ~quaternion_norm_tolerance, ~min_torso_height,
/// ~max_torso_height); a malformed one throws agsp::params::ParamError naming it.
inline PlausibilityLimits readPlausibilityLimits(const ros::NodeHandle& pnh) {
  namespace P = agsp::params;
  PlausibilityLimits l;
  const auto positive = [](const double& v) { return std::isfinite(v) && v > 0; };
  const auto finite = [](const double& v) { return std::isfinite(v); };
  l.max_linear_velocity =
      P::get<double>(pnh, "max_linear_velocity", l.max_linear_velocity, "finite m/s > 0", positive);
  l.max_angular_velocity = P::get<double>(pnh, "max_angular_velocity", l.max_angular_velocity,
                                          "finite rad/s > 0", positive);
  l.max_joint_velocity =
      P::get<double>(pnh, "max_joint_velocity", l.max_joint_velocity, "finite rad/s > 0", positive);
  l.max_joint_position =
      P::get<double>(pnh, "max_joint_position", l.max_joint_position, "finite rad > 0", positive);
  l.quaternion_norm_tolerance =
      P::get<double>(pnh, "quaternion_norm_tolerance", l.quaternion_norm_tolerance,
                     "a number in (0, 1)", [](const double& v) { return v > 0 && v < 1; });
  l.min_torso_height =
      P::get<double>(pnh, "min_torso_height", l.min_torso_height, "finite metres", finite);
  l.max_torso_height = P::get<double>(
      pnh, "max_torso_height", l.max_torso_height, "finite metres above ~min_torso_height",
      [&l](const double& v) { return std::isfinite(v) && v > l.min_torso_height; });
  return l;
}

}  // namespace agsp::leg_controller
