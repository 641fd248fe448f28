// agsp_predictor_study: compares dV predictors on the same data. Reads pair sets recorded by
// agsp_rollouts (agsp_learner), trains the AGSP transformer with the supervised and the rl
// objective and the RLS/Kalman baseline on the training set, and scores all of them and the
// naive predictors on the test set (world frame, JSON on stdout).
//   agsp_predictor_study --train F.pairs --test G.pairs [--updates 2000] [--seed S]
//                        [--d-model 32] [--lr 1e-3] [--batch 256]
//                        [--objectives supervised,rl] [--ema D]
// A test set recorded with the run's own predictor feeding the policy (agsp_rollouts
// --run-predictor) also scores that predictor (row "run_predictor").
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "agsp_msgs/cli_args.h"
#include "agsp_predictor/agsp_model.h"
#include "agsp_predictor/kalman_predictor.h"
#include "agsp_predictor/metrics.h"
#include "agsp_predictor/pair_set.h"
#include "agsp_predictor/sequence.h"

namespace {

using agsp::predictor::PairSet;
using agsp::predictor::PredictionMetrics;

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
      "usage: agsp_predictor_study --train F.pairs --test G.pairs [--updates 2000] [--seed S] "
      "[--d-model 32] [--lr 1e-3] [--batch 256] [--objectives supervised,rl] [--ema D]";
  try {
    agsp::cli::Args args(
        argc, argv,
        {"train", "test", "updates", "seed", "d-model", "lr", "batch", "objectives", "ema"},
        {"help"});
    if (args.has("help") || !args.has("train") || !args.has("test")) {
      std::cout << usage << "\n";
      return args.has("help") ? 0 : 2;
    }
    agsp::predictor::useSingleThread();
    const int updates = args.has("updates") ? static_cast<int>(args.integer("updates", 0)) : 2000;
    const long seed = args.has("seed") ? args.integer("seed", 0) : 0;
    const int d_model = args.has("d-model") ? static_cast<int>(args.integer("d-model", 8)) : 32;
    const double lr = args.has("lr") ? args.real("lr", 0) : 1e-3;
    if (!(lr > 0) || !std::isfinite(lr))
      throw std::invalid_argument("--lr must be a positive number");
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
    const PairSet train = agsp::predictor::loadPairSet(args.str("train"));
    const PairSet test = agsp::predictor::loadPairSet(args.str("test"));
    if (train.token_dim != test.token_dim || train.seq_len != test.seq_len)
      throw std::invalid_argument(
          "--train and --test hold windows of other sizes (legs or seq_len)");
    if (train.rows() < 10 || train.episode_start.empty() || test.rows() < 1)
      throw std::invalid_argument(
          "--train needs at least 10 pairs of one episode, --test one pair");
    const int td = train.token_dim, seq = train.seq_len, ws = seq * td;

    agsp::predictor::RunningStats tokens(td), targets(3);
    for (int i = 0; i < train.rows(); ++i) {
      tokens.add(&train.windows[static_cast<std::size_t>(i) * ws +
                                (seq - 1) * td]);  // each step's own token once
      targets.add(&train.targets[i * 3]);
    }
    // Naive and classical predictors. The Kalman baseline's prior is chosen on a validation
    // split of the training episodes (the last 20%), then refit on all of them.
    const int episodes = static_cast<int>(train.episode_start.size());
    const int val_start =
        episodes > 1
            ? train.episode_start[static_cast<std::size_t>(episodes - std::max(1, episodes / 5))]
            : train.rows() * 4 / 5;
    const double ridges[] = {1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0};
    double best_ridge = ridges[0], best_r2 = -1e300;
    std::string validation;
    for (double ridge : ridges) {
      agsp::predictor::KalmanPredictor k(ws, 1.0, ridge);
      for (int i = 0; i < val_start; ++i)
        k.update(&train.windows[static_cast<std::size_t>(i) * ws], &train.targets[i * 3]);
      k.fit();
      PredictionMetrics v;
      for (int i = val_start; i < train.rows(); ++i) {
        float h[3], w[3];
        k.predict(&train.windows[static_cast<std::size_t>(i) * ws], h);
        train.toWorld(i, h, w);
        v.add(w, &train.world[i * 3]);
      }
      char buf[96];
      std::snprintf(buf, sizeof(buf), "%s{\"ridge\": %g, \"r2_mean\": %.4f}",
                    validation.empty() ? "" : ", ", ridge, v.meanR2());
      validation += buf;
      if (v.meanR2() > best_r2) best_r2 = v.meanR2(), best_ridge = ridge;
    }
    PredictionMetrics zero, last, kalman, kalman_train, run_metrics;
    agsp::predictor::KalmanPredictor rls(ws, 1.0, best_ridge);
    for (int i = 0; i < train.rows(); ++i)
      rls.update(&train.windows[static_cast<std::size_t>(i) * ws], &train.targets[i * 3]);
    rls.fit();
    for (int i = 0; i < train.rows(); ++i) {  // in-sample fit, to tell over-fitting from no signal
      float k[3], kw[3];
      rls.predict(&train.windows[static_cast<std::size_t>(i) * ws], k);
      train.toWorld(i, k, kw);
      kalman_train.add(kw, &train.world[i * 3]);
    }
    const bool has_run = !test.run_pred.empty();
    std::vector<float> prev(3, 0.0f);
    for (int i = 0; i < test.rows(); ++i) {
      if (std::find(test.episode_start.begin(), test.episode_start.end(), i) !=
          test.episode_start.end())
        prev.assign(3, 0.0f);
      const float z[3] = {0, 0, 0};
      float k[3], kw[3];
      rls.predict(&test.windows[static_cast<std::size_t>(i) * ws], k);
      test.toWorld(i, k, kw);
      zero.add(z, &test.world[i * 3]);
      last.add(prev.data(), &test.world[i * 3]);
      kalman.add(kw, &test.world[i * 3]);
      if (has_run) run_metrics.add(&test.run_pred[i * 3], &test.world[i * 3]);
      prev.assign(&test.world[i * 3], &test.world[i * 3] + 3);
    }
    const auto tstd = targets.stddev();
    std::printf(
        "{\"train\": \"%s\", \"test\": \"%s\", \"legs\": %d, \"train_steps\": %d, "
        "\"test_steps\": %d, \"updates\": %d, \"d_model\": %d, \"lr\": %g, \"batch\": %d, "
        "\"ema\": %g, \"target_std\": [%.4f, %.4f, %.4f], \"kalman_ridge\": %g, "
        "\"kalman_validation\": [%s], \"results\": [\n",
        args.str("train").c_str(), args.str("test").c_str(), train.legs, train.rows(), test.rows(),
        updates, d_model, lr, batch, ema, tstd[0], tstd[1], tstd[2], best_ridge,
        validation.c_str());
    report("zero", zero, false);
    report("last", last, false);
    report("kalman", kalman, false);
    report("kalman_train_set", kalman_train, objectives.empty() && !has_run);
    if (has_run) report("run_predictor", run_metrics, objectives.empty());
    for (const std::string& objective : objectives) {
      agsp::predictor::AgspConfig c;
      c.token_dim = td;
      c.seq_len = seq;
      c.d_model = d_model;
      c.objective = objective;
      c.lr = lr;
      c.batch = batch;
      c.ema = ema;
      c.seed = static_cast<std::uint64_t>(seed);
      agsp::predictor::AgspModel model(c);
      model.setNormalization(tokens, targets);
      model.fitUniform(train.windows.data(), train.targets.data(), train.rows(), updates,
                       static_cast<std::uint64_t>(seed) + 1);
      std::vector<float> p(static_cast<std::size_t>(test.rows()) * 3);
      model.predict(test.windows.data(), test.rows(), p.data());
      PredictionMetrics m;
      double spread = 0;  // does the rl objective collapse to a constant? std of its predictions
      std::array<double, 3> mean{};
      for (int i = 0; i < test.rows(); ++i) test.toWorld(i, &p[i * 3], &p[i * 3]);
      for (int i = 0; i < test.rows(); ++i) {
        m.add(&p[i * 3], &test.world[i * 3]);
        for (int k = 0; k < 3; ++k) mean[k] += p[i * 3 + k] / test.rows();
      }
      for (int i = 0; i < test.rows(); ++i) {
        for (int k = 0; k < 3; ++k)
          spread += (p[i * 3 + k] - mean[k]) * (p[i * 3 + k] - mean[k]) / test.rows();
      }
      std::printf("    {\"prediction_std\": %.5f},\n", std::sqrt(spread / 3));
      std::vector<float> pt(static_cast<std::size_t>(train.rows()) * 3);
      model.predict(train.windows.data(), train.rows(), pt.data());
      PredictionMetrics in_sample;
      for (int i = 0; i < train.rows(); ++i) {
        train.toWorld(i, &pt[i * 3], &pt[i * 3]);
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
