#pragma once
// Start-up parameters shared by the package's nodelets (ROS shells only; header only).
#include <agsp_msgs/params.h>
#include <ros/node_handle.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "agsp_leg_controller/module_view.h"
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

/// \brief Reads the robot's leg geometry, ~leg_angles_deg (mount angles, degrees) and
/// ~knee_sign (+-1), one per leg in leg order, both or neither (empty: unset); `legs` > 0 is
/// the count they must have. A malformed or mismatched one throws ParamError naming both.
inline std::vector<LegGeometry> readRobotGeometry(const ros::NodeHandle& pnh, int legs) {
  namespace P = agsp::params;
  const std::vector<double> angles = P::get<std::vector<double>>(
      pnh, "leg_angles_deg", {}, "a list of finite mount angles [deg], one per leg in leg order",
      [](const std::vector<double>& v) {
        return std::all_of(v.begin(), v.end(), [](double a) { return std::isfinite(a); });
      });
  const std::vector<double> signs = P::get<std::vector<double>>(
      pnh, "knee_sign", {}, "a list of +1 / -1, one per leg in leg order",
      [](const std::vector<double>& v) {
        return std::all_of(v.begin(), v.end(), [](double k) { return k == 1.0 || k == -1.0; });
      });
  if (angles.size() != signs.size() || (!angles.empty() && angles.size() < 4) ||
      (legs > 0 && !angles.empty() && static_cast<int>(angles.size()) != legs))
    throw P::ParamError(pnh.resolveName("leg_angles_deg") + " and " + pnh.resolveName("knee_sign") +
                        " have " + std::to_string(angles.size()) + " and " +
                        std::to_string(signs.size()) +
                        " values: expected one per leg each (~legs " + std::to_string(legs) +
                        " when set), or neither");
  return legGeometry(angles, signs);
}

}  // namespace agsp::leg_controller
