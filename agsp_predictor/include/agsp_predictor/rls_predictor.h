#pragma once

#include <iosfwd>
#include <vector>

namespace agsp::predictor {

/// \brief Classical baseline: a linear model dV = W^T [window; 1] fit online by recursive
/// least squares (a Kalman filter on the weights with a random-walk factor `forgetting`).
///
/// With forgetting 1 it converges to the exact least-squares fit, so it is exact on a linear
/// system once it has seen as many independent samples as it has features.
class RlsPredictor {
 public:
  /// \brief features: the window size (seq_len x token_dim); delta: initial P = I / delta.
  RlsPredictor(int features, double forgetting = 1.0, double delta = 1e-4);
  void predict(const float* window, float* dv) const;
  /// \brief One RLS step on (window, true dV).
  void update(const float* window, const float* dv);
  int features() const { return f_; }
  void save(std::ostream& out) const;
  void load(std::istream& in);

 private:
  int f_;  // features + 1 (bias)
  double lambda_;
  std::vector<double> w_;  // f x 3
  std::vector<double> p_;  // f x f
  mutable std::vector<double> x_, px_;
};

}  // namespace agsp::predictor
