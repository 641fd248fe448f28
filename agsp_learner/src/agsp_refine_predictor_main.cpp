// agsp_refine_predictor: trains an agsp run's predictor further on the run's final gait and
// writes the result as a new run directory (policy unchanged), for agsp_eval.
//   agsp_refine_predictor --run DIR --out DIR [--episodes 50] [--updates 8000] [--noise 0.1]
//                         [--seed S] [--max-steps N] [--buffer-pairs N]
// --max-steps N stops the rollouts after N env steps (the episode in progress is cut there), so
// a refinement can be held to what is left of a step budget. --buffer-pairs N adds the newest N
// pairs of the training's own pair buffer (the run's checkpoint.bin); with --episodes 0 they are
// all the refinement trains on, and it takes no env step beyond the training.
#include <iostream>
#include <string>

#include "agsp_learner/predictor_refine.h"
#include "agsp_learner/td3.h"
#include "cli_args.h"

int main(int argc, char** argv) {
  const char* usage =
      "usage: agsp_refine_predictor --run DIR --out DIR [--episodes 50] [--updates 8000] "
      "[--noise 0.1] [--seed S] [--max-steps N] [--buffer-pairs N]";
  try {
    agsp::learner::cli::Args args(
        argc, argv,
        {"run", "out", "episodes", "updates", "noise", "seed", "max-steps", "buffer-pairs"},
        {"help"});
    if (args.has("help")) {
      std::cout << usage << "\n";
      return 0;
    }
    if (!args.has("run") || !args.has("out"))
      throw std::invalid_argument("--run DIR and --out DIR are required");
    agsp::learner::RefineOptions o;
    if (args.has("episodes")) o.episodes = static_cast<int>(args.integer("episodes", 0));
    if (args.has("buffer-pairs")) o.buffer_pairs = args.integer("buffer-pairs", 0);
    if (args.has("updates")) o.updates = static_cast<int>(args.integer("updates", 0));
    if (args.has("max-steps")) o.max_env_steps = args.integer("max-steps", 1);
    if (args.has("seed")) o.seed = static_cast<std::uint64_t>(args.integer("seed", 0));
    if (args.has("noise")) {
      std::size_t pos = 0;
      const std::string v = args.str("noise");
      try {
        o.noise = std::stod(v, &pos);
      } catch (const std::exception&) {
        pos = 0;
      }
      if (pos == 0 || pos != v.size() || !(o.noise >= 0))
        throw std::invalid_argument("--noise expects a number >= 0, got '" + v + "'");
    }
    agsp::learner::useSingleThread();
    const auto r = agsp::learner::refinePredictor(args.str("run"), args.str("out"), o);
    std::cout << agsp::learner::refineSummaryJson(args.str("run"), args.str("out"), r, o) << "\n";
    return 0;
  } catch (const std::invalid_argument& e) {
    std::cerr << "agsp_refine_predictor: error: " << e.what() << "\n" << usage << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "agsp_refine_predictor: error: " << e.what() << "\n";
    return 1;
  }
}
