#pragma once

#include <array>
#include <functional>
#include <iosfwd>
#include <vector>

#include "agsp_leg_controller/module_view.h"
#include "agsp_predictor/sequence.h"
#include "agsp_sim/ant_env.h"

namespace agsp::learner {

struct TrainConfig;
class AgentInterface;

/// \brief Builds the predictor's tokens from the env and keeps the causal window.
///
/// Token of step t: the whole-body observation of step t (11 + 4N, as the centralized agent
/// sees it, but in the torso's heading frame: yaw removed from the quaternion and from the
/// linear velocity) followed by the collective module actions of step t-1 (2N, normalized knee
/// sign; zeros at the start of an episode). The window ending at step t is the input of the
/// prediction of dV_t = v_{t+1} - v_t (torso linear velocity), which goes into every module's
/// observation of step t: the prediction never sees the step it predicts. Predictors learn dV
/// in the heading frame of step t (lastTarget); toWorld() turns a prediction into the world
/// frame with step t's yaw. Without the heading frame a predictor has to learn the rotation by
/// the ant's current heading and over-fits the headings of its training episodes.
///
/// With foot_force (config `agsp_foot_force`, off by default: the thesis's token has no contact
/// values) every token also carries log(1 + |F|) of each leg's shin contact force (N values,
/// AntState::foot_force, between the body values and the actions): the contacts decide how the
/// body accelerates but are a discontinuous function of the joint values.
///
/// With provisional (config `agsp_provisional_action`, off by default) every token ends with
/// 2N more values: the provisional collective action of its own step, set by
/// setProvisional() before the step's prediction (zeros until then). A module cannot send the
/// action of step t before the prediction of step t exists (it is chosen from it), but it can
/// send what it would do with the previous prediction: the deterministic policy's action with
/// the previous step's dV in its observation. The prediction stays causal (nothing from step
/// t+1) and sees the action whose effect it predicts, up to the exploration noise and the
/// change of the prediction between two steps.
class PredictorFeed {
 public:
  PredictorFeed(const leg_controller::ModuleView& view, int seq_len, bool foot_force = false,
                bool provisional = false);
  /// \brief The tokens a run's config asks for (agsp_seq_len, agsp_foot_force,
  /// agsp_provisional_action).
  PredictorFeed(const leg_controller::ModuleView& view, const TrainConfig& config);
  int tokenDim() const { return token_dim_; }
  bool footForce() const { return foot_force_; }
  bool provisional() const { return provisional_; }
  /// \brief With provisional: the current step's provisional collective action (N x 2,
  /// normalized, as advance() takes them) into the newest token, before the step's prediction.
  /// Throws std::logic_error without provisional or before start().
  void setProvisional(const float* leg_actions);
  int seqLen() const { return history_.seqLen(); }
  int windowSize() const { return history_.seqLen() * token_dim_; }
  /// \brief Starts an episode at state s.
  void start(const sim::AntState& s);
  /// \brief After a step: leg_actions (N x 2, normalized) were applied and the env is at `next`.
  /// Keeps the finished (window, dV) pair and appends the token of `next`.
  void advance(const float* leg_actions, const sim::AntState& next);
  /// \brief The window ending at the current step (input of the current prediction).
  const std::vector<float>& window() const { return history_.window(); }
  /// \brief The window and true dV (heading frame of its last step) of the last advance: a
  /// training pair; lastTargetWorld() is the same dV in the world frame.
  const std::vector<float>& lastWindow() const { return last_window_; }
  const float* lastTarget() const { return last_target_.data(); }
  const float* lastTargetWorld() const { return last_target_world_.data(); }
  /// \brief A heading-frame dV predicted from window() -> world frame (current step's yaw).
  void toWorld(const float* dv_heading, float* dv_world) const;
  /// \brief The newest token (for running statistics).
  const float* currentToken() const { return token_.data(); }
  /// \brief Exact state for checkpoints (window, last pair, last velocity).
  void save(std::ostream& out) const;
  void load(std::istream& in);

 private:
  void buildToken(const sim::AntState& s, const float* prev_actions);

  const leg_controller::ModuleView& view_;
  bool foot_force_, provisional_;
  int token_dim_;
  predictor::TokenHistory history_;
  leg_controller::RobotState robot_;
  std::vector<float> token_, last_window_;
  std::array<float, 3> last_target_{}, last_target_world_{};
  std::array<double, 3> velocity_{};
  double yaw_ = 0.0;
};

/// \brief The left-right mirror image of PredictorFeed tokens and targets: the same motion
/// reflected through the torso's heading-frame x-z plane (y -> -y), which the ant's body
/// permits exactly when its legs' mount angles are symmetric about the heading (every layout
/// legLayout() makes). Leg i trades places with the leg mounted at minus its angle; hip angles,
/// velocities and actions change sign, knee values (normalized sign) keep theirs; the heading-
/// frame quaternion (w, x, y, z) becomes (w, -x, y, -z), the linear velocity and dV
/// (x, -y, z), the torso-frame angular velocity (-x, y, -z). A mirrored (window, dV) pair is
/// a pair the simulator makes from the mirrored state and actions (tested), so a predictor can
/// be trained on both without an env step more (agsp_refine_predictor --mirror). The gait it
/// shows is the mirrored policy's, not the policy's own.
class TokenMirror {
 public:
  /// \brief For the tokens of a PredictorFeed(view, seq_len, foot_force, provisional). Throws
  /// std::invalid_argument for a leg layout that is not symmetric about the heading.
  TokenMirror(const leg_controller::ModuleView& view, bool foot_force, bool provisional);
  /// \brief The leg mounted at minus leg i's angle (an involution).
  int mirrorLeg(int leg) const { return mirror_leg_[leg]; }
  int tokenDim() const { return static_cast<int>(source_.size()); }
  /// \brief One token (tokenDim() values); in and out must not overlap.
  void token(const float* in, float* out) const;
  /// \brief `tokens` consecutive tokens (a window), each mirrored; in and out must not overlap.
  void window(const float* in, int tokens, float* out) const;
  /// \brief Heading-frame (or world-frame) dV, 3 values: (x, -y, z).
  static void target(const float* in, float* out);
  /// \brief The same for a dV in double precision (the trainer's world-frame predictions).
  static void target(const double* in, double* out);
  /// \brief The whole ant reflected through the world's x-z plane (y -> -y): position and
  /// linear velocity (x, -y, z), quaternion (w, -x, y, -z), torso-frame angular velocity
  /// (-x, y, -z), legs exchanged with their mirror legs (hips negated, knees and foot forces
  /// kept). Its heading-frame tokens are token() of the original's; contact_forces is left
  /// empty (no observation reads it). Forward progress along x is the same.
  void state(const sim::AntState& in, sim::AntState* out) const;
  /// \brief N x 2 leg actions (hip, knee; either sign convention) of the mirror image.
  void legActions(const float* in, float* out) const;
  /// \brief Appends the mirror images of all rows (windows of seq_len tokens, 3 targets each).
  void appendMirrored(std::vector<float>* windows, std::vector<float>* targets) const;

 private:
  std::vector<int> mirror_leg_;
  std::vector<int> source_;  // out[i] = sign_[i] * in[source_[i]]
  std::vector<float> sign_;
};

/// \brief The provisional collective action of a step (PredictorFeed::setProvisional): the
/// deterministic policy's action, clamped to [-1, 1], for the step's state with the previous
/// step's prediction in the dV slots (zeros at the start of an episode).
class ProvisionalAction {
 public:
  using Act = std::function<void(const float* obs, int rows, float* out)>;
  /// Puts N x 2 leg actions into the feed's newest token and predicts the step's world-frame dV
  /// (3 values) from that window.
  using Predict = std::function<void(const float* leg_actions, double* dv_world)>;
  explicit ProvisionalAction(AgentInterface& agent);
  /// \brief N x 2 leg actions (normalized, as PredictorFeed::advance takes them); prev_dv is
  /// world-frame (3 values) or null for an agent without dV slots. Valid until the next call.
  const float* compute(const sim::AntState& s, const double* prev_dv, const Act& act);
  /// \brief `passes` >= 1 passes (agsp_provisional_passes): pass 1 is compute(s, prev_dv, act);
  /// every further pass hands the last pass's action to `predict` and computes the action with
  /// that prediction, so the action in the token approaches the one the policy will take with
  /// the step's prediction (a fixed point, if the passes converge). The caller puts the result
  /// into the feed. Throws std::invalid_argument for passes < 1, or passes > 1 without `predict`.
  const float* compute(const sim::AntState& s, const double* prev_dv, const Act& act, int passes,
                       const Predict& predict);

 private:
  AgentInterface& agent_;
  std::vector<float> obs_, act_, legs_;
  std::vector<double> env_action_;
};

}  // namespace agsp::learner
