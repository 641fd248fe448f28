#pragma once
// Hardware input without ROS: joint readings + torso odometry -> RobotState, one per control
// period; the legs' commands back in the robot's joint sign.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "agsp_leg_controller/module_view.h"
#include "agsp_leg_controller/plausibility.h"

namespace agsp::leg_controller {

/// \brief A read-only view of `size` contiguous values (a message's array, not copied).
template <typename T>
struct ArrayView {
  const T* data = nullptr;
  std::size_t size = 0;
  bool empty() const { return size == 0; }
  const T& operator[](std::size_t i) const { return data[i]; }
};

/// \brief One joint reading (sensor_msgs/JointState's arrays); velocity may be empty.
struct JointInput {
  double stamp = 0.0;  ///< [s]; 0 = unstamped
  ArrayView<std::string> name;
  ArrayView<double> position, velocity;
};

/// \brief Torso odometry (nav_msgs/Odometry): pose in the world frame, twist in the body frame.
struct OdometryInput {
  double stamp = 0.0;                             ///< [s]; 0 = unstamped
  std::array<double, 3> position{};               ///< [m]
  std::array<double, 4> orientation{1, 0, 0, 0};  ///< w x y z
  std::array<double, 3> linear_velocity{};        ///< body frame [m/s]
  std::array<double, 3> angular_velocity{};       ///< body frame [rad/s]
};

/// \brief What the aggregator publishes for one control step (an AntState's content).
struct AggregatedState {
  double stamp = 0.0;                ///< the JointState's stamp (arrival time when unstamped)
  std::uint32_t step = 0;            ///< counts published states
  std::array<double, 3> position{};  ///< torso, world frame [m]
  RobotState robot;                  ///< quaternion normalized, linear velocity in the world frame
  std::vector<double> last_action;   ///< 2N: the latest command of each leg, model sign
};

/// \brief Rotates a body-frame vector into the world frame with the unit quaternion q (w x y z).
std::array<double, 3> rotate(const std::array<double, 4>& q, const std::array<double, 3>& v);

/// \brief Turns joint readings and odometry into RobotStates for the leg controllers (ROS-free
/// core of StateAggregatorNodelet).
///
/// At most one state per control period (by JointState stamp, or arrival time when unstamped),
/// on a schedule of due times so a fast driver gives the period on average; a tenth of a period
/// early counts as on time, and a clock that jumps back by more than two periods starts a new
/// schedule. Knee values are multiplied by knee_sign_flip (robot -> model sign). A JointState
/// that lacks a configured joint or has a non-finite value of one, an Odometry that is stale
/// (against the JointState's stamp, or its arrival when either is unstamped), not a unit
/// quaternion or not finite, and an implausible result (checkPlausible) are rejected with a
/// message naming the cause. Not thread-safe: one caller (the nodelet's callback queue).
class StateAggregator {
 public:
  struct Config {
    int legs = 4;                                      ///< even, >= 4
    std::vector<std::string> hip_joints, knee_joints;  ///< N names each, leg order
    std::vector<double> knee_sign_flip;                ///< N values, each +1 or -1
    double odom_timeout = 0.2;                         ///< [s] > 0
    bool allow_missing_velocity = false;               ///< JointState without velocities -> zeros
    double control_period = 0.05;                      ///< [s] >= 0; 0: a state per JointState
    PlausibilityLimits limits;
    /// \brief hip_<i> / knee_<i> names and +1 flips for `legs` legs.
    static Config defaults(int legs);
  };

  /// \brief Outcome of update().
  enum class Result {
    kPublish,     ///< `out` holds the state of this control step
    kNotDue,      ///< inside the current control period: nothing to do (not an error)
    kNoOdometry,  ///< no Odometry yet
    kRejected,    ///< error() says why
  };

  /// \brief Why update() rejected its input (so a shell can throttle each cause on its own:
  /// one cause must not hide another).
  enum class Rejection {
    kNone,
    kMalformed,      ///< array sizes disagree
    kNoVelocity,     ///< no velocities and allow_missing_velocity is false
    kStaleOdometry,  ///< Odometry too far from the JointState (or too old on arrival)
    kOrientation,    ///< Odometry orientation not a unit quaternion
    kMissingJoint,   ///< a configured joint is not in the JointState
    kNonFinite,      ///< a joint or odometry value is NaN or infinite
    kImplausible,    ///< outside the plausibility limits
  };

  /// \brief Throws std::invalid_argument naming the first bad field of `c`.
  explicit StateAggregator(Config c);

  /// \brief Stores the latest odometry; `received` is the arrival time on the clock given to
  /// update() (for unstamped messages).
  void setOdometry(const OdometryInput& o, double received);
  /// \brief Records leg `leg`'s command (model sign) for last_action and converts it to the
  /// robot's sign, clamped to [-1, 1]. False (nothing recorded) for a bad leg or a non-finite
  /// effort.
  bool recordCommand(int leg, double hip, double knee, double* robot_hip, double* robot_knee);

  /// \brief Assembles the state of one JointState; `now` is the arrival time [s] (used when a
  /// message is unstamped). No allocation after the first call except on a rejection.
  Result update(const JointInput& j, double now, AggregatedState* out);

  /// \brief Why the last update() was rejected (or found no odometry).
  const std::string& error() const { return error_; }
  /// \brief The cause of the last rejection (kNone after a published state).
  Rejection rejection() const { return rejection_; }
  const Config& config() const { return config_; }

 private:
  Result reject(Rejection r, std::string why);

  Config config_;
  OdometryInput odom_;
  bool have_odom_ = false;
  double odom_received_ = 0.0;
  std::vector<double> last_action_;
  double next_due_ = 0.0;
  bool have_due_ = false;
  std::uint32_t step_ = 0;
  bool mapNames(const JointInput& j);

  // Where each configured joint sits in the JointState; rebuilt only when the names change.
  std::vector<std::string> names_;
  std::vector<std::size_t> hip_slot_, knee_slot_;
  std::string error_;
  Rejection rejection_ = Rejection::kNone;
};

}  // namespace agsp::leg_controller
