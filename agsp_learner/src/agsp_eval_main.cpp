// agsp_eval: evaluate an exported policy without exploration noise.
//   agsp_eval --run DIR [--episodes 100] [--seed S] [--legs N] [--dv-trace FILE.csv] [--json]
//             [--disable-leg K[,K2...] [--at STEP] [--lock-leg]]
// Prints one JSON object: returns, failure rate and its causes (torso below / above the
// healthy range, non-finite state, low return), and for agsp runs the predictor's accuracy.
// --disable-leg: those legs' motors go limp (zero torque) from control step --at (default 0)
// of every episode; with --lock-leg their joints are held where they are at that step instead.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "agsp_learner/evaluator.h"
#include "agsp_learner/td3.h"
#include "agsp_learner/trainer.h"
#include "agsp_leg_controller/policy_runtime.h"
#include "agsp_msgs/cli_args.h"

int main(int argc, char** argv) {
  const char* usage =
      "usage: agsp_eval --run DIR [--episodes 100] [--seed S] [--legs N] [--dv-trace FILE.csv] "
      "[--json] [--disable-leg K[,K2...] [--at STEP] [--lock-leg]]";
  try {
    agsp::cli::Args args(argc, argv,
                         {"run", "episodes", "seed", "legs", "dv-trace", "disable-leg", "at"},
                         {"json", "help", "lock-leg"});
    if (args.has("help")) {
      std::cout << usage << "\n";
      return 0;
    }
    if (!args.has("run")) throw std::invalid_argument("--run DIR is required");
    const int episodes = args.has("episodes") ? static_cast<int>(args.integer("episodes", 1)) : 100;
    const long seed = args.has("seed") ? args.integer("seed", 0) : 0;
    agsp::learner::useSingleThread();
    agsp::leg_controller::PolicyRuntime policy(args.str("run"));
    const auto& info = policy.info();
    const int legs = args.has("legs") ? static_cast<int>(args.integer("legs", 4)) : info.legs;
    // The run's own environment (episode length, control cost) and success threshold.
    const agsp::learner::EvalSetup setup = agsp::learner::evalSetup(args.str("run"), legs);
    agsp::sim::AntEnvConfig env = setup.env;
    agsp::learner::LegFailure failure;
    if (args.has("disable-leg")) {
      failure.legs = args.indices("disable-leg", legs);
      failure.at_step =
          args.has("at") ? static_cast<int>(args.integer("at", 0, env.max_steps - 1)) : 0;
      if (args.has("lock-leg")) {
        failure.fault = agsp::sim::LegFault::kLocked;
        env.model.lockable_joints = true;  // inactive until the step: the same dynamics before
      }
    } else if (args.has("at") || args.has("lock-leg")) {
      throw std::invalid_argument("--at and --lock-leg go with --disable-leg K[,K2...]");
    }
    const double success_threshold = setup.success_threshold;
    const auto kind = agsp::learner::agentKindOf(info.method);
    agsp::sim::AntEnv probe(env);
    // A local-view module (module_view local) observes the same values on any body: it may run
    // zero-shot on another leg count; a full-view one (or a centralized agent) may not.
    const bool local = info.neighbours > 0;
    if (legs != info.legs && (!local || 2 * info.neighbours + 1 > legs)) {
      std::cerr << "agsp_eval: error: the policy in " << args.str("run") << " was trained for "
                << info.legs << " legs with the " << info.module_view << " module view; --legs "
                << legs << " needs a local-view policy with 2K+1 <= " << legs
                << " (module_view: local)\n";
      return 1;
    }
    const agsp::learner::AgentInterface agent(probe.legs(), kind, info.neighbours);
    if (agent.obsDim() != info.obs_dim || agent.actDim() != info.act_dim) {
      std::cerr << "agsp_eval: error: the policy in " << args.str("run") << " has obs "
                << info.obs_dim << ", act " << info.act_dim << "; its " << info.module_view
                << " view on " << legs << " legs needs obs " << agent.obsDim() << ", act "
                << agent.actDim() << "\n";
      return 1;
    }
    // Method agsp: the run's predictor fills the modules' dV slots, as in training.
    std::unique_ptr<agsp::predictor::DvPredictor> predictor;
    if (info.method == "agsp") {
      if (!setup.config)
        throw std::runtime_error(args.str("run") + ": method agsp needs the run's config.yaml");
      predictor = agsp::learner::loadRunPredictor(setup.dir, *setup.config);
      // Whole-body tokens are tied to the leg count; pooled ones (agsp_tokens) are not.
      if (legs != info.legs && predictor->tokens() != "pooled") {
        std::cerr << "agsp_eval: error: " << args.str("run") << " is an agsp policy whose "
                  << "predictor reads whole-body tokens of " << info.legs << " legs; --legs "
                  << legs << " needs one trained with agsp_tokens: pooled\n";
        return 1;
      }
    }
    // --dv-trace: true vs predicted dV of the first episode (agsp runs), for plots.
    std::unique_ptr<std::ofstream> trace;
    if (args.has("dv-trace")) {
      if (!predictor) throw std::invalid_argument("--dv-trace needs an agsp run (this one is " + info.method + ")");
      trace = std::make_unique<std::ofstream>(args.str("dv-trace"));
      if (!*trace) throw std::runtime_error("cannot write " + args.str("dv-trace"));
    }
    agsp::learner::EvalOptions options;
    options.success_threshold = success_threshold;
    options.predictor = predictor.get();
    options.trace = trace.get();
    options.failure = failure;
    options.neighbours = info.neighbours;
    const auto r = agsp::learner::evaluate(
        env, kind, [&policy](const float* o, int rows, float* out) { policy.act(o, rows, out); },
        episodes, static_cast<std::uint64_t>(seed), options);
    std::string failed = "";
    if (!failure.legs.empty()) {
      failed = ", \"disabled\": {\"legs\": [";
      for (std::size_t i = 0; i < failure.legs.size(); ++i)
        failed += (i ? ", " : "") + std::to_string(failure.legs[i]);
      failed += "], \"at_step\": " + std::to_string(failure.at_step) + ", \"mode\": \"" +
                (failure.fault == agsp::sim::LegFault::kLocked ? "locked" : "limp") + "\"}";
    }
    std::string pred = "";
    if (r.has_prediction) {
      const auto& p = r.prediction;
      const auto r2 = p.r2(), mae = p.mae();
      char buf[2048];
      std::snprintf(
          buf, sizeof(buf),
          ", \"prediction\": {\"predictor\": \"%s\", \"steps\": %ld, \"scored_steps\": %ld, "
          "\"normalized_error\": %.4f, \"within_30\": %.4f, \"normalized_error_l2\": %.4f, "
          "\"within_30_l2\": %.4f, \"r2\": [%.4f, %.4f, %.4f], \"mae\": [%.5f, %.5f, %.5f], "
          "\"zero\": {\"normalized_error\": %.4f, \"within_30\": %.4f, \"r2_mean\": %.4f}, "
          "\"last\": {\"normalized_error\": %.4f, \"within_30\": %.4f, \"within_30_l2\": %.4f, "
          "\"r2_mean\": %.4f}}",
          predictor->kind().c_str(), static_cast<long>(p.steps()),
          static_cast<long>(p.scoredSteps()), p.normalizedError(), p.within30(),
          p.normalizedErrorL2(), p.within30L2(), r2[0], r2[1], r2[2], mae[0], mae[1], mae[2],
          r.zero_prediction.normalizedError(), r.zero_prediction.within30(),
          r.zero_prediction.meanR2(), r.last_prediction.normalizedError(),
          r.last_prediction.within30(), r.last_prediction.within30L2(), r.last_prediction.meanR2());
      pred = buf;
    }
    std::printf(
        "{\"run\": \"%s\", \"method\": \"%s\", \"legs\": %d, \"policy_legs\": %d, "
        "\"module_view\": \"%s\", \"policy_env_steps\": %ld, "
        "\"episodes\": %d, "
        "\"seed\": %ld, \"mean_return\": %.3f, \"std_return\": %.3f, \"min_return\": %.3f, "
        "\"max_return\": %.3f, "
        "\"failure_rate\": %.4f, \"early_termination_rate\": %.4f, \"mean_forward_velocity\": "
        "%.4f, "
        "\"mean_forward\": %.3f, \"mean_healthy\": %.3f, \"mean_ctrl\": %.3f, \"mean_contact\": "
        "%.3f, "
        "\"mean_length\": %.2f, \"success_threshold\": %g, \"failures\": {\"torso_below_range\": "
        "%d, \"torso_above_range\": %d, \"non_finite\": %d, \"low_return\": %d}%s%s}\n",
        args.str("run").c_str(), info.method.c_str(), legs, info.legs, info.module_view.c_str(),
        info.env_steps, r.episodes, seed, r.mean_return, r.std_return, r.min_return, r.max_return,
        r.failure_rate, r.early_termination_rate, r.mean_forward_velocity, r.mean_forward,
        r.mean_healthy, r.mean_ctrl, r.mean_contact, r.mean_length, success_threshold,
        r.below_range, r.above_range, r.non_finite, r.low_return, failed.c_str(), pred.c_str());
    return 0;
  } catch (const std::invalid_argument& e) {
    std::cerr << "agsp_eval: error: " << e.what() << "\n" << usage << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "agsp_eval: error: " << e.what() << "\n";
    return 1;
  }
}
