#pragma once
// Validation of incoming AntState messages (header only; used by every consumer).
#include <agsp_msgs/AntState.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

namespace agsp::msgs {

/// \brief Checks an AntState message: N (= legs) entries per joint array, 2N actions (or none),
/// N foot forces (or none), every value finite. Returns an empty string when valid, otherwise what
/// is wrong.
inline std::string validate(const agsp_msgs::AntState& m, int expected_legs) {
  const std::size_t n = m.legs;
  if (expected_legs > 0 && static_cast<int>(n) != expected_legs) {
    return "AntState has " + std::to_string(n) + " legs, expected " + std::to_string(expected_legs);
  }
  if (n < 4 || n % 2) return "AntState.legs must be an even number >= 4, got " + std::to_string(n);
  const std::pair<const char*, const std::vector<double>*> arrays[] = {
      {"hip_position", &m.hip_position}, {"knee_position", &m.knee_position}, {"hip_velocity", &m.hip_velocity},
      {"knee_velocity", &m.knee_velocity}};
  for (const auto& [name, v] : arrays) {
    if (v->size() != n) return std::string("AntState.") + name + " has " + std::to_string(v->size()) + " values, expected " + std::to_string(n);
    for (double x : *v) {
      if (!std::isfinite(x)) return std::string("AntState.") + name + " is not finite";
    }
  }
  if (!m.last_action.empty() && m.last_action.size() != 2 * n) return "AntState.last_action must have 2N values or none";
  for (double x : m.last_action) {
    if (!std::isfinite(x)) return "AntState.last_action is not finite";
  }
  if (!m.foot_force.empty() && m.foot_force.size() != n)
    return "AntState.foot_force must have N values or none";
  for (double x : m.foot_force) {
    if (!std::isfinite(x)) return "AntState.foot_force is not finite";
  }
  const double body[] = {m.torso_pose.position.x, m.torso_pose.position.y, m.torso_pose.position.z,
                         m.torso_pose.orientation.w, m.torso_pose.orientation.x, m.torso_pose.orientation.y,
                         m.torso_pose.orientation.z, m.linear_velocity.x, m.linear_velocity.y, m.linear_velocity.z,
                         m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z};
  for (double x : body) {
    if (!std::isfinite(x)) return "AntState torso pose or twist is not finite";
  }
  return {};
}

}  // namespace agsp::msgs
