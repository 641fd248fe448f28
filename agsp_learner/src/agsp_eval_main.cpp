// agsp_eval: evaluate an exported policy without exploration noise.
//   agsp_eval --run DIR [--episodes 100] [--seed S] [--legs N] [--json]
#include <cstdio>
#include <iostream>

#include "agsp_learner/evaluator.h"
#include "agsp_learner/td3.h"
#include "agsp_leg_controller/policy_runtime.h"
#include "cli_args.h"

int main(int argc, char** argv) {
  const char* usage = "usage: agsp_eval --run DIR [--episodes 100] [--seed S] [--legs N] [--json]";
  try {
    agsp::learner::cli::Args args(argc, argv, {"run", "episodes", "seed", "legs"}, {"json", "help"});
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
    agsp::sim::AntEnvConfig env;
    env.model.legs = legs;
    const auto kind = agsp::learner::agentKindOf(info.method);
    agsp::sim::AntEnv probe(env);
    const agsp::learner::AgentInterface agent(probe.legs(), kind);
    if (legs != info.legs || agent.obsDim() != info.obs_dim || agent.actDim() != info.act_dim) {
      std::cerr << "agsp_eval: error: the policy in " << args.str("run") << " was trained for " << info.legs
                << " legs (obs " << info.obs_dim << ", act " << info.act_dim << "); --legs " << legs
                << " needs obs " << agent.obsDim() << ", act " << agent.actDim() << "\n";
      return 1;
    }
    const auto r = agsp::learner::evaluate(
        env, kind, [&policy](const float* o, int rows, float* out) { policy.act(o, rows, out); }, episodes,
        static_cast<std::uint64_t>(seed));
    std::printf(
        "{\"run\": \"%s\", \"method\": \"%s\", \"legs\": %d, \"policy_env_steps\": %ld, \"episodes\": %d, "
        "\"seed\": %ld, \"mean_return\": %.3f, \"std_return\": %.3f, \"min_return\": %.3f, \"max_return\": %.3f, "
        "\"failure_rate\": %.4f, \"early_termination_rate\": %.4f, \"mean_forward_velocity\": %.4f, "
        "\"mean_forward\": %.3f, \"mean_healthy\": %.3f, \"mean_ctrl\": %.3f, \"mean_contact\": %.3f, "
        "\"mean_length\": %.2f, \"success_threshold\": 1500}\n",
        args.str("run").c_str(), info.method.c_str(), legs, info.env_steps, r.episodes, seed, r.mean_return,
        r.std_return, r.min_return, r.max_return, r.failure_rate, r.early_termination_rate, r.mean_forward_velocity,
        r.mean_forward, r.mean_healthy, r.mean_ctrl, r.mean_contact, r.mean_length);
    return 0;
  } catch (const std::invalid_argument& e) {
    std::cerr << "agsp_eval: error: " << e.what() << "\n" << usage << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "agsp_eval: error: " << e.what() << "\n";
    return 1;
  }
}
