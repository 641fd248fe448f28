#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "agsp_learner/evaluator.h"
#include "agsp_learner/replay_buffer.h"
#include "agsp_learner/td3.h"
#include "agsp_learner/trainer.h"
#include "agsp_leg_controller/file_checksum.h"
#include "agsp_leg_controller/policy_runtime.h"
#include "agsp_sim/ant_env.h"
#include "test_util.h"

using agsp::learner::Td3;
using namespace agsp_test;

// Smoke test: a short seeded ant4 training must clearly beat the random policy, and the exported
// policy must run in the controller's runtime with the learner's own actions.
TEST(Trainer, Ant4SmokeTrainingBeatsRandomPolicy) {
  TrainConfig c;
  c.legs = 4;
  c.steps = 8000;
  c.warmup_steps = 1000;
  c.hidden = {64, 64};
  c.batch = 100;
  c.max_episode_steps = 200;
  c.eval_interval = 8000;
  c.eval_episodes = 3;
  c.checkpoint_interval = 8000;
  c.replay_capacity = 40000;
  c.seed = 0;
  const std::string d = freshDir("smoke");
  Trainer t(c, d, false, nullptr);
  t.run();

  agsp::sim::AntEnvConfig env;
  env.max_steps = c.max_episode_steps;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<float> u(-1, 1);
  const auto random = agsp::learner::evaluate(
      env, agsp::learner::AgentKind::kModules,
      [&](const float*, int rows, float* out) {
        for (int i = 0; i < 2 * rows; ++i) out[i] = u(rng);
      },
      5, 123);
  agsp::leg_controller::PolicyRuntime policy(d);
  EXPECT_EQ(policy.info().legs, 4);
  EXPECT_EQ(policy.info().obs_dim, 30);
  EXPECT_EQ(policy.info().method, "baseline");
  const auto trained = agsp::learner::evaluate(
      env, agsp::learner::AgentKind::kModules, [&](const float* o, int rows, float* out) { policy.act(o, rows, out); },
      5, 123);
  EXPECT_GT(trained.mean_return, random.mean_return + 100.0)
      << "trained " << trained.mean_return << " vs random " << random.mean_return;

  std::vector<float> obs(4 * 30);
  for (std::size_t i = 0; i < obs.size(); ++i) obs[i] = std::sin(0.37f * i);
  std::vector<float> a(8), b(8);
  t.td3().act(obs.data(), 4, a.data());
  policy.act(obs.data(), 4, b.data());
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(a[i], b[i], 1e-6);
  obs[3] = std::nanf("");
  EXPECT_THROW(policy.act(obs.data(), 4, b.data()), std::invalid_argument);

  EXPECT_TRUE(fs::exists(d + "/config.yaml"));
  EXPECT_GT(lines(d + "/metrics.csv").size(), 10u);
  EXPECT_EQ(lines(d + "/eval.csv").size(), 2u);
}

// Training on a mix of bodies: episodes draw their leg count, one pooled buffer keeps every
// step with its own legs, one actor acts on both, and evaluations and the export use `legs`.
TEST(Trainer, AMixOfBodiesPoolsStepsOfEveryLegCount) {
  TrainConfig c = small();
  c.module_view = "local";
  c.train_legs = {4, 6};
  c.steps = 1500;
  c.replay_capacity = 20000;  // every row of the run
  const std::string dir = freshDir("mixed_bodies");
  Trainer t(c, dir, false, nullptr);
  t.run();
  const auto& b = t.replay();
  std::int64_t rows4 = 0, rows6 = 0;
  for (std::int64_t i = 0; i < b.size(); ++i) {
    ASSERT_TRUE(b.stepLegs(i) == 4 || b.stepLegs(i) == 6) << i;
    (b.stepLegs(i) == 4 ? rows4 : rows6) += 1;
  }
  EXPECT_EQ(rows4 / 4 + rows6 / 6, 1500);  // one step of either body per env step
  EXPECT_GT(rows4, 0);
  EXPECT_GT(rows6, 0);
  const YAML::Node policy = YAML::LoadFile(dir + "/policy.json");
  EXPECT_EQ(policy["legs"].as<int>(), 4);
  EXPECT_EQ(policy["trained_legs"].as<std::vector<int>>(), (std::vector<int>{4, 6}));
  EXPECT_EQ(policy["leg_angles_deg"].size(), 4u);  // the home body's geometry
  // Refused by name: a mix needs the local view, and for agsp pooled tokens.
  for (const auto& [key, value] :
       {std::pair<std::string, std::string>{"module_view", "full"}, {"method", "agsp"}}) {
    TrainConfig bad = c;
    if (key == "module_view") bad.module_view = value;
    if (key == "method") bad.method = value;
    try {
      agsp::learner::validate(bad);
      ADD_FAILURE() << key;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("train_legs"), std::string::npos) << e.what();
    }
  }
  TrainConfig missing = c;
  missing.train_legs = {6, 8};  // legs (4) not among them
  EXPECT_THROW(agsp::learner::validate(missing), std::invalid_argument);
  missing.train_legs = {4, 5};
  EXPECT_THROW(agsp::learner::validate(missing), std::invalid_argument);
}

// AGSP on a mix of bodies with pooled tokens: one predictor reads every body's windows (29
// values per token), its export says so, and the policy with its predictor runs on 8 legs.
TEST(Trainer, PooledTokensLetOnePredictorServeAMixOfBodies) {
  TrainConfig c = small();
  c.method = "agsp";
  c.module_view = "local";
  c.agsp_tokens = "pooled";
  c.train_legs = {4, 6};
  c.steps = 1000;
  const std::string dir = freshDir("mixed_agsp_pooled");
  Trainer t(c, dir, false, nullptr);
  t.run();
  ASSERT_NE(t.predictor(), nullptr);
  EXPECT_EQ(t.predictor()->tokenDim(), 29);
  EXPECT_EQ(t.predictor()->tokens(), "pooled");
  const YAML::Node policy = YAML::LoadFile(dir + "/policy.json");
  EXPECT_EQ(policy["predictor"]["tokens"].as<std::string>(), "pooled");
  EXPECT_EQ(policy["predictor"]["token_dim"].as<int>(), 29);
  const auto setup = agsp::learner::evalSetup(dir, 8);
  const auto predictor = agsp::learner::loadRunPredictor(dir, *setup.config);
  EXPECT_EQ(predictor->tokens(), "pooled");
  agsp::leg_controller::PolicyRuntime actor(dir);
  agsp::sim::AntEnvConfig env = setup.env;
  env.max_steps = 20;
  agsp::learner::EvalOptions o;
  o.predictor = predictor.get();
  o.neighbours = 1;
  const auto r = agsp::learner::evaluate(
      env, agsp::learner::AgentKind::kModules,
      [&](const float* obs, int rows, float* out) { actor.act(obs, rows, out); }, 1, 3, o);
  EXPECT_GT(r.mean_length, 0.0);
  // A run whose config says body tokens does not load a pooled export.
  TrainConfig body = *setup.config;
  body.agsp_tokens = "body";
  body.train_legs = {};
  try {
    agsp::learner::loadRunPredictor(dir, body);
    ADD_FAILURE() << "a pooled export loaded for agsp_tokens body";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("agsp_tokens"), std::string::npos) << e.what();
  }
}
