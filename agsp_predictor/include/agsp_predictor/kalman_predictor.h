#pragma once

#include <iosfwd>
#include <vector>

namespace agsp::predictor {

/// \brief Classical baseline: a linear model dV = W^T x + c over the flattened window x.
///
/// The weights are the posterior mean of a Kalman filter on constant weights with the prior
/// N(0, I / ridge) over *standardized* features, i.e. ridge regression with intercept on
/// z-scored inputs (a scale-free prior: raw features mix radians, m/s and actions, and several
/// are nearly collinear, so a prior on raw weights either does nothing or the wrong thing).
/// update() accumulates exponentially weighted sufficient statistics (sum 1, x, y, x x^T, x y^T;
/// `forgetting` 1 = all data weighs the same); fit() solves for W from them (Cholesky), so the
/// standardization always uses the statistics of the same data. Constant features (zero
/// variance) get zero weight. With a tiny ridge it is exact on a linear system once it has seen
/// as many independent samples as it has features.
class KalmanPredictor {
 public:
  /// \brief features: the window size (seq_len x token_dim); ridge: prior precision per sample
  /// in standardized units (the penalty is ridge x sample weight x |W|^2).
  KalmanPredictor(int features, double forgetting = 1.0, double ridge = 1e-3);
  /// \brief The prediction of the last fit() (zeros before the first).
  void predict(const float* window, float* dv) const;
  /// \brief Adds one (window, true dV) pair to the statistics (O(features^2)).
  void update(const float* window, const float* dv);
  /// \brief Solves for the weights from the statistics so far (O(features^3)); false (weights
  /// unchanged) before any data.
  bool fit();
  int features() const { return f_; }
  double sampleWeight() const { return n_; }
  void save(std::ostream& out) const;
  void load(std::istream& in);

 private:
  int f_;
  double forget_, ridge_;
  double n_ = 0.0;
  std::vector<double> sx_, sy_, sxx_, sxy_;  // sums; sxx_ f x f (upper triangle used), sxy_ f x 3
  std::vector<double> w_, c_;                // fitted: w_ f x 3 on raw features, c_ 3
};

}  // namespace agsp::predictor
