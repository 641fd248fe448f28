#pragma once

#include <array>

namespace agsp::predictor {

/// \brief Change of the torso's linear velocity over one control step (world frame) [m/s].
using DeltaV = std::array<double, 3>;

/// \brief The prediction target: v_next - v_now.
DeltaV deltaV(const std::array<double, 3>& v_now, const std::array<double, 3>& v_next);

/// \brief Naive reference predictors that every learned predictor must beat.
///
/// "zero" always predicts no change; "last" predicts that the next change equals the last
/// observed one. Both see only past velocities (causal).
class NaivePredictor {
 public:
  enum class Kind { kZero, kLast };
  explicit NaivePredictor(Kind kind) : kind_(kind) {}

  /// \brief Forgets the history (start of an episode).
  void reset();
  /// \brief Feeds the velocity of the current step.
  void observe(const std::array<double, 3>& velocity);
  /// \brief Predicted dV for the coming step.
  DeltaV predict() const;

 private:
  Kind kind_;
  std::array<double, 3> prev_{}, last_{};
  int seen_ = 0;
};

}  // namespace agsp::predictor
