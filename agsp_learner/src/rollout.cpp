#include "agsp_learner/rollout.h"

#include <algorithm>

namespace agsp::learner {

Rollout::Rollout(const sim::AntEnvConfig& env, AgentKind kind,
                 const predictor::DvPredictor* predictor, int seq_len, int neighbours)
    : env_(env),
      agent_(env_.legs(), kind, neighbours),
      predictor_(predictor),
      obs_(static_cast<std::size_t>(agent_.rows()) * agent_.obsDim()),
      env_action_(env_.actionDim()),
      leg_actions_(env_.actionDim()) {
  if (predictor_)
    feed_ = std::make_unique<predictor::TokenFeed>(agent_.view(), seq_len,
                                                   predictor_->tokens() == "pooled");
}

void Rollout::predictAndObserve() {
  if (feed_) {
    float dv[3];
    predictor::predictWorld(*predictor_, *feed_, dv);
    for (int k = 0; k < 3; ++k) dv_[k] = dv[k];
  }
  agent_.observe(env_.state(), feed_ ? dv_ : nullptr, obs_.data());
}

void Rollout::reset(std::uint64_t seed) {
  env_.reset(seed);
  if (feed_) {
    toRobotState(env_.state(), &robot_);
    feed_->start(robot_);
  }
  predictAndObserve();
}

const sim::StepResult& Rollout::step(const float* act) {
  for (int k = 0; k < 3; ++k) step_dv_[k] = static_cast<float>(dv_[k]);
  agent_.toEnv(act, env_action_.data());
  last_ = env_.step(env_action_);
  if (last_.non_finite) return last_;
  if (feed_) {
    // The window's actions are the ones applied, in the modules' leg order and knee sign.
    agent_.view().envToLegActions(env_action_.data(), leg_actions_.data());
    toRobotState(env_.state(), &robot_);
    feed_->advance(leg_actions_.data(), robot_);
  }
  predictAndObserve();
  return last_;
}

void Rollout::startExternal(const sim::AntState& s, const double* dv) {
  if (feed_) {
    toRobotState(s, &robot_);
    feed_->start(robot_);
  }
  observeExternal(s, dv);
}

void Rollout::stepExternal(const float* act, const sim::AntState& next, const double* next_dv,
                           bool non_finite) {
  if (non_finite) return;
  if (feed_) {
    agent_.toEnv(act, env_action_.data());
    agent_.view().envToLegActions(env_action_.data(), leg_actions_.data());
    toRobotState(next, &robot_);
    feed_->advance(leg_actions_.data(), robot_);
  }
  observeExternal(next, next_dv);
}

void Rollout::observeExternal(const sim::AntState& s, const double* dv) {
  static constexpr double kZeros[3] = {0, 0, 0};
  const double* seen = dv ? dv : (feed_ ? kZeros : nullptr);
  if (seen) std::copy_n(seen, 3, dv_);
  agent_.observe(s, seen, obs_.data());
}

void Rollout::refresh() { predictAndObserve(); }

void Rollout::restoreObservation(const std::vector<float>& obs, const double* dv) {
  obs_ = obs;
  if (dv) std::copy_n(dv, 3, dv_);
}

}  // namespace agsp::learner
