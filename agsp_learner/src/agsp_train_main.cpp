// agsp_train: TD3 training of the N-leg ant without ROS.
//   agsp_train --legs N[,N2...] --method baseline|agsp|centralized --steps K --seed S --out DIR
//              [--config FILE.yaml] [--resume]
//   (several leg counts: training on a mix of bodies, train_legs; evaluations on the first)
//   agsp_train --config-keys   (every config key with its default, values and meaning)
#include <fstream>
#include <iostream>
#include <vector>

#include "agsp_learner/td3.h"
#include "agsp_learner/trainer.h"
#include "agsp_msgs/cli_args.h"

int main(int argc, char** argv) {
  const char* usage =
      "usage: agsp_train --legs N[,N2...] --method baseline|agsp|centralized --steps K --seed S "
      "--out DIR "
      "[--config FILE.yaml] [--resume] | --config-keys";
  try {
    agsp::cli::Args args(argc, argv, {"legs", "method", "steps", "seed", "out", "config"},
                         {"resume", "help", "config-keys"});
    if (args.has("help")) {
      std::cout << usage << "\n";
      return 0;
    }
    if (args.has("config-keys")) {
      std::cout << agsp::learner::configKeysMarkdown();
      return 0;
    }
    if (!args.has("out")) throw std::invalid_argument("--out DIR is required");
    const std::string out = args.str("out");
    const bool resume = args.has("resume");
    agsp::learner::TrainConfig cfg;
    // Precedence: defaults (or the run's saved config when resuming) < --config < flags.
    if (resume && std::ifstream(out + "/config.yaml").good()) cfg = agsp::learner::loadRunConfig(out);
    if (args.has("config")) agsp::learner::applyYamlFile(args.str("config"), &cfg);
    if (args.has("legs")) {  // "4,6": a mix of bodies, evaluated on the first
      const std::vector<int> legs = args.indices("legs", 65);
      cfg.legs = legs.front();
      cfg.train_legs = legs.size() > 1 ? legs : std::vector<int>{};
    }
    if (args.has("method")) cfg.method = args.str("method");
    if (args.has("steps")) cfg.steps = args.integer("steps", 1, 10000000000L);
    if (args.has("seed")) cfg.seed = static_cast<std::uint64_t>(args.integer("seed", 0, 1000000000000000L));
    agsp::learner::validate(cfg);
    agsp::learner::useSingleThread();
    agsp::learner::Trainer trainer(cfg, out, resume, &std::cout);
    trainer.run();
    std::cout << "[agsp_train] done: " << trainer.envSteps() << " env steps; run in " << out << "\n";
    return 0;
  } catch (const std::invalid_argument& e) {
    std::cerr << "agsp_train: error: " << e.what() << "\n" << usage << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "agsp_train: error: " << e.what() << "\n";
    return 1;
  }
}
