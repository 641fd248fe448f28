#include "agsp_predictor/kalman_predictor.h"

#include <cmath>
#include <istream>
#include <ostream>
#include <stdexcept>

#include "agsp_msgs/binary_io.h"

namespace agsp::predictor {

KalmanPredictor::KalmanPredictor(int features, double forgetting, double ridge)
    : f_(features),
      forget_(forgetting),
      ridge_(ridge),
      sx_(features, 0.0),
      sy_(3, 0.0),
      sxx_(static_cast<std::size_t>(features) * features, 0.0),
      sxy_(static_cast<std::size_t>(features) * 3, 0.0),
      w_(static_cast<std::size_t>(features) * 3, 0.0),
      c_(3, 0.0) {
  if (features < 1 || !(forgetting > 0 && forgetting <= 1) || !(ridge > 0)) {
    throw std::invalid_argument("KalmanPredictor: features >= 1, forgetting in (0, 1], ridge > 0");
  }
}

void KalmanPredictor::predict(const float* window, float* dv) const {
  for (int k = 0; k < 3; ++k) {
    double s = c_[k];
    for (int i = 0; i < f_; ++i) s += w_[static_cast<std::size_t>(i) * 3 + k] * window[i];
    dv[k] = static_cast<float>(s);
  }
}

void KalmanPredictor::update(const float* window, const float* dv) {
  if (forget_ < 1.0) {
    n_ *= forget_;
    for (auto& v : sx_) v *= forget_;
    for (auto& v : sy_) v *= forget_;
    for (auto& v : sxx_) v *= forget_;
    for (auto& v : sxy_) v *= forget_;
  }
  n_ += 1.0;
  for (int k = 0; k < 3; ++k) sy_[k] += dv[k];
  for (int i = 0; i < f_; ++i) {
    const double xi = window[i];
    sx_[i] += xi;
    double* row = &sxx_[static_cast<std::size_t>(i) * f_];
    for (int j = i; j < f_; ++j) row[j] += xi * window[j];
    for (int k = 0; k < 3; ++k) sxy_[static_cast<std::size_t>(i) * 3 + k] += xi * dv[k];
  }
}

bool KalmanPredictor::fit() {
  if (n_ <= 0.0) return false;
  const std::size_t f = static_cast<std::size_t>(f_);
  std::vector<double> mu(f), sd(f), a(f * f), b(f * 3);
  double ybar[3];
  for (int k = 0; k < 3; ++k) ybar[k] = sy_[k] / n_;
  for (std::size_t i = 0; i < f; ++i) {
    mu[i] = sx_[i] / n_;
    const double var = sxx_[i * f + i] / n_ - mu[i] * mu[i];
    sd[i] = var > 1e-12 ? std::sqrt(var) : 0.0;  // 0: a constant feature, left out
  }
  // Standardized Gram matrix + ridge (per unit sample weight) and right-hand side.
  for (std::size_t i = 0; i < f; ++i) {
    for (std::size_t j = i; j < f; ++j) {
      double g = 0.0;
      if (sd[i] > 0 && sd[j] > 0) g = (sxx_[i * f + j] / n_ - mu[i] * mu[j]) / (sd[i] * sd[j]);
      a[i * f + j] = a[j * f + i] = g;
    }
    a[i * f + i] += ridge_;
    for (int k = 0; k < 3; ++k)
      b[i * 3 + k] = sd[i] > 0 ? (sxy_[i * 3 + k] / n_ - mu[i] * ybar[k]) / sd[i] : 0.0;
  }
  // Cholesky a = L L^T in place (lower triangle); a + ridge I is positive definite.
  for (std::size_t j = 0; j < f; ++j) {
    double d = a[j * f + j];
    for (std::size_t p = 0; p < j; ++p) d -= a[j * f + p] * a[j * f + p];
    if (!(d > 0)) return false;  // cannot happen with ridge > 0 short of non-finite data
    d = std::sqrt(d);
    a[j * f + j] = d;
    for (std::size_t i = j + 1; i < f; ++i) {
      double s = a[i * f + j];
      for (std::size_t p = 0; p < j; ++p) s -= a[i * f + p] * a[j * f + p];
      a[i * f + j] = s / d;
    }
  }
  for (int k = 0; k < 3; ++k) {  // forward then backward substitution, column k of b
    for (std::size_t i = 0; i < f; ++i) {
      double s = b[i * 3 + k];
      for (std::size_t p = 0; p < i; ++p) s -= a[i * f + p] * b[p * 3 + k];
      b[i * 3 + k] = s / a[i * f + i];
    }
    for (std::size_t i = f; i-- > 0;) {
      double s = b[i * 3 + k];
      for (std::size_t p = i + 1; p < f; ++p) s -= a[p * f + i] * b[p * 3 + k];
      b[i * 3 + k] = s / a[i * f + i];
    }
  }
  // Back to raw features: dV = ybar + sum_i beta_i (x_i - mu_i) / sd_i.
  for (int k = 0; k < 3; ++k) {
    double c = ybar[k];
    for (std::size_t i = 0; i < f; ++i) {
      const double w = sd[i] > 0 ? b[i * 3 + k] / sd[i] : 0.0;
      w_[i * 3 + k] = w;
      c -= w * mu[i];
    }
    c_[k] = c;
  }
  return true;
}

void KalmanPredictor::save(std::ostream& out) const {
  binary::put(out, f_);
  binary::put(out, n_);
  for (const auto* v : {&sx_, &sy_, &sxx_, &sxy_, &w_, &c_}) binary::putArray(out, v->data(), v->size());
}

void KalmanPredictor::load(std::istream& in) {
  int f = 0;
  binary::get(in, f);
  if (!in || f != f_) throw std::runtime_error("Kalman predictor state has another feature count");
  binary::get(in, n_);
  for (auto* v : {&sx_, &sy_, &sxx_, &sxy_, &w_, &c_}) binary::getArray(in, v->data(), v->size());
  if (!in) throw std::runtime_error("Kalman predictor state is truncated");
}

}  // namespace agsp::predictor
