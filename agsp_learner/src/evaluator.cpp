#include "agsp_learner/evaluator.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <ostream>
#include <vector>

#include "agsp_learner/global_predictor.h"
#include "agsp_learner/predictor_feed.h"

namespace agsp::learner {

EvalResult evaluate(const sim::AntEnvConfig& env_config, AgentKind kind, const ActFn& act,
                    int episodes, std::uint64_t seed, double success_threshold,
                    const GlobalPredictor* predictor, std::ostream* trace) {
  sim::AntEnv env(env_config);
  AgentInterface agent(env.legs(), kind);
  std::vector<float> obs(agent.rows() * agent.obsDim()), a(agent.rows() * agent.actDim());
  std::vector<double> env_action(env.actionDim());
  std::vector<double> returns;
  EvalResult r;
  std::unique_ptr<PredictorFeed> feed;
  if (predictor) feed = std::make_unique<PredictorFeed>(agent.view(), predictor->config());
  // agsp_provisional_action: each step's tokens get the action the policy would take with the
  // previous step's prediction, before this step's prediction exists.
  // With agsp_provisional_passes > 1 it is recomputed with the predictions of windows that hold
  // the last pass's action.
  std::unique_ptr<ProvisionalAction> provisional;
  if (feed && feed->provisional()) provisional = std::make_unique<ProvisionalAction>(agent);
  const int passes = predictor ? predictor->config().agsp_provisional_passes : 1;
  ProvisionalAction::Predict predict_with;
  if (provisional) predict_with = predictThrough(*feed, *predictor);
  const float* prov_legs = nullptr;
  std::vector<float> applied(agent.view().envActionDim());
  double gap_sum = 0;
  long gap_rows = 0;
  if (trace && predictor) *trace << "step,true_dvx,true_dvy,true_dvz,pred_dvx,pred_dvy,pred_dvz\n";
  r.has_prediction = predictor != nullptr;
  float dv[3] = {0, 0, 0}, last_dv[3] = {0, 0, 0};
  const float zero[3] = {0, 0, 0};
  double dvd[3] = {0, 0, 0};
  long total_steps = 0;
  double total_forward = 0;
  int failures = 0, early = 0;
  for (int e = 0; e < episodes; ++e) {
    const auto& s = env.reset(seed + static_cast<std::uint64_t>(e));
    double ret = 0;
    bool terminated = false;
    if (feed) {
      feed->start(s);
      std::fill_n(last_dv, 3, 0.0f);
      std::fill_n(dvd, 3, 0.0);
    }
    while (!env.done()) {
      if (provisional) {
        prov_legs = provisional->compute(s, dvd, act, passes, predict_with);
        feed->setProvisional(prov_legs);
      }
      if (feed) {
        predictor->predictWorld(*feed, dv);
        for (int k = 0; k < 3; ++k) dvd[k] = dv[k];
      }
      agent.observe(s, feed ? dvd : nullptr, obs.data());
      act(obs.data(), agent.rows(), a.data());
      agent.toEnv(a.data(), env_action.data());
      if (provisional) {  // how far the token's action is from the one taken
        agent.view().envToLegActions(env_action.data(), applied.data());
        for (std::size_t i = 0; i < applied.size(); ++i)
          gap_sum += std::abs(std::clamp(applied[i], -1.0f, 1.0f) - prov_legs[i]);
        ++gap_rows;
      }
      const auto step = env.step(env_action);
      // A diverged step's "true" dV is the reset's, not physics: the trainer drops it, so do we.
      if (feed && !step.non_finite) {
        feed->advance(a.data(), s);
        r.prediction.add(dv, feed->lastTargetWorld());
        r.zero_prediction.add(zero, feed->lastTargetWorld());
        r.last_prediction.add(last_dv, feed->lastTargetWorld());
        if (trace && e == 0) {
          const float* t = feed->lastTargetWorld();
          *trace << env.state().step << ',' << t[0] << ',' << t[1] << ',' << t[2] << ',' << dv[0] << ',' << dv[1] << ','
                 << dv[2] << '\n';
        }
        std::copy_n(feed->lastTargetWorld(), 3, last_dv);
      }
      ret += step.reward;
      r.mean_forward += step.forward;
      r.mean_healthy += step.healthy;
      r.mean_ctrl += step.ctrl;
      r.mean_contact += step.contact;
      total_forward += step.forward;
      terminated = step.terminated;
    }
    total_steps += env.state().step;
    returns.push_back(ret);
    early += terminated ? 1 : 0;
    failures += (terminated || ret < success_threshold) ? 1 : 0;
  }
  r.episodes = episodes;
  if (gap_rows > 0) r.provisional_gap = gap_sum / (static_cast<double>(gap_rows) * applied.size());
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
