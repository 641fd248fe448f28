#pragma once

#include <array>
#include <vector>

namespace agsp::leg_controller {

/// \brief Where a leg is mounted and the sign of its knee joint (see agsp_sim::LegInfo).
struct LegGeometry {
  double angle_rad = 0.0;  ///< mount direction, CCW from the torso's +x axis
  double knee_sign = 1.0;  ///< +1 or -1: MuJoCo knee angle = knee_sign * normalized knee angle
};

/// \brief Leg geometry from mount angles in degrees and knee signs, one each per leg in leg
/// order (policy.json's leg_angles_deg / knee_sign, the nodelets' parameters); throws
/// std::invalid_argument when the two lists differ in length.
std::vector<LegGeometry> legGeometry(const std::vector<double>& angles_deg,
                                     const std::vector<double>& knee_sign);

/// \brief Robot state as the module view needs it; joint values in MuJoCo sign, leg order.
struct RobotState {
  double z = 0.0;                           ///< torso height [m]
  std::array<double, 4> quaternion{1, 0, 0, 0};  ///< torso orientation, w x y z, world frame
  std::array<double, 3> linear_velocity{};  ///< torso, world frame [m/s]
  std::array<double, 3> angular_velocity{}; ///< torso, torso frame [rad/s]
  std::vector<double> hip_angle, knee_angle, hip_velocity, knee_velocity;  ///< N each
};

/// \brief The thesis's Table 1 module observation and the per-leg action mapping.
///
/// Observation of leg i (11 + 4N + 3 values):
///  - body (11): torso z; the orientation of leg i's mount frame (torso frame yawed by the
///    leg's mount angle), w x y z; torso linear velocity (world frame); torso angular velocity
///    in leg i's mount frame;
///  - 4 per leg for legs i, i+1, ..., i+N-1 (mod N; indices increase clockwise): hip angle,
///    knee angle, hip velocity, knee velocity, knee values multiplied by the leg's knee sign
///    so every leg bends the same way for the same value;
///  - 3 predicted dV (AGSP), zeros when no prediction is given.
/// Because the body part is expressed in the leg's own mount frame, a state whose torso is
/// yawed by one leg spacing and whose legs are relabelled by one gives leg i+1 exactly the
/// observation leg i had: modules are interchangeable and one shared actor serves all. (Up to
/// the quaternion's sign: mount angles live in (-180, 180] degrees, so at the one step where the
/// next leg's angle wraps past 180 it gains 360 degrees and q becomes -q, the same rotation. The
/// sign is not canonicalized on purpose: forcing w >= 0 would make a rearward leg's input jump
/// whenever the torso yaws.) Leg actions (hip, knee) use the same normalized knee sign.
///
/// The local view (`neighbours` K >= 1) observes only the own leg and K neighbours on each
/// side: legs i, i+1, ..., i+K, then i-1, ..., i-K (11 + 4(2K+1) + 3 values), so its size and
/// meaning do not depend on the leg count and one actor can run on any body with 2K+1 <= N.
class ModuleView {
 public:
  static constexpr int kBodyDim = 11;
  static constexpr int kJointDimPerLeg = 4;
  static constexpr int kPredictionDim = 3;
  static constexpr int kActionDimPerLeg = 2;

  /// \brief `neighbours` 0: the full view (every leg); K >= 1: the local view. Throws
  /// std::invalid_argument for an odd or < 4 leg count, a knee sign not +-1, or 2K+1 > N.
  explicit ModuleView(const std::vector<LegGeometry>& legs, int neighbours = 0);

  int legs() const { return static_cast<int>(legs_.size()); }
  /// \brief Legs in a module's observation, as offsets from its own leg (mod N): 0, 1, ..., N-1
  /// for the full view, 0, 1, ..., K, -1, ..., -K for the local one. A joint critic sees the
  /// actions of the same legs in the same order.
  const std::vector<int>& observedOffsets() const { return offsets_; }
  int legsObserved() const { return static_cast<int>(offsets_.size()); }
  int obsDim() const { return kBodyDim + kJointDimPerLeg * legsObserved() + kPredictionDim; }
  int centralizedObsDim() const { return kBodyDim + kJointDimPerLeg * legs(); }
  int envActionDim() const { return kActionDimPerLeg * legs(); }
  const std::vector<LegGeometry>& geometry() const { return legs_; }

  /// \brief Writes leg `leg`'s obsDim() values; dv may be null (zeros). Throws on a bad leg index
  /// or a state whose joint vectors do not have N entries.
  void legObservation(const RobotState& s, int leg, const double* dv, float* out) const;
  /// \brief All N observations, row-major N x obsDim().
  void allLegObservations(const RobotState& s, const double* dv, float* out) const;
  /// \brief Whole-body observation (11 + 4N) in the torso frame, legs 0..N-1, for centralized TD3.
  void centralizedObservation(const RobotState& s, float* out) const;
  /// \brief N x 2 normalized leg actions -> the env's 2N actions (hip_0, knee_0, ...).
  void legActionsToEnv(const float* leg_actions, double* env_action) const;
  /// \brief One leg's (hip, knee) into its two slots of the env's action vector.
  void legActionToEnv(int leg, double hip, double knee, double* env_action) const;
  /// \brief Inverse of legActionsToEnv (env actions -> N x 2 normalized).
  void envToLegActions(const double* env_action, float* leg_actions) const;

 private:
  void checkState(const RobotState& s) const;
  void writeBody(const RobotState& s, double c, double sn, float* out) const;
  void writeJoints(const RobotState& s, int first_leg, const std::vector<int>& offsets,
                   float* out) const;

  std::vector<LegGeometry> legs_;
  std::vector<int> offsets_, all_offsets_;
  std::vector<double> cos_half_, sin_half_, cos_, sin_;
};

}  // namespace agsp::leg_controller
