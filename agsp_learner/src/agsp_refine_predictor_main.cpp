// agsp_refine_predictor: trains an agsp run's predictor further on the run's final gait and
// writes the result as a new run directory (policy unchanged), for agsp_eval.
//   agsp_refine_predictor --run DIR --out DIR [--episodes 50] [--updates 8000] [--noise 0.1]
//                         [--seed S] [--max-steps N] [--buffer-pairs N] [--lr X] [--batch N]
//                         [--swa-from N] [--swa-every K] [--provisional-action] [--mirror]
//                         [--draw-seed S] [--provisional-passes K]
// --max-steps N stops the rollouts after N env steps (the episode in progress is cut there), so
// a refinement can be held to what is left of a step budget. --buffer-pairs N adds the newest N
// pairs of the training's own pair buffer (the run's checkpoint.bin); with --episodes 0 they are
// all the refinement trains on, and it takes no env step beyond the training. --lr and --batch
// set the refinement's Adam step size and batch (default, or 0: the run's agsp_lr / agsp_batch).
// --swa-from N [--swa-every K] (stochastic weight averaging): the refined predictor is the mean of
// its weights after update N and every K updates (default 1000) from there to the last.
// --provisional-action first widens the predictor's tokens to the step's provisional action
// (agsp_provisional_action: the deterministic policy's action with the previous step's
// prediction, zero embedding weights for the new inputs) and trains it on rollouts with them;
// agsp_eval runs it, the ROS predictor nodelet refuses it (its step has no provisional actions).
// --provisional-passes K (agsp_provisional_passes): the tokens' provisional action is computed
// K times, each pass with the prediction made from the window that holds the last pass's action
// (in the rollouts the run's own predictor predicts between the passes); agsp_eval runs K.
// --mirror also trains on the left-right mirror image of every pair (TokenMirror: the pair the
// simulator makes from the mirrored state and actions): twice the pairs, no env step more.
// --draw-seed S seeds the updates' batch draws (default: --seed + 1); the rollouts stay those of
// --seed, so refinements that differ only in it are members for --ensemble.
//   agsp_refine_predictor --average DIR,DIR[,...] --out DIR
// averages the predictor weights of refined runs of one source made on the same rollouts (they
// may differ in updates, --lr, --batch): a new run with no env step beyond those rollouts.
//   agsp_refine_predictor --ensemble DIR,DIR[,...] --out DIR
// takes the same members and predicts with the mean of their predictions (an output ensemble,
// one predictor file per member) instead of the mean of their weights.
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "agsp_learner/predictor_refine.h"
#include "agsp_learner/td3.h"
#include "cli_args.h"

int main(int argc, char** argv) {
  const char* usage =
      "usage: agsp_refine_predictor --run DIR --out DIR [--episodes 50] [--updates 8000] "
      "[--noise 0.1] [--seed S] [--max-steps N] [--buffer-pairs N] [--lr X] [--batch N] "
      "[--swa-from N] [--swa-every K] [--provisional-action] [--provisional-passes K] [--mirror] "
      "[--draw-seed S]\n"
      "       agsp_refine_predictor --average DIR,DIR[,...] --out DIR\n"
      "       agsp_refine_predictor --ensemble DIR,DIR[,...] --out DIR";
  try {
    agsp::learner::cli::Args args(
        argc, argv,
        {"run", "out", "episodes", "updates", "noise", "seed", "max-steps", "buffer-pairs", "lr",
         "batch", "swa-from", "swa-every", "average", "draw-seed", "ensemble",
         "provisional-passes"},
        {"help", "provisional-action", "mirror"});
    if (args.has("help")) {
      std::cout << usage << "\n";
      return 0;
    }
    if (args.has("average") && args.has("ensemble"))
      throw std::invalid_argument("--average and --ensemble exclude each other");
    if (args.has("average") || args.has("ensemble")) {
      const std::string mode = args.has("ensemble") ? "ensemble" : "average";
      if (!args.has("out") || args.has("run"))
        throw std::invalid_argument("--" + mode + " DIR,DIR[,...] needs --out DIR and no --run");
      for (const char* other : {"episodes", "updates", "noise", "seed", "max-steps", "buffer-pairs",
                                "lr", "batch", "swa-from", "swa-every", "provisional-action",
                                "mirror", "draw-seed", "provisional-passes"})
        if (args.has(other))
          throw std::invalid_argument(std::string("--") + other + " is a refinement option; --" +
                                      mode + " only combines refined runs");
      std::vector<std::string> members;
      const std::string listed = args.str(mode);
      if (listed.empty() || listed.back() == ',')
        throw std::invalid_argument("--" + mode + ": an empty directory in the list");
      std::istringstream list(listed);
      for (std::string dir; std::getline(list, dir, ',');) {
        if (dir.empty())
          throw std::invalid_argument("--" + mode + ": an empty directory in the list");
        members.push_back(dir);
      }
      const auto a = mode == "ensemble"
                         ? agsp::learner::ensembleRefinements(members, args.str("out"))
                         : agsp::learner::averageRefinements(members, args.str("out"));
      std::cout << agsp::learner::averageSummaryJson(args.str("out"), a) << "\n";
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
    if (args.has("draw-seed")) o.draw_seed = args.integer("draw-seed", 0);
    if (args.has("noise")) o.noise = args.real("noise", 0);
    if (args.has("lr")) o.lr = args.real("lr", 0);
    if (args.has("batch")) o.batch = static_cast<int>(args.integer("batch", 0));
    // Update counts are ints: a larger number must not wrap into a small one.
    const auto count = [&args](const char* key, long min) {
      const long v = args.integer(key, min);
      if (v > std::numeric_limits<int>::max())
        throw std::invalid_argument(std::string("--") + key + " is " + std::to_string(v) +
                                    ": expected at most " +
                                    std::to_string(std::numeric_limits<int>::max()));
      return static_cast<int>(v);
    };
    if (args.has("swa-from")) o.swa_from = count("swa-from", 1);
    if (args.has("swa-every")) o.swa_every = count("swa-every", 1);
    if (args.has("provisional-passes")) o.provisional_passes = count("provisional-passes", 1);
    o.provisional_action = args.has("provisional-action");
    o.mirror = args.has("mirror");
    if (args.has("swa-every") && !args.has("swa-from"))
      throw std::invalid_argument("--swa-every K needs --swa-from N");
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
