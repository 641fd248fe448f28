#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "agsp_learner/env_adapter.h"
#include "agsp_leg_controller/module_view.h"
#include "agsp_predictor/dv_predictor.h"
#include "agsp_predictor/token_feed.h"
#include "agsp_sim/ant_env.h"

namespace agsp::learner {

/// \brief The one rollout loop of the suite: reset, observe, act, step, feed the predictor.
///
/// Holds the env, the agent's view of it and (method agsp) the causal token window with the
/// predictor that fills the modules' dV slots. The trainer, the evaluator and agsp_rollouts
/// step through it, so every rollout sees the same observations: after reset() or step() the
/// observation of the current state carries the prediction made from the window ending at it
/// (zeros without a predictor, or while it is not ready).
class Rollout {
 public:
  /// \brief `predictor` (may be null) must outlive the rollout; `seq_len` is its window;
  /// `neighbours` the modules' view (ModuleView: 0 full, K local).
  Rollout(const sim::AntEnvConfig& env, AgentKind kind, const predictor::DvPredictor* predictor,
          int seq_len, int neighbours = 0);

  /// \brief Starts an episode from env seed `seed`.
  void reset(std::uint64_t seed);
  /// \brief Applies rows() x actDim() policy actions in [-1, 1], steps, advances the window and
  /// predicts and observes the new state. A diverged step (non-finite state) ends the episode,
  /// feeds nothing to the window and keeps the previous observation (it is no sample of the
  /// dynamics).
  const sim::StepResult& step(const float* act);
  bool done() const { return env_.done(); }

  /// \brief rows() x obsDim() observation of the current state.
  const std::vector<float>& observation() const { return obs_; }
  /// \brief The world-frame prediction in the current observation (null without a predictor).
  const double* prediction() const { return feed_ ? dv_ : nullptr; }
  /// \brief The world-frame prediction the last step's actions were chosen with.
  const float* stepPrediction() const { return step_dv_; }
  /// \brief The token window (null without a predictor): after a step, its finished pair.
  const predictor::TokenFeed* feed() const { return feed_.get(); }
  predictor::TokenFeed* feed() { return feed_.get(); }
  /// \brief Steps simulated elsewhere (the ROS learner's transitions), through the same window
  /// and observation code: the episode starts at `s`, observed with the prediction `dv` the
  /// modules saw (world frame; null: zeros, or no slots for the centralized agent).
  void startExternal(const sim::AntState& s, const double* dv);
  /// \brief The external step from the current state: `act` (rows() x actDim(), in [-1, 1])
  /// was applied and the robot is at `next`, seen with the modules' prediction `next_dv`. A
  /// diverged step keeps the observation and feeds nothing to the window, as step() does.
  void stepExternal(const float* act, const sim::AntState& next, const double* next_dv,
                    bool non_finite);
  /// \brief The observation of an external state with the prediction the modules saw there
  /// (a transition carries both; the learner trusts them over its own window).
  void observeExternal(const sim::AntState& s, const double* dv);
  /// \brief Recomputes the current prediction and observation (after the predictor changed,
  /// e.g. loaded from a checkpoint).
  void refresh();
  /// \brief Sets the current prediction and observation as saved (exact resume).
  void restoreObservation(const std::vector<float>& obs, const double* dv);

  sim::AntEnv& env() { return env_; }
  const sim::AntEnv& env() const { return env_; }
  const AgentInterface& agent() const { return agent_; }
  AgentInterface& agent() { return agent_; }
  int rows() const { return agent_.rows(); }

 private:
  void predictAndObserve();

  sim::AntEnv env_;
  AgentInterface agent_;
  const predictor::DvPredictor* predictor_;
  std::unique_ptr<predictor::TokenFeed> feed_;
  leg_controller::RobotState robot_;
  std::vector<float> obs_;
  std::vector<double> env_action_;
  std::vector<float> leg_actions_;
  sim::StepResult last_;
  double dv_[3] = {0, 0, 0};
  float step_dv_[3] = {0, 0, 0};
};

}  // namespace agsp::learner
