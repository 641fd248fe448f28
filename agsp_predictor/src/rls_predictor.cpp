#include "agsp_predictor/rls_predictor.h"

#include <istream>
#include <ostream>
#include <stdexcept>

namespace agsp::predictor {

RlsPredictor::RlsPredictor(int features, double forgetting, double delta)
    : f_(features + 1), lambda_(forgetting), w_(static_cast<std::size_t>(f_) * 3, 0.0),
      p_(static_cast<std::size_t>(f_) * f_, 0.0), x_(f_), px_(f_) {
  if (features < 1 || !(forgetting > 0 && forgetting <= 1) || !(delta > 0)) {
    throw std::invalid_argument("RlsPredictor: features >= 1, forgetting in (0, 1], delta > 0");
  }
  for (int i = 0; i < f_; ++i) p_[static_cast<std::size_t>(i) * f_ + i] = 1.0 / delta;
}

void RlsPredictor::predict(const float* window, float* dv) const {
  for (int k = 0; k < 3; ++k) {
    double s = w_[static_cast<std::size_t>(f_ - 1) * 3 + k];
    for (int i = 0; i < f_ - 1; ++i) s += w_[static_cast<std::size_t>(i) * 3 + k] * window[i];
    dv[k] = static_cast<float>(s);
  }
}

void RlsPredictor::update(const float* window, const float* dv) {
  for (int i = 0; i < f_ - 1; ++i) x_[i] = window[i];
  x_[f_ - 1] = 1.0;
  // gain k = P x / (lambda + x^T P x); W += k e^T; P = (P - k x^T P) / lambda
  double xpx = 0;
  for (int i = 0; i < f_; ++i) {
    double s = 0;
    const double* row = &p_[static_cast<std::size_t>(i) * f_];
    for (int j = 0; j < f_; ++j) s += row[j] * x_[j];
    px_[i] = s;
    xpx += x_[i] * s;
  }
  const double denom = lambda_ + xpx;
  double e[3];
  for (int k = 0; k < 3; ++k) {
    double s = 0;
    for (int i = 0; i < f_; ++i) s += w_[static_cast<std::size_t>(i) * 3 + k] * x_[i];
    e[k] = dv[k] - s;
  }
  for (int i = 0; i < f_; ++i) {
    const double g = px_[i] / denom;
    for (int k = 0; k < 3; ++k) w_[static_cast<std::size_t>(i) * 3 + k] += g * e[k];
  }
  // P is symmetric, so x^T P = (P x)^T. Update the upper triangle and mirror it: plain RLS
  // loses P's symmetry (and then its definiteness) to rounding over many thousands of updates.
  for (int i = 0; i < f_; ++i) {
    const double gi = px_[i] / denom;
    for (int j = i; j < f_; ++j) {
      const double v = (p_[static_cast<std::size_t>(i) * f_ + j] - gi * px_[j]) / lambda_;
      p_[static_cast<std::size_t>(i) * f_ + j] = v;
      p_[static_cast<std::size_t>(j) * f_ + i] = v;
    }
  }
}

void RlsPredictor::save(std::ostream& out) const {
  out.write(reinterpret_cast<const char*>(&f_), sizeof(f_));
  out.write(reinterpret_cast<const char*>(w_.data()), static_cast<std::streamsize>(sizeof(double) * w_.size()));
  out.write(reinterpret_cast<const char*>(p_.data()), static_cast<std::streamsize>(sizeof(double) * p_.size()));
}

void RlsPredictor::load(std::istream& in) {
  int f = 0;
  in.read(reinterpret_cast<char*>(&f), sizeof(f));
  if (!in || f != f_) throw std::runtime_error("RLS predictor state has another feature count");
  in.read(reinterpret_cast<char*>(w_.data()), static_cast<std::streamsize>(sizeof(double) * w_.size()));
  in.read(reinterpret_cast<char*>(p_.data()), static_cast<std::streamsize>(sizeof(double) * p_.size()));
  if (!in) throw std::runtime_error("RLS predictor state is truncated");
}

}  // namespace agsp::predictor
