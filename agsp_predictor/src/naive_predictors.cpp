#include "agsp_predictor/naive_predictors.h"

namespace agsp::predictor {

DeltaV deltaV(const std::array<double, 3>& v_now, const std::array<double, 3>& v_next) {
  return {v_next[0] - v_now[0], v_next[1] - v_now[1], v_next[2] - v_now[2]};
}

void NaivePredictor::reset() {
  prev_ = {};
  last_ = {};
  seen_ = 0;
}

void NaivePredictor::observe(const std::array<double, 3>& velocity) {
  prev_ = last_;
  last_ = velocity;
  ++seen_;
}

DeltaV NaivePredictor::predict() const {
  if (kind_ == Kind::kZero || seen_ < 2) return {0.0, 0.0, 0.0};
  return deltaV(prev_, last_);
}

}  // namespace agsp::predictor
