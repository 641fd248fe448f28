#pragma once
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <vector>

#include "agsp_learner/env_adapter.h"
#include "agsp_predictor/dv_predictor.h"
#include "agsp_predictor/metrics.h"
#include "agsp_sim/ant_env.h"

namespace agsp::learner {

/// \brief Deterministic policy: obs (rows x obs_dim) -> actions (rows x act_dim).
using ActFn = std::function<void(const float* obs, int rows, float* out)>;

/// \brief Outcome of evaluation episodes; means are over episodes.
struct EvalResult {
  int episodes = 0;
  double mean_return = 0, std_return = 0, min_return = 0, max_return = 0;
  double failure_rate = 0;           ///< terminated early or return < success_threshold
  double early_termination_rate = 0; ///< terminated before the step limit
  /// Failures by cause: the torso left the healthy range below or above, the state diverged,
  /// or the episode ran to its end with a return below success_threshold.
  int below_range = 0, above_range = 0, non_finite = 0, low_return = 0;
  double mean_forward_velocity = 0;  ///< mean torso dx/dt per step [m/s]
  double mean_forward = 0, mean_healthy = 0, mean_ctrl = 0, mean_contact = 0;  ///< per-episode sums
  double mean_length = 0;
  /// With a predictor: its accuracy, and that of the naive "dV = 0" and "dV = last dV".
  bool has_prediction = false;
  predictor::PredictionMetrics prediction, zero_prediction, last_prediction;
};

/// \brief Legs that fail in every evaluation episode from a control step on (agsp_eval
/// --disable-leg): limp (no torque) or locked (joints held; the env's model must have
/// AntModelSpec::lockable_joints).
struct LegFailure {
  std::vector<int> legs;  ///< leg indices, empty: an intact body
  int at_step = 0;        ///< the first step the legs do not act in
  sim::LegFault fault = sim::LegFault::kLimp;
};

/// \brief What an evaluation runs besides the policy.
struct EvalOptions {
  double success_threshold = 1500.0;  ///< an episode below this return is a failure
  /// Method agsp: fills the modules' dV slots (zeros without) and its accuracy is measured.
  const predictor::DvPredictor* predictor = nullptr;
  std::ostream* trace = nullptr;  ///< agsp: CSV of the first episode, true and predicted dV
  LegFailure failure;  ///< legs that fail in every episode (the env zeroes or holds them)
  int neighbours = 0;  ///< the policy's module view (ModuleView): 0 full, K local
};

/// \brief Runs `episodes` episodes from randomized starts (seeds seed, seed+1, ...) without
/// exploration noise, through the suite's one rollout loop (Rollout).
EvalResult evaluate(const sim::AntEnvConfig& env_config, AgentKind kind, const ActFn& act,
                    int episodes, std::uint64_t seed, const EvalOptions& options = {});

}  // namespace agsp::learner
