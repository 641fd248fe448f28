#pragma once

#include <array>
#include <iosfwd>
#include <vector>

#include "agsp_leg_controller/module_view.h"
#include "agsp_predictor/sequence.h"

namespace agsp::predictor {

/// \brief Builds the predictor's tokens from the robot's state and keeps the causal window.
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
/// Pooled tokens (`pooled`) do not depend on the leg count: the same body block (11, heading
/// frame), then each leg's 6 values (hip, knee, their velocities, the previous action's hip and
/// knee; normalized knee sign) averaged over the legs plain, times cos and times sin of the leg's
/// mount angle (18: a mean and the first Fourier moments around the body): 29 values on any
/// body, so one predictor serves a mix of bodies and new leg counts.
///
/// The input is the leg controllers' RobotState, so the same feed serves the trainer, the
/// evaluator and the predictor nodelet on a robot.
class TokenFeed {
 public:
  TokenFeed(const leg_controller::ModuleView& view, int seq_len, bool pooled = false);

  int tokenDim() const { return token_dim_; }
  int seqLen() const { return history_.seqLen(); }
  int windowSize() const { return history_.seqLen() * token_dim_; }
  /// \brief Values per token for `legs` legs: 11 + 4N body and joints + 2N actions.
  /// Pooled: 11 + 3 x 6 = 29 on any body.
  static int tokenDimFor(int legs, bool pooled = false) {
    using leg_controller::ModuleView;
    constexpr int per_leg = ModuleView::kJointDimPerLeg + ModuleView::kActionDimPerLeg;
    return ModuleView::kBodyDim + (pooled ? 3 * per_leg : per_leg * legs);
  }
  bool pooled() const { return pooled_; }
  /// \brief Starts an episode at state s.
  void start(const leg_controller::RobotState& s);
  /// \brief After a step: leg_actions (N x 2, normalized) were applied and the robot is at
  /// `next`. Keeps the finished (window, dV) pair and appends the token of `next`.
  void advance(const float* leg_actions, const leg_controller::RobotState& next);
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
  /// \brief The current step's yaw [rad] (heading frame -> world frame).
  double yaw() const { return yaw_; }
  /// \brief Exact state for checkpoints (window, last pair, last velocity).
  void save(std::ostream& out) const;
  void load(std::istream& in);

 private:
  void buildToken(const leg_controller::RobotState& s, const float* prev_actions);

  const leg_controller::ModuleView& view_;
  bool pooled_;
  int token_dim_;
  std::vector<float> full_;  // pooled: the whole-body observation the token is pooled from
  TokenHistory history_;
  std::vector<float> token_, last_window_;
  std::array<float, 3> last_target_{}, last_target_world_{};
  std::array<double, 3> velocity_{};
  double yaw_ = 0.0;
};

}  // namespace agsp::predictor
