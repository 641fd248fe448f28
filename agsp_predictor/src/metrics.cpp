#include "agsp_predictor/metrics.h"

#include <cmath>

namespace agsp::predictor {

void PredictionMetrics::add(const float* pred, const float* truth) {
  const double p[3] = {pred[0], pred[1], pred[2]}, t[3] = {truth[0], truth[1], truth[2]};
  add(p, t);
}

void PredictionMetrics::add(const double* pred, const double* truth) {
  ++n_;
  double l1_err = 0, l1_true = 0, l2_true_sq = 0;
  for (int i = 0; i < 3; ++i) {
    const double e = pred[i] - truth[i];
    abs_err_[i] += std::fabs(e);
    sq_err_[i] += e * e;
    sum_[i] += truth[i];
    const double t2 = truth[i] * truth[i];
    sum_sq_[i] += t2;
    l1_err += std::fabs(e);
    l1_true += std::fabs(truth[i]);
    l2_true_sq += t2;
  }
  if (l1_true >= min_change_) {
    const double ne = l1_err / l1_true;
    ++n_norm_;
    norm_err_sum_ += ne;
    n_within_ += ne <= 0.3 ? 1 : 0;
    const double ne_l2 = l1_err / std::sqrt(l2_true_sq);  // > 0: l1_true > 0
    norm_err_l2_sum_ += ne_l2;
    n_within_l2_ += ne_l2 <= 0.3 ? 1 : 0;
  }
}

double PredictionMetrics::normalizedError() const { return n_norm_ ? norm_err_sum_ / n_norm_ : 0.0; }
double PredictionMetrics::within30() const { return n_norm_ ? static_cast<double>(n_within_) / n_norm_ : 0.0; }
double PredictionMetrics::normalizedErrorL2() const {
  return n_norm_ ? norm_err_l2_sum_ / n_norm_ : 0.0;
}
double PredictionMetrics::within30L2() const {
  return n_norm_ ? static_cast<double>(n_within_l2_) / n_norm_ : 0.0;
}

std::array<double, 3> PredictionMetrics::mae() const {
  std::array<double, 3> m{};
  for (int i = 0; i < 3; ++i) m[i] = n_ ? abs_err_[i] / n_ : 0.0;
  return m;
}

std::array<double, 3> PredictionMetrics::r2() const {
  std::array<double, 3> r{};
  for (int i = 0; i < 3; ++i) {
    const double ss_tot = sum_sq_[i] - (n_ ? sum_[i] * sum_[i] / n_ : 0.0);
    r[i] = ss_tot > 0 ? 1.0 - sq_err_[i] / ss_tot : 0.0;
  }
  return r;
}

double PredictionMetrics::meanR2() const {
  const auto r = r2();
  return (r[0] + r[1] + r[2]) / 3.0;
}

}  // namespace agsp::predictor
