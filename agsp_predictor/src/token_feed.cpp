#include "agsp_predictor/token_feed.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>

#include "agsp_msgs/binary_io.h"

namespace agsp::predictor {

TokenFeed::TokenFeed(const leg_controller::ModuleView& view, int seq_len, bool pooled)
    : view_(view),
      pooled_(pooled),
      token_dim_(tokenDimFor(view.legs(), pooled)),
      full_(pooled ? static_cast<std::size_t>(view.centralizedObsDim()) : 0),
      history_(seq_len, token_dim_),
      token_(token_dim_),
      last_window_(static_cast<std::size_t>(seq_len) * token_dim_) {}

void TokenFeed::buildToken(const leg_controller::RobotState& s, const float* prev_actions) {
  if (pooled_) {
    view_.centralizedObservation(s, full_.data());
    std::copy_n(full_.data(), leg_controller::ModuleView::kBodyDim, token_.data());
  } else {
    view_.centralizedObservation(s, token_.data());
  }
  // Heading frame: remove the torso's yaw from the orientation and the linear velocity, so the
  // same motion looks the same whichever way the ant happens to face.
  const auto& q = s.quaternion;
  yaw_ = std::atan2(2.0 * (q[0] * q[3] + q[1] * q[2]), 1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]));
  const double ch = std::cos(0.5 * yaw_), sh = -std::sin(0.5 * yaw_);  // q_z(-yaw) (x) q
  token_[1] = static_cast<float>(ch * q[0] - sh * q[3]);
  token_[2] = static_cast<float>(ch * q[1] - sh * q[2]);
  token_[3] = static_cast<float>(ch * q[2] + sh * q[1]);
  token_[4] = static_cast<float>(ch * q[3] + sh * q[0]);
  // q and -q are one orientation, and q_z(-yaw) flips sign where the extracted yaw wraps at
  // +-180 deg: the yaw-free rest (pitch, roll) always has a non-negative w, so take that sign.
  if (token_[1] < 0.0f)
    for (int k = 1; k <= 4; ++k) token_[k] = -token_[k];
  const double c = std::cos(yaw_), sn = std::sin(yaw_);
  const auto& v = s.linear_velocity;
  token_[5] = static_cast<float>(c * v[0] + sn * v[1]);
  token_[6] = static_cast<float>(-sn * v[0] + c * v[1]);
  token_[7] = static_cast<float>(v[2]);
  if (pooled_) {
    using leg_controller::ModuleView;
    constexpr int joints = ModuleView::kJointDimPerLeg,
                  per_leg = joints + ModuleView::kActionDimPerLeg;
    float* mean = token_.data() + ModuleView::kBodyDim;
    float *cos_m = mean + per_leg, *sin_m = cos_m + per_leg;
    std::fill_n(mean, 3 * per_leg, 0.0f);
    const int n = view_.legs();
    for (int l = 0; l < n; ++l) {
      const double th = view_.geometry()[l].angle_rad;
      const float c = static_cast<float>(std::cos(th) / n),
                  sn = static_cast<float>(std::sin(th) / n);
      for (int k = 0; k < per_leg; ++k) {
        const float f = k < joints     ? full_[ModuleView::kBodyDim + joints * l + k]
                        : prev_actions ? prev_actions[ModuleView::kActionDimPerLeg * l + k - joints]
                                       : 0.0f;
        mean[k] += f / n;
        cos_m[k] += c * f;
        sin_m[k] += sn * f;
      }
    }
    velocity_ = s.linear_velocity;
    return;
  }
  float* a = token_.data() + view_.centralizedObsDim();
  if (prev_actions) {
    std::copy_n(prev_actions, view_.envActionDim(), a);
  } else {
    std::fill_n(a, view_.envActionDim(), 0.0f);
  }
  velocity_ = s.linear_velocity;
}

void TokenFeed::start(const leg_controller::RobotState& s) {
  history_.reset();
  buildToken(s, nullptr);
  history_.push(token_.data());
}

void TokenFeed::advance(const float* leg_actions, const leg_controller::RobotState& next) {
  last_window_ = history_.window();
  for (int k = 0; k < 3; ++k)
    last_target_world_[k] = static_cast<float>(next.linear_velocity[k] - velocity_[k]);
  // The target in the heading frame of step t (the window's last step).
  const double c = std::cos(yaw_), sn = std::sin(yaw_);
  last_target_[0] = static_cast<float>(c * last_target_world_[0] + sn * last_target_world_[1]);
  last_target_[1] = static_cast<float>(-sn * last_target_world_[0] + c * last_target_world_[1]);
  last_target_[2] = last_target_world_[2];
  buildToken(next, leg_actions);
  history_.push(token_.data());
}

void TokenFeed::toWorld(const float* dv_heading, float* dv_world) const {
  const double c = std::cos(yaw_), sn = std::sin(yaw_);
  const float x = dv_heading[0], y = dv_heading[1];
  dv_world[0] = static_cast<float>(c * x - sn * y);
  dv_world[1] = static_cast<float>(sn * x + c * y);
  dv_world[2] = dv_heading[2];
}

void TokenFeed::save(std::ostream& out) const {
  const std::int32_t filled = history_.filled();
  binary::put(out, filled);
  binary::putArray(out, history_.window().data(), history_.window().size());
  binary::putArray(out, token_.data(), token_.size());
  binary::putArray(out, last_window_.data(), last_window_.size());
  binary::putArray(out, last_target_.data(), 3);
  binary::putArray(out, last_target_world_.data(), 3);
  binary::putArray(out, velocity_.data(), 3);
  binary::put(out, yaw_);
}

void TokenFeed::load(std::istream& in) {
  std::int32_t filled = 0;
  binary::get(in, filled);
  std::vector<float> window(history_.window().size());
  binary::getArray(in, window.data(), window.size());
  binary::getArray(in, token_.data(), token_.size());
  binary::getArray(in, last_window_.data(), last_window_.size());
  binary::getArray(in, last_target_.data(), 3);
  binary::getArray(in, last_target_world_.data(), 3);
  binary::getArray(in, velocity_.data(), 3);
  binary::get(in, yaw_);
  if (!in) throw std::runtime_error("token feed state is truncated");
  if (filled < 0 || filled > history_.seqLen())
    throw std::runtime_error("token feed state is corrupt (window fill " + std::to_string(filled) +
                             ")");
  history_.restore(window, filled);
}

}  // namespace agsp::predictor
