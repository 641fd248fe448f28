#include "agsp_leg_controller/plausibility.h"

#include <algorithm>

#include <cmath>
#include <cstdio>
#include <vector>

namespace agsp::leg_controller {

namespace {

bool positiveFinite(double v) { return std::isfinite(v) && v > 0; }

// NaN fails every "within" test: the comparisons are written so that it does.
bool within(double v, double limit) { return std::abs(v) <= limit; }

}  // namespace

std::string PlausibilityLimits::invalidField() const {
  if (!positiveFinite(max_linear_velocity)) return "max_linear_velocity";
  if (!positiveFinite(max_angular_velocity)) return "max_angular_velocity";
  if (!positiveFinite(max_joint_velocity)) return "max_joint_velocity";
  if (!positiveFinite(max_joint_position)) return "max_joint_position";
  if (!(positiveFinite(quaternion_norm_tolerance) && quaternion_norm_tolerance < 1.0))
    return "quaternion_norm_tolerance";
  if (!std::isfinite(min_torso_height)) return "min_torso_height";
  if (!(std::isfinite(max_torso_height) && max_torso_height > min_torso_height))
    return "max_torso_height";
  return {};
}

std::string Implausible::describe(const PlausibilityLimits& l) const {
  if (!field) return "plausible";
  const std::string f = field;
  double limit = 0.0;
  const char* what = "";
  if (f == "z") {
    char b[160];
    std::snprintf(b, sizeof b, "torso z %g (range [%g, %g])", value, l.min_torso_height,
                  l.max_torso_height);
    return b;
  } else if (f == "quaternion") {
    char b[160];
    std::snprintf(b, sizeof b, "quaternion norm %g (tolerance %g around 1)", value,
                  l.quaternion_norm_tolerance);
    return b;
  } else if (f == "linear_velocity") {
    limit = l.max_linear_velocity;
    what = " norm";
  } else if (f == "angular_velocity") {
    limit = l.max_angular_velocity;
    what = " norm";
  } else if (f == "hip_velocity" || f == "knee_velocity") {
    limit = l.max_joint_velocity;
  } else {
    limit = l.max_joint_position;
  }
  char b[160];
  if (index >= 0) {
    std::snprintf(b, sizeof b, "%s[%d] %g (limit %g)", field, index, value, limit);
  } else {
    std::snprintf(b, sizeof b, "%s%s %g (limit %g)", field, what, value, limit);
  }
  return b;
}

Implausible checkPlausible(const RobotState& s, const PlausibilityLimits& l) {
  Implausible r;
  if (!(s.z >= l.min_torso_height && s.z <= l.max_torso_height)) return {"z", -1, s.z};
  const auto& q = s.quaternion;
  const double qn = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (!within(qn - 1.0, l.quaternion_norm_tolerance)) return {"quaternion", -1, qn};
  const auto& v = s.linear_velocity;
  const double vn = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (!within(vn, l.max_linear_velocity)) return {"linear_velocity", -1, vn};
  const auto& w = s.angular_velocity;
  const double wn = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  if (!within(wn, l.max_angular_velocity)) return {"angular_velocity", -1, wn};
  const std::pair<const char*, const std::vector<double>*> positions[] = {
      {"hip_angle", &s.hip_angle}, {"knee_angle", &s.knee_angle}};
  for (const auto& [name, a] : positions) {
    for (std::size_t i = 0; i < a->size(); ++i) {
      if (!within((*a)[i], l.max_joint_position)) return {name, static_cast<int>(i), (*a)[i]};
    }
  }
  const std::pair<const char*, const std::vector<double>*> velocities[] = {
      {"hip_velocity", &s.hip_velocity}, {"knee_velocity", &s.knee_velocity}};
  for (const auto& [name, a] : velocities) {
    for (std::size_t i = 0; i < a->size(); ++i) {
      if (!within((*a)[i], l.max_joint_velocity)) return {name, static_cast<int>(i), (*a)[i]};
    }
  }
  return r;
}

StampVerdict checkStamp(double stamp, double now, bool now_is_sim_time, const StampLimits& l) {
  if (stamp == 0.0) return StampVerdict::kUnstamped;
  if (now_is_sim_time ? now == 0.0 : stamp < kEarliestWallStamp)
    return StampVerdict::kNotComparable;
  const double age = now - stamp;
  if (!(age <= l.max_age)) return StampVerdict::kTooOld;  // NaN too
  // On sim time a state may overtake its /clock (the sim stamps a state with the time it has
  // just stepped to; /clock reaches the node on another connection, later under load): a lead
  // within the age window is that lag, not a fault.
  const double lead = now_is_sim_time ? std::max(l.max_lead, l.max_age) : l.max_lead;
  if (!(-age <= lead)) return StampVerdict::kInFuture;
  return StampVerdict::kOk;
}

const char* toString(StampVerdict v) {
  switch (v) {
    case StampVerdict::kOk:
      return "ok";
    case StampVerdict::kUnstamped:
      return "unstamped";
    case StampVerdict::kTooOld:
      return "too old";
    case StampVerdict::kInFuture:
      return "in the future";
    case StampVerdict::kNotComparable:
      return "on another clock";
  }
  return "?";
}

}  // namespace agsp::leg_controller
