#include "agsp_learner/predictor_feed.h"

#include <algorithm>
#include <istream>
#include <ostream>
#include <stdexcept>

#include "agsp_learner/env_adapter.h"

namespace agsp::learner {

PredictorFeed::PredictorFeed(const leg_controller::ModuleView& view, int seq_len)
    : view_(view),
      token_dim_(view.centralizedObsDim() + view.envActionDim()),
      history_(seq_len, token_dim_),
      token_(token_dim_),
      last_window_(static_cast<std::size_t>(seq_len) * token_dim_) {}

void PredictorFeed::buildToken(const sim::AntState& s, const float* prev_actions) {
  toRobotState(s, &robot_);
  view_.centralizedObservation(robot_, token_.data());
  float* a = token_.data() + view_.centralizedObsDim();
  if (prev_actions) {
    std::copy_n(prev_actions, view_.envActionDim(), a);
  } else {
    std::fill_n(a, view_.envActionDim(), 0.0f);
  }
  velocity_ = s.linear_velocity;
}

void PredictorFeed::start(const sim::AntState& s) {
  history_.reset();
  buildToken(s, nullptr);
  history_.push(token_.data());
}

void PredictorFeed::advance(const float* leg_actions, const sim::AntState& next) {
  last_window_ = history_.window();
  for (int k = 0; k < 3; ++k) last_target_[k] = static_cast<float>(next.linear_velocity[k] - velocity_[k]);
  buildToken(next, leg_actions);
  history_.push(token_.data());
}

namespace {
void writeFloats(std::ostream& o, const float* p, std::size_t n) {
  o.write(reinterpret_cast<const char*>(p), static_cast<std::streamsize>(sizeof(float) * n));
}
void readFloats(std::istream& i, float* p, std::size_t n) {
  i.read(reinterpret_cast<char*>(p), static_cast<std::streamsize>(sizeof(float) * n));
}
}  // namespace

void PredictorFeed::save(std::ostream& out) const {
  const std::int32_t filled = history_.filled();
  out.write(reinterpret_cast<const char*>(&filled), sizeof(filled));
  writeFloats(out, history_.window().data(), history_.window().size());
  writeFloats(out, token_.data(), token_.size());
  writeFloats(out, last_window_.data(), last_window_.size());
  writeFloats(out, last_target_.data(), 3);
  out.write(reinterpret_cast<const char*>(velocity_.data()), sizeof(double) * 3);
}

void PredictorFeed::load(std::istream& in) {
  std::int32_t filled = 0;
  in.read(reinterpret_cast<char*>(&filled), sizeof(filled));
  std::vector<float> window(history_.window().size());
  readFloats(in, window.data(), window.size());
  readFloats(in, token_.data(), token_.size());
  readFloats(in, last_window_.data(), last_window_.size());
  readFloats(in, last_target_.data(), 3);
  in.read(reinterpret_cast<char*>(velocity_.data()), sizeof(double) * 3);
  if (!in) throw std::runtime_error("predictor feed state is truncated");
  history_.restore(window, filled);
}

}  // namespace agsp::learner
