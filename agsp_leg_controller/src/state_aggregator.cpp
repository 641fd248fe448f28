#include "agsp_leg_controller/state_aggregator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <utility>

namespace agsp::leg_controller {

std::array<double, 3> rotate(const std::array<double, 4>& q, const std::array<double, 3>& v) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  return {
      (1 - 2 * (y * y + z * z)) * v[0] + 2 * (x * y - w * z) * v[1] + 2 * (x * z + w * y) * v[2],
      2 * (x * y + w * z) * v[0] + (1 - 2 * (x * x + z * z)) * v[1] + 2 * (y * z - w * x) * v[2],
      2 * (x * z - w * y) * v[0] + 2 * (y * z + w * x) * v[1] + (1 - 2 * (x * x + y * y)) * v[2]};
}

StateAggregator::Config StateAggregator::Config::defaults(int legs) {
  Config c;
  c.legs = legs;
  for (int i = 0; i < legs; ++i) {
    c.hip_joints.push_back("hip_" + std::to_string(i));
    c.knee_joints.push_back("knee_" + std::to_string(i));
  }
  c.knee_sign_flip.assign(std::max(legs, 0), 1.0);
  return c;
}

StateAggregator::StateAggregator(Config c) : config_(std::move(c)) {
  const auto bad = [](const std::string& field, const std::string& form) {
    throw std::invalid_argument("StateAggregator: " + field + " must be " + form);
  };
  const int n = config_.legs;
  if (n < 4 || n % 2) bad("legs", "an even integer >= 4");
  if (static_cast<int>(config_.hip_joints.size()) != n) bad("hip_joints", "a list of legs names");
  if (static_cast<int>(config_.knee_joints.size()) != n) bad("knee_joints", "a list of legs names");
  if (static_cast<int>(config_.knee_sign_flip.size()) != n)
    bad("knee_sign_flip", "a list of legs values");
  for (double f : config_.knee_sign_flip) {
    if (f != 1.0 && f != -1.0) bad("knee_sign_flip", "a list of 1 or -1");
  }
  if (!(std::isfinite(config_.odom_timeout) && config_.odom_timeout > 0))
    bad("odom_timeout", "seconds > 0");
  if (!(std::isfinite(config_.control_period) && config_.control_period >= 0))
    bad("control_period", "seconds >= 0");
  const std::string f = config_.limits.invalidField();
  if (!f.empty()) bad("limits." + f, "a positive finite number (heights: finite, min < max)");
  last_action_.assign(2 * n, 0.0);
  hip_slot_.resize(n);
  knee_slot_.resize(n);
  error_.reserve(256);
}

void StateAggregator::setOdometry(const OdometryInput& o, double received) {
  odom_ = o;
  have_odom_ = true;
  odom_received_ = received;
}

bool StateAggregator::recordCommand(int leg, double hip, double knee, double* robot_hip,
                                    double* robot_knee) {
  if (!(leg >= 0 && leg < config_.legs && std::isfinite(hip) && std::isfinite(knee))) return false;
  // What the actuators get, a watchdog's zero included (model sign, as the policies saw it).
  last_action_[2 * leg] = hip;
  last_action_[2 * leg + 1] = knee;
  *robot_hip = std::clamp(hip, -1.0, 1.0);
  *robot_knee = config_.knee_sign_flip[leg] * std::clamp(knee, -1.0, 1.0);
  return true;
}

StateAggregator::Result StateAggregator::reject(Rejection r, std::string why) {
  rejection_ = r;
  error_ = std::move(why);
  return Result::kRejected;
}

bool StateAggregator::mapNames(const JointInput& j) {
  bool same = names_.size() == j.name.size;
  for (std::size_t k = 0; same && k < j.name.size; ++k) same = names_[k] == j.name[k];
  if (same && !names_.empty()) return true;
  names_.assign(j.name.data, j.name.data + j.name.size);
  const auto find = [&](const std::string& n, std::size_t* slot) {
    const auto it = std::find(names_.begin(), names_.end(), n);
    *slot = static_cast<std::size_t>(it - names_.begin());
    return it != names_.end();
  };
  for (int i = 0; i < config_.legs; ++i) {
    if (!find(config_.hip_joints[i], &hip_slot_[i]) ||
        !find(config_.knee_joints[i], &knee_slot_[i])) {
      const std::string& missing =
          hip_slot_[i] == names_.size() ? config_.hip_joints[i] : config_.knee_joints[i];
      names_.clear();  // map again next time
      rejection_ = Rejection::kMissingJoint;
      error_ = "JointState rejected: it lacks joint '" + missing + "'";
      return false;
    }
  }
  return true;
}

StateAggregator::Result StateAggregator::update(const JointInput& j, double now,
                                                AggregatedState* out) {
  char b[256];
  if (j.name.size != j.position.size || (!j.velocity.empty() && j.velocity.size != j.name.size)) {
    std::snprintf(b, sizeof b, "JointState rejected: %zu names, %zu positions, %zu velocities",
                  j.name.size, j.position.size, j.velocity.size);
    return reject(Rejection::kMalformed, b);
  }
  if (!have_odom_) {
    rejection_ = Rejection::kNone;
    error_ = "no Odometry yet: no AntState";
    return Result::kNoOdometry;
  }
  if (j.velocity.empty() && !config_.allow_missing_velocity) {
    return reject(
        Rejection::kNoVelocity,
        "JointState rejected: it has no velocities (set ~allow_missing_velocity to run on zeros)");
  }
  const double timeout = config_.odom_timeout;
  if (j.stamp == 0.0 || odom_.stamp == 0.0) {
    // Unstamped: the Odometry's age on arrival is all there is to tell a dead odometry source by.
    const double age = now - odom_received_;
    if (!(age <= timeout)) {
      std::snprintf(b, sizeof b,
                    "no Odometry for %.3f s (odom_timeout %.3f, unstamped messages): no AntState",
                    age, timeout);
      return reject(Rejection::kStaleOdometry, b);
    }
  } else if (!(std::abs(j.stamp - odom_.stamp) <= timeout)) {
    std::snprintf(b, sizeof b,
                  "Odometry is %.3f s away from the JointState (odom_timeout %.3f): no AntState",
                  j.stamp - odom_.stamp, timeout);
    return reject(Rejection::kStaleOdometry, b);
  }
  const auto& q = odom_.orientation;
  const double q_norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  const double tol = config_.limits.quaternion_norm_tolerance;
  if (!(std::abs(q_norm - 1.0) <= tol)) {  // also NaN; all zeros is nav_msgs' "no orientation"
    std::snprintf(b, sizeof b,
                  "Odometry orientation is not a unit quaternion (norm %.4f, tolerance %g): no "
                  "AntState",
                  q_norm, tol);
    return reject(Rejection::kOrientation, b);
  }
  const double t = j.stamp == 0.0 ? now : j.stamp;
  const double period = config_.control_period;
  const bool restart = !have_due_ || t < next_due_ - 2 * period;
  if (period > 0 && !restart && t < next_due_ - 0.1 * period) return Result::kNotDue;
  if (!mapNames(j)) return Result::kRejected;
  // Non-finite joint values are named: a driver's one broken encoder must be findable.
  const int n = config_.legs;
  for (int i = 0; i < n; ++i) {
    const std::pair<const std::string*, std::size_t> joints[] = {
        {&config_.hip_joints[i], hip_slot_[i]}, {&config_.knee_joints[i], knee_slot_[i]}};
    for (const auto& [name, k] : joints) {
      const double p = j.position[k], v = j.velocity.empty() ? 0.0 : j.velocity[k];
      if (!std::isfinite(p) || !std::isfinite(v)) {
        std::snprintf(b, sizeof b,
                      "JointState rejected: joint '%s' is not finite (position %g, velocity %g)",
                      name->c_str(), p, v);
        return reject(Rejection::kNonFinite, b);
      }
    }
  }
  const double body[] = {
      odom_.position[0],         odom_.position[1],         odom_.position[2],
      odom_.linear_velocity[0],  odom_.linear_velocity[1],  odom_.linear_velocity[2],
      odom_.angular_velocity[0], odom_.angular_velocity[1], odom_.angular_velocity[2]};
  for (double v : body) {
    if (!std::isfinite(v))
      return reject(Rejection::kNonFinite, "Odometry pose or twist is not finite: no AntState");
  }
  RobotState& r = out->robot;
  r.hip_angle.resize(n);
  r.knee_angle.resize(n);
  r.hip_velocity.resize(n);
  r.knee_velocity.resize(n);
  for (int i = 0; i < n; ++i) {
    const double flip = config_.knee_sign_flip[i];
    r.hip_angle[i] = j.position[hip_slot_[i]];
    r.knee_angle[i] = flip * j.position[knee_slot_[i]];
    r.hip_velocity[i] = j.velocity.empty() ? 0.0 : j.velocity[hip_slot_[i]];
    r.knee_velocity[i] = j.velocity.empty() ? 0.0 : flip * j.velocity[knee_slot_[i]];
  }
  // Estimators drift slightly off the unit sphere: normalize before using the rotation.
  r.quaternion = {q[0] / q_norm, q[1] / q_norm, q[2] / q_norm, q[3] / q_norm};
  r.z = odom_.position[2];
  r.linear_velocity = rotate(r.quaternion, odom_.linear_velocity);  // body -> world
  r.angular_velocity = odom_.angular_velocity;                      // stays in the torso frame
  const Implausible bad = checkPlausible(r, config_.limits);
  if (bad) {
    std::string why = "implausible state: " + bad.describe(config_.limits);
    if (bad.index >= 0) {
      const bool hip = bad.field[0] == 'h';
      why += " (joint '" + (hip ? config_.hip_joints : config_.knee_joints)[bad.index] + "')";
    }
    return reject(Rejection::kImplausible, why + ": no AntState");
  }
  rejection_ = Rejection::kNone;
  out->stamp = t;
  out->position = odom_.position;
  out->last_action = last_action_;
  out->step = step_++;
  if (period > 0) {  // only a published state moves the schedule on
    next_due_ = restart || t > next_due_ + period ? t + period : next_due_ + period;
    have_due_ = true;
  }
  return Result::kPublish;
}

}  // namespace agsp::leg_controller
