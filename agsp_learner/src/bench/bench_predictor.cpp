// agsp_bench predictor: AGSP inference latency (batch 1, as a module calls it), predictor
// training updates/s, and the wall-time ratio of --method agsp to --method baseline.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "agsp_learner/td3.h"
#include "agsp_learner/trainer.h"
#include "agsp_predictor/agsp_model.h"
#include "bench_common.h"

namespace agsp::learner::bench {
namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Wall and process CPU seconds of a training (CPU time, of all threads, is the work done, also
// on a loaded machine where wall time is not).
std::pair<double, double> trainTime(const TrainConfig& c, const std::string& dir) {
  std::filesystem::remove_all(dir);
  const auto t0 = Clock::now();
  const std::clock_t c0 = std::clock();
  {
    Trainer t(c, dir, false, nullptr);
    t.run();
  }  // destroyed inside the timing: an asynchronous predictor training in flight is waited for
  const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  const double s = seconds(t0);
  std::filesystem::remove_all(dir);
  return {s, cpu};
}

}  // namespace

int runPredictorBench(const Options& opt) {
  useSingleThread();
  const int legs = static_cast<int>(opt.getLong("legs", 4));
  TrainConfig base;
  base.legs = legs;
  base.steps = opt.getLong("steps", 15000);
  base.warmup_steps = std::min(base.steps / 3, 5000L);
  base.eval_interval = base.steps;
  base.eval_episodes = 1;
  base.checkpoint_interval = base.steps * 10;
  base.replay_capacity = 200000;
  base.agsp_d_model = static_cast<int>(opt.getLong("d_model", base.agsp_d_model));
  base.critic = opt.getString("critic", "joint");
  // The thesis's schedule by default.
  // (Options::getLong rejects values <= 0.)
  base.predictor_updates =
      static_cast<int>(opt.getLong("predictor_updates", base.predictor_updates));

  // --agsp_ema D: also measure the weight-averaged predictor (updates/s and a training).
  const double ema = opt.getDouble("agsp_ema", 0.0);
  if (!(ema >= 0.0 && ema < 1.0))
    throw std::invalid_argument("--agsp_ema expects a number in [0, 1)");
  // Switches are read before any training runs, so a malformed one fails at once.
  // --predictor_async 1: the same agsp training with the predictor trained in a second thread.
  const bool with_async = opt.getFlag("predictor_async");

  predictor::AgspConfig a;
  a.token_dim = 11 + 6 * legs;
  a.d_model = base.agsp_d_model;
  a.batch = base.agsp_batch;
  predictor::AgspModel model(a);
  std::vector<float> w(static_cast<std::size_t>(a.batch) * a.seq_len * a.token_dim, 0.1f),
      t(3 * a.batch, 0.01f), out(3);
  // Batch-1 forward latencies in ms, sorted (50 untimed calls first).
  auto latencies = [&out](predictor::AgspModel& m, const std::vector<float>& window) {
    for (int i = 0; i < 50; ++i) m.predict(window.data(), 1, out.data());
    std::vector<double> l;
    for (int i = 0; i < 2000; ++i) {
      const auto t0 = Clock::now();
      m.predict(window.data(), 1, out.data());
      l.push_back(seconds(t0) * 1e3);
    }
    std::sort(l.begin(), l.end());
    return l;
  };
  const std::vector<double> lat = latencies(model, w);
  const int n_up = static_cast<int>(opt.getLong("updates", 100));
  // Updates/s of a model on the same batch (5 untimed updates first).
  auto updatesPerSecond = [&](predictor::AgspModel& m) {
    for (int i = 0; i < 5; ++i) m.update(w.data(), t.data(), a.batch);
    const auto t0 = Clock::now();
    for (int i = 0; i < n_up; ++i) m.update(w.data(), t.data(), a.batch);
    return n_up / seconds(t0);
  };
  const double ups = updatesPerSecond(model);
  double ups_ema = 0.0;
  if (ema > 0.0) {
    predictor::AgspConfig ae = a;
    ae.ema = ema;
    predictor::AgspModel averaged(ae);
    ups_ema = updatesPerSecond(averaged);
  }

  const std::string tmp = std::filesystem::temp_directory_path().string() + "/agsp_bench_predictor";
  TrainConfig agsp = base;
  agsp.method = "agsp";
  const auto [wall_base, cpu_base] = trainTime(base, tmp + "_baseline");
  const auto [wall_agsp, cpu_agsp] = trainTime(agsp, tmp + "_agsp");
  double wall_ema = 0.0, cpu_ema = 0.0;
  if (ema > 0.0) {
    TrainConfig e = agsp;
    e.agsp_ema = ema;
    std::tie(wall_ema, cpu_ema) = trainTime(e, tmp + "_agsp_ema");
  }
  double wall_async = 0.0, cpu_async = 0.0;
  if (with_async) {
    TrainConfig as = agsp;
    as.predictor_async = true;
    std::tie(wall_async, cpu_async) = trainTime(as, tmp + "_agsp_async");
  }
  const long learning = base.steps - base.warmup_steps;
  std::printf(
      "{\"bench\": \"predictor\", \"legs\": %d, \"token_dim\": %d, \"d_model\": %d, \"layers\": "
      "%d, \"heads\": %d, "
      "\"latency_ms_p50\": %.4f, \"latency_ms_p99\": %.4f, \"batch\": %d, \"updates_per_s\": %.2f, "
      "\"train_steps\": %ld, \"learning_steps\": %ld, \"predictor_trainings\": %ld, "
      "\"predictor_updates\": %d, "
      "\"wall_s_baseline\": %.2f, "
      "\"wall_s_agsp\": %.2f, \"agsp_overhead\": %.4f, \"critic\": \"%s\", \"cpu_s_baseline\": "
      "%.2f, \"cpu_s_agsp\": %.2f, "
      "\"agsp_cpu_overhead\": %.4f",
      legs, a.token_dim, a.d_model, a.layers, a.heads, lat[lat.size() / 2],
      lat[lat.size() * 99 / 100], a.batch, ups, base.steps, learning,
      learning / base.predictor_interval, base.predictor_updates, wall_base, wall_agsp,
      wall_agsp / wall_base - 1.0, base.critic.c_str(), cpu_base, cpu_agsp,
      cpu_agsp / cpu_base - 1.0);
  if (ema > 0.0) {
    std::printf(
        ", \"agsp_ema\": %g, \"updates_per_s_ema\": %.2f, \"wall_s_agsp_ema\": %.2f, "
        "\"cpu_s_agsp_ema\": %.2f, \"agsp_ema_cpu_overhead\": %.4f",
        ema, ups_ema, wall_ema, cpu_ema, cpu_ema / cpu_base - 1.0);
  }
  if (with_async) {
    std::printf(
        ", \"wall_s_agsp_async\": %.2f, \"cpu_s_agsp_async\": %.2f, \"agsp_async_overhead\": %.4f",
        wall_async, cpu_async, wall_async / wall_base - 1.0);
  }
  std::printf("}\n");
  return 0;
}

}  // namespace agsp::learner::bench
