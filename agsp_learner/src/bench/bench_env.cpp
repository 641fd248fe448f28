#include "bench_common.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

#include "agsp_sim/ant_env.h"

namespace agsp::learner::bench {
namespace {

struct Rates {
  double env = 0.0;
  double bare = 0.0;
};

// Best of `rounds` alternating timings of AntEnv::step and of a bare 5 x mj_step loop on the
// same model with the same pre-drawn actions (alternating keeps both under the same load).
Rates measure(int legs, long steps, int rounds) {
  sim::AntEnvConfig cfg;
  cfg.model.legs = legs;
  sim::AntEnv env(cfg);
  const int na = env.actionDim();
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> actions(static_cast<std::size_t>(steps) * na);
  for (auto& a : actions) a = u(rng);

  const mjModel* m = env.model();
  mjData* d = mj_makeData(m);
  using Clock = std::chrono::steady_clock;
  Rates best;
  for (int r = 0; r < rounds; ++r) {
    env.reset(static_cast<std::uint64_t>(r));
    auto t0 = Clock::now();
    for (long k = 0; k < steps; ++k) {
      if (env.done()) env.reset(static_cast<std::uint64_t>(k));
      env.step(&actions[static_cast<std::size_t>(k) * na], na);
    }
    const double env_s = std::chrono::duration<double>(Clock::now() - t0).count();

    mj_resetData(m, d);
    t0 = Clock::now();
    for (long k = 0; k < steps; ++k) {
      if (k % cfg.max_steps == 0) mj_resetData(m, d);
      std::copy_n(&actions[static_cast<std::size_t>(k) * na], na, d->ctrl);
      for (int f = 0; f < cfg.frame_skip; ++f) mj_step(m, d);
    }
    const double bare_s = std::chrono::duration<double>(Clock::now() - t0).count();
    best.env = std::max(best.env, steps / env_s);
    best.bare = std::max(best.bare, steps / bare_s);
  }
  mj_deleteData(d);
  return best;
}

}  // namespace

int runEnvBench(const Options& opt) {
  const long steps = opt.getLong("steps", 10000);
  const int rounds = static_cast<int>(opt.getLong("rounds", 3));
  const Rates a4 = measure(4, steps, rounds);
  const Rates a8 = measure(8, steps, rounds);
  std::printf(
      "{\"bench\": \"env\", \"steps_per_round\": %ld, \"rounds\": %d, "
      "\"env_steps_per_s_ant4\": %.1f, \"bare_mujoco_steps_per_s_ant4\": %.1f, \"ratio_ant4\": %.4f, "
      "\"env_steps_per_s_ant8\": %.1f, \"bare_mujoco_steps_per_s_ant8\": %.1f, \"ratio_ant8\": %.4f}\n",
      steps, rounds, a4.env, a4.bare, a4.env / a4.bare, a8.env, a8.bare, a8.env / a8.bare);
  return 0;
}

}  // namespace agsp::learner::bench
