// agsp_rollouts: records the causal (window, dV) pairs of rollouts of an exported policy, the
// data agsp_predictor_study (agsp_predictor) trains and scores predictors on.
//   agsp_rollouts --run DIR --out FILE.pairs [--episodes 20] [--seed S] [--noise 0.1]
//                 [--seq-len 5] [--run-predictor]
// --run-predictor (agsp runs): the run's own exported predictor fills the policy's dV slots, so
// the rollouts are the gait the policy was trained for, and its predictions are recorded (the
// study's "run_predictor" row).
#include <iostream>
#include <memory>
#include <string>

#include "agsp_learner/rollouts.h"
#include "agsp_learner/td3.h"
#include "agsp_learner/trainer.h"
#include "agsp_leg_controller/policy_runtime.h"
#include "agsp_msgs/cli_args.h"

int main(int argc, char** argv) {
  const char* usage =
      "usage: agsp_rollouts --run DIR --out FILE.pairs [--episodes 20] [--seed S] [--noise 0.1] "
      "[--seq-len 5] [--run-predictor]";
  try {
    agsp::cli::Args args(argc, argv, {"run", "out", "episodes", "seed", "noise", "seq-len"},
                         {"run-predictor", "help"});
    if (args.has("help")) {
      std::cout << usage << "\n";
      return 0;
    }
    if (!args.has("run") || !args.has("out"))
      throw std::invalid_argument("--run DIR and --out FILE are required");
    agsp::learner::useSingleThread();
    agsp::leg_controller::PolicyRuntime policy(args.str("run"));
    const agsp::learner::EvalSetup setup = agsp::learner::evalSetup(args.str("run"), 0);
    agsp::learner::PairRollout r;
    r.env = setup.env;
    r.episodes = args.has("episodes") ? static_cast<int>(args.integer("episodes", 1)) : 20;
    r.seed = args.has("seed") ? static_cast<std::uint64_t>(args.integer("seed", 0)) : 0;
    r.noise = args.has("noise") ? args.real("noise", 0) : 0.1;
    r.seq_len = args.has("seq-len") ? static_cast<int>(args.integer("seq-len", 1)) : 5;
    std::unique_ptr<agsp::predictor::DvPredictor> run_predictor;
    if (args.has("run-predictor")) {
      if (policy.info().method != "agsp" || !setup.config)
        throw std::invalid_argument("--run-predictor needs an agsp run with its config.yaml");
      run_predictor = agsp::learner::loadRunPredictor(setup.dir, *setup.config);
    }
    const auto pairs = agsp::learner::collectPairs(policy, r, run_predictor.get());
    agsp::predictor::savePairSet(pairs, args.str("out"));
    std::cout << "{\"run\": \"" << args.str("run") << "\", \"out\": \"" << args.str("out")
              << "\", \"pairs\": " << pairs.rows() << ", \"env_steps\": " << pairs.env_steps
              << ", \"episodes\": " << pairs.episode_start.size() << "}\n";
    return 0;
  } catch (const std::invalid_argument& e) {
    std::cerr << "agsp_rollouts: error: " << e.what() << "\n" << usage << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "agsp_rollouts: error: " << e.what() << "\n";
    return 1;
  }
}
