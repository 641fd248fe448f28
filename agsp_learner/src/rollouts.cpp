#include "agsp_learner/rollouts.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "agsp_learner/rollout.h"
#include "agsp_leg_controller/policy_runtime.h"

namespace agsp::learner {

predictor::PairSet collectPairs(leg_controller::PolicyRuntime& policy, const PairRollout& rollout,
                                const predictor::DvPredictor* run_predictor) {
  if (rollout.episodes < 1 || !(rollout.noise >= 0.0) || !std::isfinite(rollout.noise) ||
      rollout.seq_len < 1)
    throw std::invalid_argument(
        "collectPairs: needs episodes >= 1, seq_len >= 1 and a finite noise >= 0");
  const auto& info = policy.info();
  sim::AntEnvConfig cfg = rollout.env;
  cfg.model.legs = info.legs;
  // Without a run predictor the windows still have to be kept: a "zero" predictor fills the dV
  // slots with the zeros a policy without one sees.
  predictor::PredictorConfig zero;
  zero.kind = "zero";
  zero.seq_len = rollout.seq_len;
  const auto none = predictor::makePredictor(zero, predictor::TokenFeed::tokenDimFor(info.legs));
  const predictor::DvPredictor* p = run_predictor ? run_predictor : none.get();
  const int seq_len = p->windowSize() / p->tokenDim();
  Rollout r(cfg, agentKindOf(info.method), p, seq_len, info.neighbours);
  std::vector<float> act(static_cast<std::size_t>(r.rows()) * r.agent().actDim());
  std::mt19937_64 rng(rollout.seed);
  std::normal_distribution<float> g(0.0f, 1.0f);
  const float noise = static_cast<float>(rollout.noise);
  predictor::PairSet d;
  d.legs = info.legs;
  d.seq_len = seq_len;
  d.token_dim = p->tokenDim();
  const auto budget_left = [&] {
    return rollout.max_env_steps <= 0 || d.env_steps < rollout.max_env_steps;
  };
  for (int e = 0; e < rollout.episodes && budget_left(); ++e) {
    d.episode_start.push_back(d.rows());
    r.reset(rollout.seed + static_cast<std::uint64_t>(e));
    while (!r.done() && budget_left()) {
      policy.act(r.observation().data(), r.rows(), act.data());
      for (auto& a : act) a = std::clamp(a + noise * g(rng), -1.0f, 1.0f);
      const double yaw = r.feed()->yaw();  // step t's, the heading frame of its pair
      ++d.env_steps;
      // A diverged step (MuJoCo reset the state) has no true dV: not a pair, as in training.
      if (r.step(act.data()).non_finite) break;
      const predictor::TokenFeed& f = *r.feed();
      d.windows.insert(d.windows.end(), f.lastWindow().begin(), f.lastWindow().end());
      d.targets.insert(d.targets.end(), f.lastTarget(), f.lastTarget() + 3);
      d.world.insert(d.world.end(), f.lastTargetWorld(), f.lastTargetWorld() + 3);
      d.yaw_cs.push_back(static_cast<float>(std::cos(yaw)));
      d.yaw_cs.push_back(static_cast<float>(std::sin(yaw)));
      if (run_predictor)
        d.run_pred.insert(d.run_pred.end(), r.stepPrediction(), r.stepPrediction() + 3);
    }
  }
  return d;
}

}  // namespace agsp::learner
