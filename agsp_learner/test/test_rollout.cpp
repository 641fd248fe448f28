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

#include "agsp_learner/rollout.h"
#include "agsp_learner/rollouts.h"
#include "agsp_predictor/token_feed.h"

// A prediction is made from the window ending at step t and scored against v_{t+1} - v_t:
// the window never contains the step it predicts.
TEST(TokenFeed, IsCausal) {
  agsp::sim::AntEnvConfig cfg;
  cfg.reset_noise = false;  // start facing +x at rest: heading frame == world frame at step 0
  agsp::sim::AntEnv env(cfg);
  const auto view = agsp::learner::makeModuleView(env.legs());
  agsp::predictor::TokenFeed feed(view, 5);
  EXPECT_EQ(feed.tokenDim(), 27 + 8);
  env.reset(1);
  feed.start(robotOf(env.state()));
  const int td = feed.tokenDim(), last = 4 * td;
  EXPECT_FLOAT_EQ(feed.window()[last + 0], 0.75f);                     // token: torso z first
  for (int i = 0; i < 4 * td; ++i) EXPECT_EQ(feed.window()[i], 0.0f);  // zero-padded history
  const float act[8] = {0.5f, -0.5f, 0.1f, 0.2f, 0.3f, 0.4f, -0.1f, -0.2f};
  std::vector<double> env_action(8);
  view.legActionsToEnv(act, env_action.data());
  const auto before = feed.window();
  env.step(env_action);
  const std::array<double, 3> v1 = env.state().linear_velocity;
  feed.advance(act, robotOf(env.state()));
  EXPECT_EQ(feed.lastWindow(), before);  // the training input ends at step t, not t+1
  for (int k = 0; k < 3; ++k) {
    EXPECT_FLOAT_EQ(feed.lastTargetWorld()[k], static_cast<float>(v1[k]));  // v0 = 0
    EXPECT_FLOAT_EQ(feed.lastTarget()[k], feed.lastTargetWorld()[k]);       // yaw 0 at step t
  }
  // The next token is step t+1's state in its heading frame (a rotation: norms are kept) ...
  EXPECT_NEAR(std::hypot(feed.window()[last + 5], feed.window()[last + 6]),
              std::hypot(v1[0], v1[1]), 1e-5);
  EXPECT_FLOAT_EQ(feed.window()[last + 7], static_cast<float>(v1[2]));
  EXPECT_FLOAT_EQ(feed.window()[last + 27], 0.5f);    // ... with the actions of step t
  EXPECT_FLOAT_EQ(feed.window()[3 * td + 27], 0.0f);  // the first token had no previous action
  const float h[3] = {1.0f, 0.0f, 0.5f};
  float w[3];
  feed.toWorld(h, w);
  EXPECT_NEAR(std::hypot(w[0], w[1]), 1.0, 1e-6);
  EXPECT_FLOAT_EQ(w[2], 0.5f);
}

// Tokens do not depend on which way the ant faces: yawing the whole state leaves them unchanged,
// also across yaw +-180 deg (where the extracted yaw wraps) and for the quaternion's other sign
// (q and -q are one orientation).
TEST(TokenFeed, TokensAreHeadingInvariant) {
  agsp::sim::AntEnvConfig cfg;
  agsp::sim::AntEnv env(cfg);
  const auto view = agsp::learner::makeModuleView(env.legs());
  const agsp::sim::AntState s0 = env.reset(4);
  agsp::predictor::TokenFeed a(view, 5);
  a.start(robotOf(s0));
  for (const double yaw : {1.1, 3.1405, -3.1405, M_PI, -M_PI + 1e-4}) {
    for (const double sign : {1.0, -1.0}) {
      agsp::sim::AntState s = s0;
      const double c = std::cos(yaw / 2), sn = std::sin(yaw / 2);
      const auto q = s0.quaternion;  // sign * q_z(yaw) (x) q
      s.quaternion = {sign * (c * q[0] - sn * q[3]), sign * (c * q[1] - sn * q[2]),
                      sign * (c * q[2] + sn * q[1]), sign * (c * q[3] + sn * q[0])};
      const auto v = s0.linear_velocity;
      s.linear_velocity = {std::cos(yaw) * v[0] - std::sin(yaw) * v[1],
                           std::sin(yaw) * v[0] + std::cos(yaw) * v[1], v[2]};
      agsp::predictor::TokenFeed b(view, 5);
      b.start(robotOf(s));
      for (std::size_t i = 0; i < a.window().size(); ++i)
        EXPECT_NEAR(a.window()[i], b.window()[i], 1e-5)
            << "yaw " << yaw << " sign " << sign << " element " << i;
    }
  }
}

// Pooled tokens: the same body block as the whole-body token, then the legs' 6 values averaged
// plain and times cos / sin of their mount angles: 29 values on 4, 6 and 8 legs.
TEST(TokenFeed, PooledTokensHaveOneSizeForEveryBody) {
  for (int legs : {4, 6, 8}) {
    agsp::sim::AntEnvConfig cfg;
    cfg.model.legs = legs;
    agsp::sim::AntEnv env(cfg);
    const auto view = agsp::learner::makeModuleView(env.legs());
    agsp::predictor::TokenFeed body(view, 2), pooled(view, 2, true);
    EXPECT_EQ(pooled.tokenDim(), 29) << legs;
    EXPECT_EQ(agsp::predictor::TokenFeed::tokenDimFor(legs, true), 29);
    EXPECT_TRUE(pooled.pooled());
    const agsp::sim::AntState s0 = env.reset(3);
    body.start(robotOf(s0));
    pooled.start(robotOf(s0));
    std::vector<float> act(2 * legs);
    for (int k = 0; k < 2 * legs; ++k) act[k] = 0.1f * static_cast<float>(k % 7) - 0.3f;
    std::vector<double> env_action(2 * legs);
    view.legActionsToEnv(act.data(), env_action.data());
    env.step(env_action);
    body.advance(act.data(), robotOf(env.state()));
    pooled.advance(act.data(), robotOf(env.state()));
    const float* b = body.window().data() + body.tokenDim();  // the newest tokens
    const float* p = pooled.window().data() + pooled.tokenDim();
    for (int k = 0; k < 11; ++k) EXPECT_FLOAT_EQ(p[k], b[k]) << legs << " body " << k;
    for (int k = 0; k < 6; ++k) {
      double mean = 0, cm = 0, sm = 0;
      for (int l = 0; l < legs; ++l) {
        const double f = k < 4 ? b[11 + 4 * l + k] : act[2 * l + k - 4];
        const double th = env.legs()[l].angle_deg * M_PI / 180.0;
        mean += f / legs;
        cm += std::cos(th) * f / legs;
        sm += std::sin(th) * f / legs;
      }
      EXPECT_NEAR(p[11 + k], mean, 1e-5) << legs << " " << k;
      EXPECT_NEAR(p[17 + k], cm, 1e-5) << legs << " " << k;
      EXPECT_NEAR(p[23 + k], sm, 1e-5) << legs << " " << k;
    }
    // The same targets: pooling changes the input, not what is predicted.
    for (int k = 0; k < 3; ++k) EXPECT_EQ(pooled.lastTarget()[k], body.lastTarget()[k]);
  }
}

namespace {

// A deterministic "policy" for rollouts: a fixed function of the observation.
void wave(const float* obs, int rows, int obs_dim, float* out) {
  for (int r = 0; r < rows; ++r) {
    out[2 * r] = std::tanh(obs[r * obs_dim + 11] + 0.3f);
    out[2 * r + 1] = std::tanh(0.5f - obs[r * obs_dim + 12]);
  }
}

}  // namespace

// The rollout loop: after reset and after every step the observation is the agent's view of
// the env's state with the current prediction in the dV slots, the window's finished pair is
// the window before the step, and the prediction a step's actions saw is stepPrediction().
TEST(Rollout, ObservesPredictsAndFeedsTheWindowInOrder) {
  agsp::sim::AntEnvConfig cfg;
  cfg.max_steps = 30;
  // The "last" predictor: its prediction is the newest finished pair's dV, so the dV slots
  // change every step and show which pair the rollout fed.
  agsp::predictor::PredictorConfig pc;
  pc.kind = "last";
  const auto last = agsp::predictor::makePredictor(pc, agsp::predictor::TokenFeed::tokenDimFor(4));
  agsp::learner::Rollout r(cfg, agsp::learner::AgentKind::kModules, last.get(), 5);
  agsp::learner::AgentInterface agent(r.env().legs(), agsp::learner::AgentKind::kModules);
  std::vector<float> expected(r.observation().size()), act(8);
  r.reset(3);
  ASSERT_NE(r.prediction(), nullptr);
  agent.observe(r.env().state(), r.prediction(), expected.data());
  EXPECT_EQ(r.observation(), expected);
  int steps = 0;
  while (!r.done()) {
    wave(r.observation().data(), 4, agent.obsDim(), act.data());
    const auto window_before = r.feed()->window();
    const double before[3] = {r.prediction()[0], r.prediction()[1], r.prediction()[2]};
    r.step(act.data());
    ++steps;
    for (int k = 0; k < 3; ++k) EXPECT_EQ(r.stepPrediction()[k], static_cast<float>(before[k]));
    EXPECT_EQ(r.feed()->lastWindow(), window_before);
    agent.observe(r.env().state(), r.prediction(), expected.data());
    EXPECT_EQ(r.observation(), expected) << "step " << steps;
    // The module's dV slots (the last 3 values of each row) hold the world-frame prediction.
    EXPECT_FLOAT_EQ(r.observation()[agent.obsDim() - 3], static_cast<float>(r.prediction()[0]));
  }
  EXPECT_EQ(steps, 30);
  // Without a predictor there is no window and the slots are zeros.
  agsp::learner::Rollout plain(cfg, agsp::learner::AgentKind::kModules, nullptr, 5);
  plain.reset(3);
  EXPECT_EQ(plain.feed(), nullptr);
  EXPECT_EQ(plain.prediction(), nullptr);
  EXPECT_EQ(plain.observation()[agent.obsDim() - 1], 0.0f);
}

// The evaluator runs the same loop: its episodes are the rollout's, step for step.
TEST(Rollout, TheEvaluatorRunsTheSameEpisodes) {
  agsp::sim::AntEnvConfig cfg;
  cfg.max_steps = 40;
  agsp::learner::Rollout r(cfg, agsp::learner::AgentKind::kModules, nullptr, 5);
  const int obs_dim = r.agent().obsDim();
  std::vector<float> act(8);
  double ret = 0;
  r.reset(11);
  while (!r.done()) {
    wave(r.observation().data(), 4, obs_dim, act.data());
    ret += r.step(act.data()).reward;
  }
  const auto e = agsp::learner::evaluate(
      cfg, agsp::learner::AgentKind::kModules,
      [obs_dim](const float* o, int rows, float* out) { wave(o, rows, obs_dim, out); }, 1, 11);
  EXPECT_EQ(e.mean_return, ret);
  EXPECT_EQ(e.mean_length, 40.0);
  EXPECT_EQ(e.low_return + e.below_range + e.above_range + e.non_finite, 1);  // a failure
  EXPECT_EQ(e.low_return, 1);  // it ran to its end below the success threshold
}

// Failed legs (agsp_eval --disable-leg): from the given step on the env applies no torque to
// them whatever the policy commands; each episode starts intact. With every action at 1 the
// gym control cost per step is 0.5 per actuator that acts.
TEST(Rollout, TheEvaluatorFailsTheGivenLegsFromTheGivenStep) {
  agsp::sim::AntEnvConfig cfg;
  cfg.max_steps = 20;
  cfg.healthy_z_max = 100;  // full torque may bound: keep every episode 20 steps long
  const auto full = [](const float*, int rows, float* out) { std::fill_n(out, 2 * rows, 1.0f); };
  const auto kind = agsp::learner::AgentKind::kModules;
  const auto intact = agsp::learner::evaluate(cfg, kind, full, 2, 7);
  agsp::learner::LegFailure f;
  f.legs = {1, 3};
  f.at_step = 5;
  agsp::learner::EvalOptions o;
  o.failure = f;
  const auto failed = agsp::learner::evaluate(cfg, kind, full, 2, 7, o);
  ASSERT_EQ(intact.mean_length, 20.0);
  ASSERT_EQ(failed.mean_length, 20.0);
  EXPECT_DOUBLE_EQ(intact.mean_ctrl, 20 * 0.5 * 8);
  EXPECT_DOUBLE_EQ(failed.mean_ctrl, 5 * 0.5 * 8 + 15 * 0.5 * 4);  // both episodes alike
  o.failure.fault = agsp::sim::LegFault::kLocked;
  EXPECT_THROW(agsp::learner::evaluate(cfg, kind, full, 1, 7, o),
               std::logic_error);  // the model has no locks
  cfg.model.lockable_joints = true;
  const auto locked = agsp::learner::evaluate(cfg, kind, full, 2, 7, o);
  EXPECT_DOUBLE_EQ(locked.mean_ctrl, failed.mean_ctrl);
  EXPECT_NE(locked.mean_return, failed.mean_return);  // held joints move the body otherwise
}

// collectPairs records every step's pair through the same loop: the windows are the token
// feed's, the world-frame targets are the heading-frame ones rotated by the recorded yaw, and a
// run predictor's predictions are recorded beside them.
TEST(Rollouts, PairsAreTheRolloutsWindowsAndTargets) {
  TrainConfig c = small();
  c.steps = 400;
  const std::string d = freshDir("rollouts_pairs");
  Trainer(c, d, false, nullptr).run();
  agsp::leg_controller::PolicyRuntime policy(d);
  agsp::learner::PairRollout pr;
  pr.env.max_steps = 25;
  pr.episodes = 3;
  pr.seed = 7;
  pr.noise = 0.1;
  const auto pairs = agsp::learner::collectPairs(policy, pr, nullptr);
  EXPECT_EQ(pairs.legs, 4);
  EXPECT_EQ(pairs.seq_len, 5);
  EXPECT_EQ(pairs.token_dim, agsp::predictor::TokenFeed::tokenDimFor(4));
  EXPECT_EQ(pairs.episode_start.size(), 3u);
  EXPECT_EQ(pairs.rows(), pairs.env_steps);  // no step diverged
  EXPECT_LE(pairs.rows(), 75);
  EXPECT_NO_THROW(pairs.check("pairs"));
  EXPECT_TRUE(pairs.run_pred.empty());
  for (int i = 0; i < pairs.rows(); ++i) {
    float w[3];
    pairs.toWorld(i, &pairs.targets[3 * i], w);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(w[k], pairs.world[3 * i + k], 1e-5) << i;
  }
  // The same seed draws the same rollouts; the first window of an episode is zero-padded.
  const auto again = agsp::learner::collectPairs(policy, pr, nullptr);
  EXPECT_EQ(again.windows, pairs.windows);
  for (int k = 0; k < 4 * pairs.token_dim; ++k) EXPECT_EQ(pairs.windows[k], 0.0f);
  // With a (naive) run predictor its predictions are recorded, one per pair.
  agsp::predictor::PredictorConfig pc;
  pc.kind = "last";
  const auto last = agsp::predictor::makePredictor(pc, pairs.token_dim);
  const auto with_run = agsp::learner::collectPairs(policy, pr, last.get());
  EXPECT_EQ(with_run.run_pred.size(), with_run.targets.size());
  pr.episodes = 0;
  EXPECT_THROW(agsp::learner::collectPairs(policy, pr, nullptr), std::invalid_argument);
}
