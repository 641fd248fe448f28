// agsp_predictor_study: compares dV predictors on the same data. Rolls out a trained policy
// (with exploration noise for variety), collects causal (window, dV) pairs, trains the AGSP
// transformer with the supervised and the rl objective and the RLS/Kalman baseline on the
// training episodes, and scores all of them and the naive predictors on held-out episodes.
//   agsp_predictor_study --run DIR [--train-episodes 20] [--test-episodes 5] [--updates 2000]
//                        [--seed S] [--noise 0.1] [--test-noise N] [--d-model 32]
//                        [--oracle-action | --provisional-action] [--foot-force] [--loss
//                        mse|normalized] [--lr 1e-3]
//                        [--batch 256] [--objectives supervised,rl] [--ema D] [--run-predictor]
// --run-predictor (agsp runs): the run's own exported predictor fills the policy's dV slots, so
// the rollouts are the gait the policy was trained for (without it an agsp policy sees zeros
// there, off its training distribution), and that predictor is scored on the held-out steps
// next to the ones trained here (row "run_predictor").
// --fine-tune (with --run-predictor): the transformers start from the run's exported predictor
// (its weights and normalization, its architecture from the run's config) instead of fresh
// weights, so the rows measure what training on the final policy's gait adds to it.
// --ema D scores the Polyak average of the predictor's weights (AgspConfig::ema, `agsp_ema`).
// --foot-force gives every token the legs' contact forces (PredictorFeed, `agsp_foot_force`).
// --oracle-action is a diagnostic, not a usable predictor: every token carries the action of its
// own step instead of the step before, so the window holds a_t, the action whose effect dV_t is.
// A module cannot have it (a_t is chosen from the prediction); the difference to the causal
// window measures how much of dV the missing a_t leaves unpredictable.
// --provisional-action is causal: every token also carries its own step's provisional action
// (2N more values, the tokens of agsp_provisional_action: the deterministic policy's action with
// the previous step's prediction in the dV slots, what a module can send before the step's
// prediction exists); "provisional_gap" is its mean distance to the applied action (training,
// held-out rollouts).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "agsp_learner/env_adapter.h"
#include "agsp_learner/global_predictor.h"
#include "agsp_learner/predictor_feed.h"
#include "agsp_learner/predictor_refine.h"
#include "agsp_learner/td3.h"
#include "agsp_learner/train_config.h"
#include "agsp_learner/trainer.h"
#include "agsp_leg_controller/policy_runtime.h"
#include "agsp_predictor/agsp_model.h"
#include "agsp_predictor/kalman_predictor.h"
#include "agsp_predictor/metrics.h"
#include "agsp_predictor/sequence.h"
#include "cli_args.h"

namespace {

using agsp::predictor::PredictionMetrics;

using Data = agsp::learner::PairSet;

// Heading-frame dV of row i -> world frame (in place allowed).
void toWorld(const Data& d, int i, const float* h, float* w) {
  const float c = d.yaw_cs[2 * i], s = d.yaw_cs[2 * i + 1], x = h[0], y = h[1];
  w[0] = c * x - s * y;
  w[1] = s * x + c * y;
  w[2] = h[2];
}

void report(const char* name, const PredictionMetrics& m, bool last_row) {
  const auto r2 = m.r2(), mae = m.mae();
  std::printf(
      "    {\"predictor\": \"%s\", \"steps\": %ld, \"scored_steps\": %ld, "
      "\"normalized_error\": %.4f, \"within_30\": %.4f, \"within_30_l2\": %.4f, "
      "\"r2\": [%.4f, %.4f, %.4f], \"r2_mean\": %.4f, \"mae\": [%.5f, %.5f, %.5f]}%s\n",
      name, static_cast<long>(m.steps()), static_cast<long>(m.scoredSteps()), m.normalizedError(),
      m.within30(), m.within30L2(), r2[0], r2[1], r2[2], m.meanR2(), mae[0], mae[1], mae[2],
      last_row ? "" : ",");
}

}  // namespace

int main(int argc, char** argv) {
  const char* usage =
      "usage: agsp_predictor_study --run DIR [--train-episodes 20] [--test-episodes 5] "
      "[--updates 2000] [--seed S] [--noise 0.1] [--test-noise N] [--d-model 32] "
      "[--oracle-action | --provisional-action] [--foot-force] [--loss mse|normalized] "
      "[--lr 1e-3] [--batch 256] "
      "[--objectives supervised,rl] [--ema D] [--run-predictor [--fine-tune]]";
  try {
    agsp::learner::cli::Args args(
        argc, argv,
        {"run", "train-episodes", "test-episodes", "updates", "seed", "noise", "test-noise",
         "d-model", "loss", "lr", "batch", "objectives", "ema"},
        {"help", "oracle-action", "provisional-action", "foot-force", "run-predictor",
         "fine-tune"});
    if (args.has("help") || !args.has("run")) {
      std::cout << usage << "\n";
      return args.has("help") ? 0 : 2;
    }
    agsp::learner::useSingleThread();
    const int train_eps = args.has("train-episodes") ? static_cast<int>(args.integer("train-episodes", 1)) : 20;
    const int test_eps = args.has("test-episodes") ? static_cast<int>(args.integer("test-episodes", 1)) : 5;
    const int updates = args.has("updates") ? static_cast<int>(args.integer("updates", 0)) : 2000;
    const long seed = args.has("seed") ? args.integer("seed", 0) : 0;
    const double noise = args.has("noise") ? args.real("noise", 0) : 0.1;
    // The held-out episodes' exploration noise (default: the training episodes'); 0 scores the
    // predictors on the deterministic policy, as agsp_eval and the trainings' evaluations do.
    const double test_noise = args.has("test-noise") ? args.real("test-noise", 0) : noise;
    if (!(noise >= 0) || !(test_noise >= 0))
      throw std::invalid_argument("--noise and --test-noise must be numbers >= 0");
    int d_model = args.has("d-model") ? static_cast<int>(args.integer("d-model", 8)) : 32;
    const std::string loss = args.has("loss") ? args.str("loss") : "mse";
    if (loss != "mse" && loss != "normalized")
      throw std::invalid_argument("--loss must be mse or normalized");
    const double lr = args.has("lr") ? args.real("lr", 0) : 1e-3;
    if (!(lr > 0)) throw std::invalid_argument("--lr must be a positive number");
    const int batch = args.has("batch") ? static_cast<int>(args.integer("batch", 1)) : 256;
    const double ema = args.has("ema") ? args.real("ema", 0) : 0.0;
    if (!(ema >= 0 && ema < 1)) throw std::invalid_argument("--ema must be a number in [0, 1)");
    std::vector<std::string> objectives;
    {
      const std::string list = args.has("objectives") ? args.str("objectives") : "supervised,rl";
      std::size_t start = 0;
      while (start <= list.size()) {
        const std::size_t end = std::min(list.find(',', start), list.size());
        const std::string o = list.substr(start, end - start);
        if (o != "supervised" && o != "rl")
          throw std::invalid_argument("--objectives: a comma-separated list of supervised, rl");
        objectives.push_back(o);
        start = end + 1;
      }
    }

    agsp::leg_controller::PolicyRuntime policy(args.str("run"));
    const bool oracle = args.has("oracle-action"), foot_force = args.has("foot-force");
    const bool provisional = args.has("provisional-action");
    if (oracle && provisional)
      throw std::invalid_argument("--oracle-action and --provisional-action exclude each other");
    std::unique_ptr<agsp::learner::GlobalPredictor> run_predictor;
    if (args.has("run-predictor")) {
      if (policy.info().method != "agsp")
        throw std::invalid_argument("--run-predictor needs an agsp run (this one is " +
                                    policy.info().method + ")");
      const auto run_config = agsp::learner::loadRunConfig(args.str("run"));
      agsp::sim::AntEnvConfig probe_cfg;
      probe_cfg.model.legs = policy.info().legs;
      agsp::sim::AntEnv probe(probe_cfg);
      const agsp::learner::AgentInterface agent(probe.legs(), agsp::learner::agentKindOf("agsp"));
      const agsp::learner::PredictorFeed feed(agent.view(), run_config);
      run_predictor =
          agsp::learner::GlobalPredictor::fromRun(args.str("run"), run_config, feed.tokenDim());
    }
    const bool fine_tune = args.has("fine-tune");
    if (fine_tune && (!run_predictor || run_predictor->kind() != "agsp" || oracle ||
                      foot_force != run_predictor->config().agsp_foot_force ||
                      provisional != run_predictor->config().agsp_provisional_action ||
                      run_predictor->config().agsp_seq_len != 5))
      throw std::invalid_argument(
          "--fine-tune needs --run-predictor on a run whose predictor is agsp, and the run's "
          "tokens (its agsp_foot_force and agsp_provisional_action, 5 steps, no "
          "--oracle-action)");
    if (fine_tune && run_predictor->ensembleSize() > 1)
      throw std::invalid_argument("--fine-tune: the run's predictor is an ensemble of " +
                                  std::to_string(run_predictor->ensembleSize()) +
                                  " transformers; fine-tune one member");
    if (fine_tune) d_model = run_predictor->config().agsp_d_model;
    agsp::learner::PairRollout rollout;
    rollout.oracle_action = oracle;
    rollout.provisional_action = provisional;
    rollout.foot_force = foot_force;
    rollout.episodes = train_eps;
    rollout.seed = 5000 + seed * 100;
    rollout.noise = noise;
    const Data train = collectPairs(policy, rollout, run_predictor.get());
    rollout.episodes = test_eps;
    rollout.seed = 9000 + seed * 100;
    rollout.noise = test_noise;
    const Data test = collectPairs(policy, rollout, run_predictor.get());
    const int td = static_cast<int>(train.windows.size() / train.rows() / 5), ws = 5 * td;

    agsp::predictor::RunningStats tokens(td), targets(3);
    for (int i = 0; i < train.rows(); ++i) {
      tokens.add(&train.windows[static_cast<std::size_t>(i) * ws + 4 * td]);  // each step's own token once
      targets.add(&train.targets[i * 3]);
    }
    // Naive and classical predictors. The Kalman baseline's prior is chosen on a validation
    // split of the training episodes (the last 20%), then refit on all of them.
    const int val_start = train.episode_start[static_cast<std::size_t>(train_eps - std::max(1, train_eps / 5))];
    const double ridges[] = {1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0};
    double best_ridge = ridges[0], best_r2 = -1e300;
    std::string validation;
    for (double ridge : ridges) {
      agsp::predictor::KalmanPredictor k(ws, 1.0, ridge);
      for (int i = 0; i < val_start; ++i) k.update(&train.windows[static_cast<std::size_t>(i) * ws], &train.targets[i * 3]);
      k.fit();
      PredictionMetrics v;
      for (int i = val_start; i < train.rows(); ++i) {
        float h[3], w[3];
        k.predict(&train.windows[static_cast<std::size_t>(i) * ws], h);
        toWorld(train, i, h, w);
        v.add(w, &train.world[i * 3]);
      }
      char buf[96];
      std::snprintf(buf, sizeof(buf), "%s{\"ridge\": %g, \"r2_mean\": %.4f}", validation.empty() ? "" : ", ", ridge, v.meanR2());
      validation += buf;
      if (v.meanR2() > best_r2) best_r2 = v.meanR2(), best_ridge = ridge;
    }
    PredictionMetrics zero, last, kalman, kalman_train, run_metrics;
    agsp::predictor::KalmanPredictor rls(ws, 1.0, best_ridge);
    for (int i = 0; i < train.rows(); ++i) rls.update(&train.windows[static_cast<std::size_t>(i) * ws], &train.targets[i * 3]);
    rls.fit();
    for (int i = 0; i < train.rows(); ++i) {  // in-sample fit, to tell over-fitting from no signal
      float k[3], kw[3];
      rls.predict(&train.windows[static_cast<std::size_t>(i) * ws], k);
      toWorld(train, i, k, kw);
      kalman_train.add(kw, &train.world[i * 3]);
    }
    std::vector<float> prev(3, 0.0f);
    for (int i = 0; i < test.rows(); ++i) {
      if (std::find(test.episode_start.begin(), test.episode_start.end(), i) != test.episode_start.end()) prev.assign(3, 0.0f);
      const float z[3] = {0, 0, 0};
      float k[3], kw[3];
      rls.predict(&test.windows[static_cast<std::size_t>(i) * ws], k);
      toWorld(test, i, k, kw);
      zero.add(z, &test.world[i * 3]);
      last.add(prev.data(), &test.world[i * 3]);
      kalman.add(kw, &test.world[i * 3]);
      if (run_predictor) run_metrics.add(&test.run_pred[i * 3], &test.world[i * 3]);
      prev.assign(&test.world[i * 3], &test.world[i * 3] + 3);
    }
    const auto tstd = targets.stddev();
    std::printf(
        "{\"run\": \"%s\", \"legs\": %d, \"train_steps\": %d, \"test_steps\": %d, \"updates\": %d, "
        "\"d_model\": %d, \"lr\": %g, \"batch\": %d, \"ema\": %g, \"noise\": %.3f, "
        "\"test_noise\": %.3f, \"oracle_action\": %s, \"provisional_action\": %s, "
        "\"provisional_gap\": [%.4f, %.4f], \"foot_force\": %s, \"run_predictor\": %s, "
        "\"fine_tune\": %s, "
        "\"loss\": "
        "\"%s\", \"target_std\": [%.4f, %.4f, %.4f], \"kalman_ridge\": %g, "
        "\"kalman_validation\": [%s], \"results\": [\n",
        args.str("run").c_str(), policy.info().legs, train.rows(), test.rows(), updates, d_model,
        lr, batch, ema, noise, test_noise, oracle ? "true" : "false",
        provisional ? "true" : "false", train.provisional_gap, test.provisional_gap,
        foot_force ? "true" : "false", run_predictor ? "true" : "false",
        fine_tune ? "true" : "false", loss.c_str(), tstd[0], tstd[1], tstd[2], best_ridge,
        validation.c_str());
    report("zero", zero, false);
    report("last", last, false);
    report("kalman", kalman, false);
    report("kalman_train_set", kalman_train, false);
    // The run's own (in-training) predictor on the same held-out steps.
    if (run_predictor) report("run_predictor", run_metrics, objectives.empty());
    for (const std::string& objective : objectives) {
      agsp::predictor::AgspConfig c;
      c.token_dim = td;
      c.d_model = d_model;
      c.objective = objective;
      c.lr = lr;
      c.batch = batch;
      c.ema = ema;
      c.loss = loss;
      c.seed = static_cast<std::uint64_t>(seed);
      if (fine_tune) {
        const auto& rc = run_predictor->config();
        c.d_model = rc.agsp_d_model;
        c.layers = rc.agsp_layers;
        c.heads = rc.agsp_heads;
        c.expansion = rc.agsp_expansion;
      }
      agsp::predictor::AgspModel model(c);
      if (fine_tune)
        model.importFrom(
            agsp::learner::GlobalPredictor::fileInRun(args.str("run")));  // its statistics too
      else
        model.setNormalization(tokens, targets);
      model.fitUniform(train.windows.data(), train.targets.data(), train.rows(), updates,
                       static_cast<std::uint64_t>(seed) + 1);
      std::vector<float> p(static_cast<std::size_t>(test.rows()) * 3);
      model.predict(test.windows.data(), test.rows(), p.data());
      PredictionMetrics m;
      double spread = 0;  // does the rl objective collapse to a constant? std of its predictions
      std::array<double, 3> mean{};
      for (int i = 0; i < test.rows(); ++i) toWorld(test, i, &p[i * 3], &p[i * 3]);
      for (int i = 0; i < test.rows(); ++i) {
        m.add(&p[i * 3], &test.world[i * 3]);
        for (int k = 0; k < 3; ++k) mean[k] += p[i * 3 + k] / test.rows();
      }
      for (int i = 0; i < test.rows(); ++i) {
        for (int k = 0; k < 3; ++k) spread += (p[i * 3 + k] - mean[k]) * (p[i * 3 + k] - mean[k]) / test.rows();
      }
      std::printf("    {\"prediction_std\": %.5f},\n", std::sqrt(spread / 3));
      std::vector<float> pt(static_cast<std::size_t>(train.rows()) * 3);
      model.predict(train.windows.data(), train.rows(), pt.data());
      PredictionMetrics in_sample;
      for (int i = 0; i < train.rows(); ++i) {
        toWorld(train, i, &pt[i * 3], &pt[i * 3]);
        in_sample.add(&pt[i * 3], &train.world[i * 3]);
      }
      report((std::string("agsp_") + objective + "_train_set").c_str(), in_sample, false);
      report(("agsp_" + objective).c_str(), m, &objective == &objectives.back());
    }
    std::printf("]}\n");
    return 0;
  } catch (const std::invalid_argument& e) {
    std::cerr << "agsp_predictor_study: error: " << e.what() << "\n" << usage << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "agsp_predictor_study: error: " << e.what() << "\n";
    return 1;
  }
}
