#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "agsp_sim/ant_model.h"

// MuJoCo's types, forward-declared so this header does not pull in mujoco.h.
struct mjModel_;
struct mjData_;

namespace agsp::sim {

/// \brief Sizes of the thesis's Table 1 module observation, which agsp_leg_controller's ModuleView
/// builds (agsp_learner's tests check that both agree). Kept here so that agsp_env can report
/// them without the sim depending on the controller package.
struct ObservationLayout {
  static constexpr int kBodyDim = 11;        ///< z, quaternion (4), linear and angular velocity
  static constexpr int kJointDimPerLeg = 4;  ///< hip angle, knee angle, hip and knee velocity
  static constexpr int kPredictionDim = 3;   ///< AGSP predicted dV (zeros without a predictor)
  static constexpr int kActionDimPerLeg = 2; ///< hip and knee torque
  static constexpr int moduleObsDim(int legs) { return kBodyDim + kJointDimPerLeg * legs + kPredictionDim; }
  static constexpr int centralizedObsDim(int legs) { return kBodyDim + kJointDimPerLeg * legs; }
};

/// \brief How the control cost is normalized.
enum class CtrlCostMode {
  kThesis,  ///< default: gym's 0.5*sum(a^2) for 4 legs, the thesis's 0.5*sum(a^2)/N for N > 4
  kSum,     ///< always gym's 0.5*sum(a^2)
  kPerLeg,  ///< always 0.5*sum(a^2)/N
};

/// \brief Parses "thesis" | "sum" | "per_leg"; throws std::invalid_argument otherwise.
CtrlCostMode parseCtrlCostMode(const std::string& name);
/// \brief Inverse of parseCtrlCostMode.
std::string toString(CtrlCostMode mode);

/// \brief AntEnv settings; defaults are gym Ant-v2's.
struct AntEnvConfig {
  AntModelSpec model;
  int frame_skip = 5;                 ///< MuJoCo steps per control step (dt = 0.05 s)
  int max_steps = 1000;               ///< truncation (not a terminal)
  double healthy_reward = 1.0;
  double healthy_z_min = 0.2;
  double healthy_z_max = 1.0;
  double ctrl_cost_weight = 0.5;
  CtrlCostMode ctrl_cost_mode = CtrlCostMode::kThesis;
  double contact_cost_weight = 0.5e-3;
  double contact_force_clip = 1.0;    ///< cfrc_ext is clipped to [-clip, clip] in the cost
  bool reset_noise = true;            ///< qpos + U(-s, s), qvel + s * N(0, 1)
  double reset_noise_scale = 0.1;
};

/// \brief Raw state of the ant after reset or a step. Joint values use MuJoCo's sign.
struct AntState {
  int step = 0;                            ///< control steps since reset
  double time = 0.0;                       ///< simulated time since reset [s]
  std::array<double, 3> position{};        ///< torso position, world [m] (qpos[0:3])
  std::array<double, 4> quaternion{};      ///< torso orientation w x y z (qpos[3:7])
  std::array<double, 3> linear_velocity{}; ///< world frame [m/s] (qvel[0:3])
  std::array<double, 3> angular_velocity{};///< torso frame [rad/s] (qvel[3:6])
  std::vector<double> hip_angle, knee_angle, hip_velocity, knee_velocity;  ///< N each
  std::vector<double> contact_forces;      ///< cfrc_ext, 6 per body (world body first) [N, Nm]
  std::vector<double> foot_force;          ///< N: norm of cfrc_ext force on each shin body [N]
};

/// \brief How an episode ended (kNone while it runs). The healthy range is the task's safety
/// envelope: the 8-leg ant's early ends are bounds above it, not falls.
enum class EndCause { kNone, kBelowRange, kAboveRange, kNonFinite, kTruncated };

/// \brief "running", "torso_below_range", "torso_above_range", "non_finite", "truncated".
const char* endCauseName(EndCause c);

/// \brief A leg's failure: kLimp, its motors give no torque; kLocked, its joints are held at
/// their angles when the failure began (needs AntModelSpec::lockable_joints) and its motors
/// give no torque.
enum class LegFault { kNone, kLimp, kLocked };

/// \brief Outcome of one control step. reward == forward + healthy - ctrl - contact.
struct StepResult {
  double reward = 0.0;
  double forward = 0.0;   ///< torso dx / dt (mjData.xpos right after the step, as gym)
  double healthy = 0.0;
  double ctrl = 0.0;      ///< cost, subtracted
  double contact = 0.0;   ///< cost, subtracted
  bool terminated = false;  ///< unhealthy: non-finite state or torso z outside the range
  bool truncated = false;   ///< reached max_steps without terminating
  bool non_finite = false;  ///< termination cause: MuJoCo diverged
  EndCause cause = EndCause::kNone;  ///< why the episode ended with this step
};

/// \brief The N-leg ant task with gym Ant-v2 semantics. Not thread-safe; one per thread.
///
/// Actions are 2N normalized torques in joint order (hip_0, knee_0, hip_1, ...), clipped to
/// [-1, 1]; a non-finite action throws std::invalid_argument and is never given to MuJoCo.
/// Steps do not allocate.
class AntEnv {
 public:
  /// \brief Builds the model from the generator; throws std::invalid_argument on a bad config.
  explicit AntEnv(const AntEnvConfig& config = AntEnvConfig());
  ~AntEnv();
  AntEnv(const AntEnv&) = delete;
  AntEnv& operator=(const AntEnv&) = delete;

  /// \brief Starts an episode from qpos0 (+ noise drawn from a generator seeded with seed).
  const AntState& reset(std::uint64_t seed);
  /// \brief Starts an episode from a given MuJoCo state (nq qpos, nv qvel values: the torso's
  /// free joint first, then hip_0, knee_0, hip_1, ...), e.g. a recorded or a mirrored one. The
  /// quaternion is normalized. Throws std::invalid_argument (naming the vector) on a wrong size
  /// or a non-finite value.
  const AntState& resetTo(const std::vector<double>& qpos, const std::vector<double>& qvel);
  /// \brief Applies the 2N actions for frame_skip MuJoCo steps. Throws std::invalid_argument on a
  /// wrong size or non-finite value, std::logic_error when the episode has ended.
  StepResult step(const double* action, std::size_t size);
  StepResult step(const std::vector<double>& action) { return step(action.data(), action.size()); }

  const AntState& state() const { return state_; }
  const AntEnvConfig& config() const { return config_; }
  const std::vector<LegInfo>& legs() const { return legs_; }
  int numLegs() const { return config_.model.legs; }
  int actionDim() const { return 2 * config_.model.legs; }
  double dt() const { return config_.model.timestep * config_.frame_skip; }
  bool done() const { return done_; }
  /// \brief Fails leg `leg` from the next step on (kNone repairs it). Every reset, resetTo and
  /// restore repairs all legs. Throws std::invalid_argument on a bad leg index, std::logic_error
  /// for kLocked on a model without lockable joints.
  void setLegFault(int leg, LegFault fault);
  LegFault legFault(int leg) const { return faults_.at(static_cast<std::size_t>(leg)); }
  /// \brief The action actually applied in the last step (after clipping; 0 for a failed leg).
  const std::vector<double>& lastAction() const { return last_action_; }
  /// \brief Torso x of the frame origin (mjData.xpos) that the forward reward differentiates.
  double torsoX() const;

  /// \brief Exact snapshot of the simulation (MuJoCo data and episode counters), so a
  /// checkpointed training resumes mid-episode with bit-identical results.
  std::vector<char> snapshot() const;
  /// \brief Restores a snapshot of an env with the same config; throws std::invalid_argument
  /// on a snapshot of another model or a truncated one.
  void restore(const std::vector<char>& snapshot);

  const mjModel_* model() const { return model_; }
  mjData_* data() { return data_; }

 private:
  void readState();
  void repairAllLegs();
  const AntState& startEpisode();  // after qpos/qvel are set: forward, counters, state
  double ctrlCost(const double* a) const;

  AntEnvConfig config_;
  std::vector<LegInfo> legs_;
  mjModel_* model_ = nullptr;
  mjData_* data_ = nullptr;
  int torso_body_ = -1;
  std::vector<int> hip_qpos_, knee_qpos_, hip_qvel_, knee_qvel_, shin_body_;
  AntState state_;
  std::vector<double> last_action_;
  std::vector<LegFault> faults_;
  std::vector<std::array<int, 2>> lock_eq_;  // per leg: hip and knee joint equality, or -1
  std::mt19937_64 rng_;
  bool done_ = true;
  int bad_warnings_ = 0;
};

/// \brief Reset seed of episode `episode` of a run with seed `seed` (agsp_train and the ROS sim
/// use the same sequence, so runs with one seed meet the same initial states).
inline std::uint64_t episodeSeed(std::uint64_t seed, long episode) {
  return seed * 1000003ULL + static_cast<std::uint64_t>(episode);
}

}  // namespace agsp::sim
