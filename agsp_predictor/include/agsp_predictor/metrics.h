#pragma once

#include <array>
#include <cstdint>

namespace agsp::predictor {

/// \brief Accuracy of dV predictions, accumulated over steps.
///
/// normalized error (the thesis's): sum_i |pred_i - true_i| / sum_i |true_i|, averaged over the
/// scored steps, those whose true change is at least min_change (1e-3 m/s in L1 norm; smaller
/// changes make the ratio meaningless); within_30 is the fraction of them with a normalized error
/// <= 0.3. The "l2" variants divide the same sum by the Euclidean norm |dV|_2 instead (over the
/// same steps): the "divided by |dV|" reads either way, and |dV|_2 <= sum_i |true_i|, so
/// they are the stricter reading. MAE and R^2 are per axis over all steps.
class PredictionMetrics {
 public:
  explicit PredictionMetrics(double min_change = 1e-3) : min_change_(min_change) {}
  void add(const float* pred, const float* truth);
  void add(const double* pred, const double* truth);
  std::int64_t steps() const { return n_; }
  /// \brief Steps that enter the normalized errors (true change >= min_change).
  std::int64_t scoredSteps() const { return n_norm_; }
  double normalizedError() const;
  double within30() const;
  /// \brief As normalizedError() / within30(), divided by the Euclidean norm of the true dV.
  double normalizedErrorL2() const;
  double within30L2() const;
  std::array<double, 3> mae() const;
  std::array<double, 3> r2() const;
  double meanR2() const;

 private:
  double min_change_;
  std::int64_t n_ = 0, n_norm_ = 0, n_within_ = 0, n_within_l2_ = 0;
  double norm_err_sum_ = 0, norm_err_l2_sum_ = 0;
  std::array<double, 3> abs_err_{}, sq_err_{}, sum_{}, sum_sq_{};
};

}  // namespace agsp::predictor
