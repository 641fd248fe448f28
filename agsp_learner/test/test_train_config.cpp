#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "agsp_learner/replay_buffer.h"
#include "agsp_learner/td3.h"
#include "agsp_learner/trainer.h"
#include "agsp_leg_controller/file_checksum.h"
#include "agsp_leg_controller/policy_runtime.h"
#include "agsp_msgs/cli_args.h"
#include "agsp_sim/ant_env.h"
#include "test_util.h"

using agsp::learner::Td3;
using namespace agsp_test;

TEST(TrainConfig, YamlOverridesAndErrorsNameTheKey) {
  const std::string f = testing::TempDir() + "agsp_cfg.yaml";
  std::ofstream(f) << "batch: 64\nhidden: [128, 64]\nactor_lr: 3.0e-4\n";
  TrainConfig c;
  agsp::learner::applyYamlFile(f, &c);
  EXPECT_EQ(c.batch, 64);
  EXPECT_EQ(c.hidden, (std::vector<int>{128, 64}));
  EXPECT_DOUBLE_EQ(c.actor_lr, 3e-4);
  std::ofstream(f) << "bacth: 64\n";
  try {
    agsp::learner::applyYamlFile(f, &c);
    FAIL() << "unknown key accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bacth"), std::string::npos);
  }
  std::ofstream(f) << "batch: many\n";
  EXPECT_THROW(agsp::learner::applyYamlFile(f, &c), std::invalid_argument);
  // Integers are decimal (yaml-cpp alone reads 0300000 as octal 98304), keys appear once.
  for (const char* text :
       {"steps: 0300000\n", "steps: 0x10\n", "steps: 3.0e5\n", "batch: 64\nbatch: 32\n"}) {
    std::ofstream(f) << text;
    try {
      agsp::learner::applyYamlFile(f, &c);
      FAIL() << "accepted: " << text;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(std::string(text).substr(0, 5)), std::string::npos)
          << e.what();
    }
  }
  std::ofstream(f) << "steps: 300000\n";
  agsp::learner::applyYamlFile(f, &c);
  EXPECT_EQ(c.steps, 300000);
  c = TrainConfig();
  c.legs = 5;
  EXPECT_THROW(agsp::learner::validate(c), std::invalid_argument);
  c = TrainConfig();
  std::ofstream(f) << "agsp_ema: 0.995\npredictor_async: true\n";
  agsp::learner::applyYamlFile(f, &c);
  EXPECT_DOUBLE_EQ(c.agsp_ema, 0.995);
  EXPECT_TRUE(c.predictor_async);
  c.agsp_ema = 1.0;
  try {
    agsp::learner::validate(c);
    FAIL() << "agsp_ema 1 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("agsp_ema"), std::string::npos);
  }
  c.agsp_ema = 0.0;
  c.agsp_objective = "huber";
  try {
    agsp::learner::validate(c);
    FAIL() << "unknown agsp_objective accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("agsp_objective"), std::string::npos);
  }
  // The resolved YAML reads back to the same config.
  TrainConfig d = small();
  d.agsp_objective = "rl";
  d.agsp_ema = 0.99;
  std::ofstream(f) << agsp::learner::toYaml(d);
  TrainConfig e;
  agsp::learner::applyYamlFile(f, &e);
  EXPECT_EQ(agsp::learner::toYaml(e), agsp::learner::toYaml(d));
}

// The product's recipe is the default: the joint module critic.
TEST(TrainConfig, TheDefaultIsTheJointModuleCritic) {
  EXPECT_EQ(TrainConfig().critic, "joint");
  EXPECT_NO_THROW(agsp::learner::validate(TrainConfig()));
}

// Keys of features that left the suite: old run directories write them at their "off" value,
// which still loads; any other value is refused by the key's name.
TEST(TrainConfig, RemovedFeaturesAreRefusedByName) {
  const std::string f = testing::TempDir() + "agsp_cfg_removed.yaml";
  std::ofstream(f) << "mirror: false\nagsp_loss: mse\nagsp_foot_force: false\n"
                      "agsp_provisional_action: false\nagsp_provisional_passes: 1\n"
                      "agsp_autograd: false\nactor_preact_l2: 0\ntrain_healthy_z_max: 1.0\n"
                      "critic_layer_norm: false\nceiling_cost: 0\nceiling_cost_target: 0\n"
                      "ceiling_cost_lr: 0.001\n";
  TrainConfig c;
  EXPECT_NO_THROW(agsp::learner::applyYamlFile(f, &c));
  for (const char* text :
       {"mirror: true\n", "agsp_loss: normalized\n", "agsp_foot_force: true\n",
        "agsp_provisional_action: true\n", "agsp_provisional_passes: 2\n", "agsp_autograd: true\n",
        "actor_preact_l2: 0.01\n", "train_healthy_z_max: 0.9\n", "critic_layer_norm: true\n",
        "ceiling_cost_target: 0.001\n"}) {
    std::ofstream(f) << text;
    try {
      agsp::learner::applyYamlFile(f, &c);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const std::invalid_argument& e) {
      const std::string key = std::string(text).substr(0, std::string(text).find(':'));
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("left the suite"), std::string::npos) << e.what();
    }
  }
}

// Every numeric key is finite and in its documented range before anything is allocated, and the
// error names the key: the values that used to die in the allocator or pass silently.
TEST(TrainConfig, AbsurdValuesAreRefusedBeforeAllocation) {
  const std::string f = testing::TempDir() + "agsp_cfg_absurd.yaml";
  for (const auto& [text, key] : std::vector<std::pair<std::string, std::string>>{
           {"actor_lr: .inf\n", "actor_lr"},
           {"critic_lr: .nan\n", "critic_lr"},
           {"exploration_noise: -1\n", "exploration_noise"},
           {"success_threshold: .nan\n", "success_threshold"},
           {"batch: 100000000\n", "batch"},
           {"hidden: [100000, 100000]\n", "hidden"},
           {"legs: 1000\n", "legs"},
           {"replay_capacity: 1000000000000\n", "replay_capacity"},
           {"steps: 99999999999999999999\n", "steps"},
           {"legs: 4294967300\n", "legs"},
           {"gamma: 0\n", "gamma"},
           {"module_view: ring\n", "module_view"},
           {"module_view: local\nmodule_neighbours: 2\n", "module_neighbours"},
           {"module_view: local\nmethod: centralized\n", "module_view"}}) {
    std::ofstream(f) << text;
    TrainConfig c;
    try {
      agsp::learner::applyYamlFile(f, &c);
      agsp::learner::validate(c);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("'" + key + "'"), std::string::npos)
          << text << ": " << e.what();
    }
  }
  // The largest replay that fits the allowed memory is accepted, one that does not is refused.
  TrainConfig c;
  c.legs = 8;
  c.replay_capacity = 8000000;
  EXPECT_NO_THROW(agsp::learner::validate(c));
  c.legs = 64;
  c.replay_capacity = 100000000;
  EXPECT_THROW(agsp::learner::validate(c), std::invalid_argument);
}

// One table drives the docs: every key config.yaml holds is in agsp_train --config-keys with
// its default, and a differing key is named.
TEST(TrainConfig, TheKeyTableDocumentsEveryKeyAndNamesDifferences) {
  const std::string doc = agsp::learner::configKeysMarkdown();
  const YAML::Node yaml = YAML::Load(agsp::learner::toYaml(TrainConfig()));
  int keys = 0;
  for (const auto& kv : yaml) {
    ++keys;
    EXPECT_NE(doc.find("| `" + kv.first.as<std::string>() + "` |"), std::string::npos)
        << kv.first.as<std::string>();
  }
  EXPECT_GT(keys, 30);
  EXPECT_NE(doc.find("| `critic` | `joint` |"), std::string::npos) << doc;
  TrainConfig a, b;
  b.batch = 16;
  b.agsp_heads = 4;
  const auto d = agsp::learner::differingKeys(a, b);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0], "batch (200 vs 16)");
  EXPECT_EQ(d[1], "agsp_heads (8 vs 4)");
}

// The tools' number options: the whole value must parse, finite, at least the minimum.
TEST(CliArgs, IndexListsAreDistinctAndInRange) {
  const char* argv[] = {"tool", "--a", "3",   "--b", "1,5,0", "--c", "1,1", "--d", "8",
                        "--e",  "2,",  "--f", "x",   "--g",   "-1",  "--h", "1.5"};
  const agsp::cli::Args a(17, const_cast<char**>(argv), {"a", "b", "c", "d", "e", "f", "g", "h"},
                          {});
  EXPECT_EQ(a.indices("a", 8), std::vector<int>({3}));
  EXPECT_EQ(a.indices("b", 8), std::vector<int>({1, 5, 0}));
  for (const char* k : {"c", "d", "e", "f", "g", "h"}) {
    try {
      a.indices(k, 8);
      ADD_FAILURE() << k << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("--") + k +
                                           " expects distinct integers in [0, 8)"),
                std::string::npos)
          << e.what();
    }
  }
}

TEST(CliArgs, NumbersAreCheckedWhole) {
  const char* argv[] = {"tool", "--lr", "3e-4", "--noise", "0.1x",  "--ema", "-0.5",
                        "--n",  "12",   "--m",  "1.5",     "--big", "1e999"};
  const agsp::cli::Args a(13, const_cast<char**>(argv), {"lr", "noise", "ema", "n", "m", "big"},
                          {});
  EXPECT_DOUBLE_EQ(a.real("lr", 0), 3e-4);
  EXPECT_EQ(a.integer("n", 0), 12);
  const auto refused = [&](const std::function<void()>& f, const std::string& why) {
    try {
      f();
      ADD_FAILURE() << "accepted: " << why;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
  };
  refused([&] { a.real("noise", 0); }, "--noise expects a number >= 0, got '0.1x'");
  refused([&] { a.real("ema", 0); }, "--ema expects a number >= 0");
  refused([&] { a.real("big", 0); }, "--big expects a number");
  refused([&] { a.integer("m", 0); }, "--m expects an integer >= 0");
  refused([&] { a.integer("m", 0); }, "got '1.5'");
  refused([&] { a.integer("n", 13); }, "--n expects an integer >= 13");
  // Out of range is refused, never wrapped (4294967300 used to become 4 legs).
  const char* big[] = {"tool", "--legs", "4294967300", "--steps", "9999999999"};
  const agsp::cli::Args b(5, const_cast<char**>(big), {"legs", "steps"}, {});
  refused([&] { b.integer("legs", 4); }, "--legs expects an integer >= 4 and <= 2147483647");
  EXPECT_EQ(b.integer("steps", 1, 10000000000L), 9999999999L);
}

// The README's configuration table is the key table's own output (agsp_train --config-keys):
// a key added, removed or changed without the documentation fails here.
TEST(TrainConfig, TheReadmeTableIsTheKeyTables) {
  std::ifstream in(std::string(AGSP_REPO_DIR) + "/README.md");
  ASSERT_TRUE(in.good());
  std::string readme((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string a = "<!-- CONFIG-KEYS", b = "<!-- /CONFIG-KEYS -->";
  ASSERT_NE(readme.find(a), std::string::npos);
  ASSERT_NE(readme.find(b), std::string::npos);
  const auto start = readme.find('\n', readme.find(a)) + 1;
  EXPECT_EQ(readme.substr(start, readme.find(b) - start), agsp::learner::configKeysMarkdown())
      << "update README.md with: agsp_train --config-keys";
}
