#include "agsp_learner/predictor_feed.h"

#include <algorithm>
#include <cmath>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>

#include "agsp_learner/env_adapter.h"
#include "agsp_learner/train_config.h"

namespace agsp::learner {

PredictorFeed::PredictorFeed(const leg_controller::ModuleView& view, int seq_len, bool foot_force,
                             bool provisional)
    : view_(view),
      foot_force_(foot_force),
      provisional_(provisional),
      token_dim_(view.centralizedObsDim() + (foot_force ? view.legs() : 0) +
                 (provisional ? 2 : 1) * view.envActionDim()),
      history_(seq_len, token_dim_),
      token_(token_dim_),
      last_window_(static_cast<std::size_t>(seq_len) * token_dim_) {}

PredictorFeed::PredictorFeed(const leg_controller::ModuleView& view, const TrainConfig& config)
    : PredictorFeed(view, config.agsp_seq_len, config.agsp_foot_force,
                    config.agsp_provisional_action) {}

void PredictorFeed::buildToken(const sim::AntState& s, const float* prev_actions) {
  toRobotState(s, &robot_);
  view_.centralizedObservation(robot_, token_.data());
  // Heading frame: remove the torso's yaw from the orientation and the linear velocity, so the
  // same motion looks the same whichever way the ant happens to face.
  const auto& q = s.quaternion;
  yaw_ = std::atan2(2.0 * (q[0] * q[3] + q[1] * q[2]), 1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]));
  const double ch = std::cos(0.5 * yaw_), sh = -std::sin(0.5 * yaw_);  // q_z(-yaw) (x) q
  token_[1] = static_cast<float>(ch * q[0] - sh * q[3]);
  token_[2] = static_cast<float>(ch * q[1] - sh * q[2]);
  token_[3] = static_cast<float>(ch * q[2] + sh * q[1]);
  token_[4] = static_cast<float>(ch * q[3] + sh * q[0]);
  const double c = std::cos(yaw_), sn = std::sin(yaw_);
  const auto& v = s.linear_velocity;
  token_[5] = static_cast<float>(c * v[0] + sn * v[1]);
  token_[6] = static_cast<float>(-sn * v[0] + c * v[1]);
  token_[7] = static_cast<float>(v[2]);
  float* a = token_.data() + view_.centralizedObsDim();
  if (foot_force_) {
    if (s.foot_force.size() != static_cast<std::size_t>(view_.legs())) {
      throw std::invalid_argument(
          "predictor feed: the state has " + std::to_string(s.foot_force.size()) +
          " foot forces, expected one per leg (" + std::to_string(view_.legs()) + ")");
    }
    // log(1 + |F|): contact forces are heavy-tailed (impacts), the running statistics are not.
    for (int i = 0; i < view_.legs(); ++i)
      *a++ = static_cast<float>(std::log1p(std::abs(s.foot_force[i])));
  }
  if (prev_actions) {
    std::copy_n(prev_actions, view_.envActionDim(), a);
  } else {
    std::fill_n(a, view_.envActionDim(), 0.0f);
  }
  if (provisional_) std::fill_n(a + view_.envActionDim(), view_.envActionDim(), 0.0f);
  velocity_ = s.linear_velocity;
}

void PredictorFeed::setProvisional(const float* leg_actions) {
  if (!provisional_)
    throw std::logic_error("predictor feed: setProvisional on tokens without provisional actions");
  std::copy_n(leg_actions, view_.envActionDim(), token_.data() + token_dim_ - view_.envActionDim());
  history_.replaceNewest(token_.data());
}

void PredictorFeed::start(const sim::AntState& s) {
  history_.reset();
  buildToken(s, nullptr);
  history_.push(token_.data());
}

void PredictorFeed::advance(const float* leg_actions, const sim::AntState& next) {
  last_window_ = history_.window();
  for (int k = 0; k < 3; ++k) last_target_world_[k] = static_cast<float>(next.linear_velocity[k] - velocity_[k]);
  // The target in the heading frame of step t (the window's last step).
  const double c = std::cos(yaw_), sn = std::sin(yaw_);
  last_target_[0] = static_cast<float>(c * last_target_world_[0] + sn * last_target_world_[1]);
  last_target_[1] = static_cast<float>(-sn * last_target_world_[0] + c * last_target_world_[1]);
  last_target_[2] = last_target_world_[2];
  buildToken(next, leg_actions);
  history_.push(token_.data());
}

TokenMirror::TokenMirror(const leg_controller::ModuleView& view, bool foot_force,
                         bool provisional) {
  const auto& legs = view.geometry();
  const int n = view.legs();
  constexpr double kTwoPi = 6.283185307179586;
  for (int i = 0; i < n; ++i) {
    int match = -1;
    for (int j = 0; j < n && match < 0; ++j) {
      // angle_j == -angle_i modulo a full turn
      const double d = std::remainder(legs[j].angle_rad + legs[i].angle_rad, kTwoPi);
      if (std::abs(d) < 1e-6 && legs[j].knee_sign == legs[i].knee_sign) match = j;
    }
    if (match < 0)
      throw std::invalid_argument(
          "token mirror: leg " + std::to_string(i) + " (mounted at " +
          std::to_string(legs[i].angle_rad * 360.0 / kTwoPi) +
          " deg) has no leg at minus its angle with the same knee sign: the layout is not "
          "left-right symmetric");
    mirror_leg_.push_back(match);
  }
  const auto add = [this](int from, float sign) {
    source_.push_back(from);
    sign_.push_back(sign);
  };
  // Body: z, heading-frame quaternion, linear velocity, torso-frame angular velocity.
  const float body_sign[leg_controller::ModuleView::kBodyDim] = {1,  1, -1, 1, -1, 1,
                                                                 -1, 1, -1, 1, -1};
  for (int k = 0; k < leg_controller::ModuleView::kBodyDim; ++k) add(k, body_sign[k]);
  int at = leg_controller::ModuleView::kBodyDim;
  const float joint_sign[leg_controller::ModuleView::kJointDimPerLeg] = {-1, 1, -1, 1};
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < leg_controller::ModuleView::kJointDimPerLeg; ++k)
      add(at + leg_controller::ModuleView::kJointDimPerLeg * mirror_leg_[i] + k, joint_sign[k]);
  at += leg_controller::ModuleView::kJointDimPerLeg * n;
  if (foot_force) {
    for (int i = 0; i < n; ++i) add(at + mirror_leg_[i], 1);
    at += n;
  }
  for (int block = 0; block < (provisional ? 2 : 1); ++block) {  // previous, provisional
    for (int i = 0; i < n; ++i) {
      add(at + 2 * mirror_leg_[i], -1);     // hip
      add(at + 2 * mirror_leg_[i] + 1, 1);  // knee (normalized sign)
    }
    at += 2 * n;
  }
}

void TokenMirror::token(const float* in, float* out) const {
  for (std::size_t i = 0; i < source_.size(); ++i) out[i] = sign_[i] * in[source_[i]];
}

void TokenMirror::window(const float* in, int tokens, float* out) const {
  const std::size_t d = source_.size();
  for (int t = 0; t < tokens; ++t) token(in + t * d, out + t * d);
}

namespace {

template <typename T>
void mirrorVector(const T* in, T* out) {
  out[0] = in[0];
  out[1] = -in[1];
  out[2] = in[2];
}

}  // namespace

void TokenMirror::target(const float* in, float* out) { mirrorVector(in, out); }

void TokenMirror::target(const double* in, double* out) { mirrorVector(in, out); }

void TokenMirror::state(const sim::AntState& in, sim::AntState* out) const {
  const std::size_t n = mirror_leg_.size();
  if (in.hip_angle.size() != n || in.knee_angle.size() != n || in.hip_velocity.size() != n ||
      in.knee_velocity.size() != n || (!in.foot_force.empty() && in.foot_force.size() != n))
    throw std::invalid_argument("token mirror: a state without " + std::to_string(n) +
                                " values per joint vector");
  out->step = in.step;
  out->time = in.time;
  const auto& q = in.quaternion;
  out->position = {in.position[0], -in.position[1], in.position[2]};
  out->quaternion = {q[0], -q[1], q[2], -q[3]};
  out->linear_velocity = {in.linear_velocity[0], -in.linear_velocity[1], in.linear_velocity[2]};
  out->angular_velocity = {-in.angular_velocity[0], in.angular_velocity[1],
                           -in.angular_velocity[2]};
  for (auto* v : {&out->hip_angle, &out->knee_angle, &out->hip_velocity, &out->knee_velocity})
    v->resize(n);
  out->foot_force.resize(in.foot_force.size());
  out->contact_forces.clear();
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = static_cast<std::size_t>(mirror_leg_[i]);
    out->hip_angle[j] = -in.hip_angle[i];
    out->knee_angle[j] = in.knee_angle[i];
    out->hip_velocity[j] = -in.hip_velocity[i];
    out->knee_velocity[j] = in.knee_velocity[i];
    if (!in.foot_force.empty()) out->foot_force[j] = in.foot_force[i];
  }
}

void TokenMirror::legActions(const float* in, float* out) const {
  for (std::size_t i = 0; i < mirror_leg_.size(); ++i) {
    const std::size_t j = static_cast<std::size_t>(mirror_leg_[i]);
    out[2 * j] = -in[2 * i];
    out[2 * j + 1] = in[2 * i + 1];
  }
}

void TokenMirror::appendMirrored(std::vector<float>* windows, std::vector<float>* targets) const {
  const std::size_t d = source_.size(), rows = targets->size() / 3;
  if (rows == 0 || windows->size() % (rows * d) != 0)
    throw std::invalid_argument("token mirror: " + std::to_string(windows->size()) +
                                " window values are not whole windows of " + std::to_string(rows) +
                                " rows of " + std::to_string(d) + "-value tokens");
  const std::size_t tokens = windows->size() / d;
  windows->resize(2 * windows->size());
  targets->resize(2 * targets->size());
  window(windows->data(), static_cast<int>(tokens), windows->data() + tokens * d);
  for (std::size_t r = 0; r < rows; ++r)
    target(targets->data() + 3 * r, targets->data() + 3 * (rows + r));
}

ProvisionalAction::ProvisionalAction(AgentInterface& agent)
    : agent_(agent),
      obs_(static_cast<std::size_t>(agent.rows()) * agent.obsDim()),
      act_(static_cast<std::size_t>(agent.rows()) * agent.actDim()),
      legs_(agent.view().envActionDim()),
      env_action_(agent.view().envActionDim()) {}

const float* ProvisionalAction::compute(const sim::AntState& s, const double* prev_dv,
                                        const Act& act) {
  agent_.observe(s, prev_dv, obs_.data());
  act(obs_.data(), agent_.rows(), act_.data());
  for (float& a : act_) a = std::clamp(a, -1.0f, 1.0f);
  agent_.toEnv(act_.data(), env_action_.data());
  agent_.view().envToLegActions(env_action_.data(), legs_.data());
  return legs_.data();
}

const float* ProvisionalAction::compute(const sim::AntState& s, const double* prev_dv,
                                        const Act& act, int passes, const Predict& predict) {
  if (passes < 1 || (passes > 1 && !predict))
    throw std::invalid_argument("provisional action: " + std::to_string(passes) +
                                " passes (expected >= 1, and a predictor for more than one)");
  const float* legs = compute(s, prev_dv, act);
  double dv[3];
  for (int pass = 1; pass < passes; ++pass) {
    predict(legs, dv);
    legs = compute(s, dv, act);
  }
  return legs;
}

void PredictorFeed::toWorld(const float* dv_heading, float* dv_world) const {
  const double c = std::cos(yaw_), sn = std::sin(yaw_);
  const float x = dv_heading[0], y = dv_heading[1];
  dv_world[0] = static_cast<float>(c * x - sn * y);
  dv_world[1] = static_cast<float>(sn * x + c * y);
  dv_world[2] = dv_heading[2];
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
  writeFloats(out, last_target_world_.data(), 3);
  out.write(reinterpret_cast<const char*>(velocity_.data()), sizeof(double) * 3);
  out.write(reinterpret_cast<const char*>(&yaw_), sizeof(yaw_));
}

void PredictorFeed::load(std::istream& in) {
  std::int32_t filled = 0;
  in.read(reinterpret_cast<char*>(&filled), sizeof(filled));
  std::vector<float> window(history_.window().size());
  readFloats(in, window.data(), window.size());
  readFloats(in, token_.data(), token_.size());
  readFloats(in, last_window_.data(), last_window_.size());
  readFloats(in, last_target_.data(), 3);
  readFloats(in, last_target_world_.data(), 3);
  in.read(reinterpret_cast<char*>(velocity_.data()), sizeof(double) * 3);
  in.read(reinterpret_cast<char*>(&yaw_), sizeof(yaw_));
  if (!in) throw std::runtime_error("predictor feed state is truncated");
  history_.restore(window, filled);
}

}  // namespace agsp::learner
