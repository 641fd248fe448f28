#include "agsp_learner/evaluator.h"

#include <algorithm>
#include <cmath>
#include <ostream>
#include <vector>

#include "agsp_learner/rollout.h"

namespace agsp::learner {

EvalResult evaluate(const sim::AntEnvConfig& env_config, AgentKind kind, const ActFn& act,
                    int episodes, std::uint64_t seed, const EvalOptions& options) {
  const predictor::DvPredictor* predictor = options.predictor;
  std::ostream* trace = options.trace;
  const LegFailure& failure = options.failure;
  const double success_threshold = options.success_threshold;
  const int seq_len = predictor ? predictor->windowSize() / predictor->tokenDim() : 1;
  Rollout rollout(env_config, kind, predictor, seq_len, options.neighbours);
  std::vector<float> a(static_cast<std::size_t>(rollout.rows()) * rollout.agent().actDim());
  std::vector<double> returns;
  EvalResult r;
  if (trace && predictor) *trace << "step,true_dvx,true_dvy,true_dvz,pred_dvx,pred_dvy,pred_dvz\n";
  r.has_prediction = predictor != nullptr;
  float last_dv[3] = {0, 0, 0};
  const float zero[3] = {0, 0, 0};
  long total_steps = 0;
  double total_forward = 0;
  int failures = 0, early = 0;
  for (int e = 0; e < episodes; ++e) {
    rollout.reset(seed + static_cast<std::uint64_t>(e));
    std::fill_n(last_dv, 3, 0.0f);
    double ret = 0;
    sim::StepResult step;
    while (!rollout.done()) {
      if (rollout.env().state().step == failure.at_step)
        for (int leg : failure.legs) rollout.env().setLegFault(leg, failure.fault);
      act(rollout.observation().data(), rollout.rows(), a.data());
      step = rollout.step(a.data());
      // A diverged step's "true" dV is the reset's, not physics: the trainer drops it, so do we.
      if (predictor && !step.non_finite) {
        const float* dv = rollout.stepPrediction();
        const float* truth = rollout.feed()->lastTargetWorld();
        r.prediction.add(dv, truth);
        r.zero_prediction.add(zero, truth);
        r.last_prediction.add(last_dv, truth);
        if (trace && e == 0) {
          *trace << rollout.env().state().step << ',' << truth[0] << ',' << truth[1] << ','
                 << truth[2] << ',' << dv[0] << ',' << dv[1] << ',' << dv[2] << '\n';
        }
        std::copy_n(truth, 3, last_dv);
      }
      ret += step.reward;
      r.mean_forward += step.forward;
      r.mean_healthy += step.healthy;
      r.mean_ctrl += step.ctrl;
      r.mean_contact += step.contact;
      total_forward += step.forward;
    }
    total_steps += rollout.env().state().step;
    returns.push_back(ret);
    early += step.terminated ? 1 : 0;
    failures += (step.terminated || ret < success_threshold) ? 1 : 0;
    switch (step.cause) {
      case sim::EndCause::kBelowRange:
        ++r.below_range;
        break;
      case sim::EndCause::kAboveRange:
        ++r.above_range;
        break;
      case sim::EndCause::kNonFinite:
        ++r.non_finite;
        break;
      default:
        r.low_return += ret < success_threshold ? 1 : 0;
    }
  }
  r.episodes = episodes;
  if (episodes == 0) return r;
  double sum = 0, sq = 0;
  for (double x : returns) sum += x;
  r.mean_return = sum / episodes;
  for (double x : returns) sq += (x - r.mean_return) * (x - r.mean_return);
  r.std_return = std::sqrt(sq / episodes);
  r.min_return = *std::min_element(returns.begin(), returns.end());
  r.max_return = *std::max_element(returns.begin(), returns.end());
  r.failure_rate = static_cast<double>(failures) / episodes;
  r.early_termination_rate = static_cast<double>(early) / episodes;
  r.mean_forward_velocity = total_steps ? total_forward / total_steps : 0.0;
  r.mean_forward /= episodes;
  r.mean_healthy /= episodes;
  r.mean_ctrl /= episodes;
  r.mean_contact /= episodes;
  r.mean_length = static_cast<double>(total_steps) / episodes;
  return r;
}

}  // namespace agsp::learner
