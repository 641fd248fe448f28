// agsp_bench td3: full TD3 updates of the shared-policy learner against the machine's sgemm.
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>

#include "agsp_learner/replay_buffer.h"
#include "agsp_learner/td3.h"
#include "bench_common.h"

namespace agsp::learner::bench {
namespace {

using Clock = std::chrono::steady_clock;

// Seconds per (m x k)(k x n) single-precision product on one core (best of several runs).
double sgemmSeconds(std::int64_t m, std::int64_t k, std::int64_t n) {
  torch::Tensor a = torch::randn({m, k}), b = torch::randn({k, n}), c = torch::zeros({m, n});
  const int reps = static_cast<int>(std::clamp<double>(2e8 / (2.0 * m * k * n), 20, 5000));
  double best = 1e9;
  for (int round = 0; round < 5; ++round) {
    const auto t0 = Clock::now();
    for (int r = 0; r < reps; ++r) torch::mm_out(c, a, b);
    best = std::min(best, std::chrono::duration<double>(Clock::now() - t0).count() / reps);
  }
  return best;
}

}  // namespace

int runTd3Bench(const Options& opt) {
  useSingleThread();
  Td3Config cfg;
  cfg.obs_dim = static_cast<int>(opt.getLong("obs", 30));
  cfg.act_dim = static_cast<int>(opt.getLong("act", 2));
  cfg.batch = static_cast<int>(opt.getLong("batch", 200));
  const int hidden = static_cast<int>(opt.getLong("hidden", 256));
  cfg.hidden = {hidden, hidden};
  cfg.joint_legs = static_cast<int>(opt.getLong("joint", 1));  // > 1: critic sees that many legs' actions
  const long updates = opt.getLong("updates", 3000);

  // A replay buffer of random transitions, as large as a pooled ant4 buffer after 25k steps.
  ReplayBuffer buffer(100000, cfg.obs_dim, cfg.act_dim);
  std::mt19937_64 rng(0);
  std::normal_distribution<float> g(0.0f, 1.0f);
  std::vector<float> o(cfg.obs_dim), a(cfg.act_dim), o2(cfg.obs_dim);
  for (int i = 0; i < 100000 / cfg.joint_legs; ++i) {  // whole steps of joint_legs rows
    for (int l = 0; l < cfg.joint_legs; ++l) {
      for (auto& v : o) v = g(rng);
      for (auto& v : a) v = std::clamp(g(rng), -1.0f, 1.0f);
      for (auto& v : o2) v = g(rng);
      buffer.addRows(1, o.data(), a.data(), g(rng), o2.data(), i % 50 == 0);
    }
  }
  Td3 td3(cfg);
  for (int i = 0; i < 100; ++i) td3.update(buffer, rng);  // warm caches and allocator
  double best = 1e9;
  for (int round = 0; round < 3; ++round) {
    const auto t0 = Clock::now();
    for (long i = 0; i < updates; ++i) td3.update(buffer, rng);
    best = std::min(best, std::chrono::duration<double>(Clock::now() - t0).count() / updates);
  }

  double flops = 0.0, ideal = 0.0;
  for (const auto& s : Td3::matmulShapes(cfg)) {
    flops += s.count * 2.0 * s.m * s.k * s.n;
    ideal += s.count * sgemmSeconds(s.m, s.k, s.n);
  }
  const double ups = 1.0 / best;
  const double gflops = flops * ups / 1e9;
  const double sgemm = flops / ideal / 1e9;
  std::printf(
      "{\"bench\": \"td3\", \"obs\": %d, \"act\": %d, \"joint_legs\": %d, \"batch\": %d, \"hidden\": %d, \"policy_delay\": %d, "
      "\"updates_per_s\": %.1f, \"ms_per_update\": %.4f, \"mflop_per_update\": %.3f, \"gflops\": %.3f, "
      "\"sgemm_gflops\": %.3f, \"fraction_of_sgemm\": %.4f, \"threads\": %d}\n",
      cfg.obs_dim, cfg.act_dim, cfg.joint_legs, cfg.batch, hidden, cfg.policy_delay, ups, 1e3 * best, flops / 1e6, gflops, sgemm,
      gflops / sgemm, at::get_num_threads());
  return 0;
}

}  // namespace agsp::learner::bench
