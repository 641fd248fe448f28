#pragma once

#include <cstdint>

#include "agsp_predictor/dv_predictor.h"
#include "agsp_predictor/pair_set.h"
#include "agsp_sim/ant_env.h"

namespace agsp::leg_controller {
class PolicyRuntime;
}

namespace agsp::learner {

/// \brief How collectPairs rolls a policy out.
struct PairRollout {
  sim::AntEnvConfig env;  ///< episode length etc.; its legs are set to the policy's
  int episodes = 20;
  /// 0: no limit; otherwise the rollouts stop after this many env steps (the episode in
  /// progress is cut there).
  long max_env_steps = 0;
  std::uint64_t seed = 0;  ///< episode e starts from env seed `seed + e`
  double noise = 0.1;      ///< Gaussian exploration on every action (0: the deterministic policy)
  int seq_len = 5;         ///< steps per window (the run predictor's, when one is given)
};

/// \brief Rolls out `policy` through the suite's rollout loop (Rollout) and records the causal
/// (window, dV) pair of every step. `run_predictor` (may be null) fills the policy's dV slots,
/// as agsp_eval does (an agsp policy sees zeros there without it, off its training
/// distribution); its world-frame predictions are recorded as run_pred. Throws
/// std::invalid_argument for a bad rollout (episodes < 1, noise not finite or < 0).
predictor::PairSet collectPairs(leg_controller::PolicyRuntime& policy, const PairRollout& rollout,
                                const predictor::DvPredictor* run_predictor);

}  // namespace agsp::learner
