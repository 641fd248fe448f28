#pragma once
// Plausibility of finite input (safety envelope of the controllers) and of message stamps.
#include <string>

#include "agsp_leg_controller/module_view.h"

namespace agsp::leg_controller {

/// \brief Bounds beyond which a finite state is taken for a sensor or estimator fault.
///
/// The defaults are generous for the ant: the sim ends an episode when the torso leaves
/// z in [0.2, 1.0] and its walking gaits stay well below these speeds, so only a broken input
/// (1e30, a flipped unit, a zero quaternion) is refused. Velocities are bounded by their
/// Euclidean norm (linear, angular) or per joint.
struct PlausibilityLimits {
  double max_linear_velocity = 20.0;   ///< |v| of the torso [m/s]
  double max_angular_velocity = 50.0;  ///< |w| of the torso [rad/s]
  double max_joint_velocity = 100.0;   ///< |qdot| of any hip or knee [rad/s]
  double max_joint_position = 3.2;  ///< |q| of any hip or knee [rad] (ant joints cannot turn over)
  double quaternion_norm_tolerance = 0.01;  ///< accepted | |q| - 1 |
  double min_torso_height = -1.0;  ///< torso z [m] (the odometry frame may not sit on the ground)
  double max_torso_height = 3.0;   ///< torso z [m]

  /// \brief Empty when every bound is a positive finite number and the height range is ordered;
  /// otherwise the name of the first bad field.
  std::string invalidField() const;
};

/// \brief The first value of a state outside its bounds (or not finite).
struct Implausible {
  const char* field = nullptr;  ///< RobotState field name; null: the state is plausible
  int index = -1;               ///< leg index of a joint field, -1 otherwise
  double value = 0.0;           ///< the offending value (a norm for vectors)
  explicit operator bool() const { return field != nullptr; }
  /// \brief "linear_velocity norm 1e+30 (limit 20)"-style text, for error messages only.
  std::string describe(const PlausibilityLimits& l) const;
};

/// \brief Checks torso height, quaternion norm, velocity norms and joint values against `l`;
/// non-finite values fail too. No allocation.
Implausible checkPlausible(const RobotState& s, const PlausibilityLimits& l);

/// \brief How old a message stamp may be and how far ahead of "now" (clock skew, a state that
/// overtakes its /clock message).
struct StampLimits {
  double max_age = 0.5;   ///< [s]
  double max_lead = 0.1;  ///< [s]
};

/// \brief Outcome of checkStamp().
enum class StampVerdict {
  kOk,
  kUnstamped,      ///< stamp 0: no time to check
  kTooOld,         ///< older than max_age
  kInFuture,       ///< more than max_lead ahead
  kNotComparable,  ///< now and the stamp are on different clocks (see checkStamp)
};

/// \brief Stamp check. `now` is the node's clock (sim time when `now_is_sim_time`). A sim-time
/// `now` of 0 means no /clock has arrived yet; a wall-clock `now` with a stamp before
/// kEarliestWallStamp means the stamp comes from a simulated clock the node does not follow
/// (/use_sim_time false while a simulator stamps with its own time): both are kNotComparable,
/// and the caller decides (skip, or reject when the check is forced on). On sim time a state
/// may lead its /clock by up to max(max_lead, max_age): the clock's messages lag the states'
/// under load, which is no fault of the state.
StampVerdict checkStamp(double stamp, double now, bool now_is_sim_time, const StampLimits& l);

/// \brief 2001-09-09 (1e9 s after the epoch): no wall clock of a running robot is earlier, and
/// no simulated clock (the suite's sim starts at 1 s) reaches it.
constexpr double kEarliestWallStamp = 1e9;

/// \brief "too old", "in the future", ... for log messages.
const char* toString(StampVerdict v);

}  // namespace agsp::leg_controller
