#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "agsp_learner/env_adapter.h"
#include "agsp_learner/predictor_feed.h"

using agsp::leg_controller::ModuleView;
using agsp::sim::ObservationLayout;

// The sim reports the layout (agsp_env --info); the module view builds it: they must agree.
TEST(EnvAdapter, SimLayoutMatchesModuleView) {
  for (int legs : {4, 6, 8, 12}) {
    agsp::sim::AntEnvConfig cfg;
    cfg.model.legs = legs;
    agsp::sim::AntEnv env(cfg);
    const ModuleView view = agsp::learner::makeModuleView(env.legs());
    EXPECT_EQ(view.obsDim(), ObservationLayout::moduleObsDim(legs));
    EXPECT_EQ(view.centralizedObsDim(), ObservationLayout::centralizedObsDim(legs));
    EXPECT_EQ(view.envActionDim(), env.actionDim());
    EXPECT_EQ(ModuleView::kBodyDim, ObservationLayout::kBodyDim);
    EXPECT_EQ(ModuleView::kPredictionDim, ObservationLayout::kPredictionDim);
  }
}

// Observations built from the env state carry the env's joint values with the knee sign applied.
TEST(EnvAdapter, ObservationCarriesEnvState) {
  agsp::sim::AntEnvConfig cfg;
  cfg.model.legs = 4;
  agsp::sim::AntEnv env(cfg);
  const auto& s = env.reset(3);
  const ModuleView view = agsp::learner::makeModuleView(env.legs());
  agsp::leg_controller::RobotState rs;
  agsp::learner::toRobotState(s, &rs);
  std::vector<float> obs(view.obsDim());
  view.legObservation(rs, 2, nullptr, obs.data());
  EXPECT_FLOAT_EQ(obs[0], static_cast<float>(s.position[2]));
  EXPECT_FLOAT_EQ(obs[11], static_cast<float>(s.hip_angle[2]));
  EXPECT_FLOAT_EQ(obs[12], static_cast<float>(env.legs()[2].knee_sign * s.knee_angle[2]));
  EXPECT_FLOAT_EQ(obs[15], static_cast<float>(s.hip_angle[3]));  // next leg clockwise
}

namespace {

// The MuJoCo state (qpos, qvel: free joint, then hip_i, knee_i per leg) of the mirror image
// (y -> -y) of s: leg i's values go to its mirror leg, hips change sign, knees keep theirs.
void mirroredState(const agsp::sim::AntState& s, const agsp::learner::TokenMirror& mirror,
                   std::vector<double>* qpos, std::vector<double>* qvel) {
  const int n = static_cast<int>(s.hip_angle.size());
  const auto& p = s.position;
  const auto& q = s.quaternion;
  const auto& v = s.linear_velocity;
  const auto& w = s.angular_velocity;
  *qpos = {p[0], -p[1], p[2], q[0], -q[1], q[2], -q[3]};
  *qvel = {v[0], -v[1], v[2], -w[0], w[1], -w[2]};
  qpos->resize(7 + 2 * n);
  qvel->resize(6 + 2 * n);
  for (int i = 0; i < n; ++i) {
    const int j = mirror.mirrorLeg(i);
    (*qpos)[7 + 2 * j] = -s.hip_angle[i];
    (*qpos)[8 + 2 * j] = s.knee_angle[i];
    (*qvel)[6 + 2 * j] = -s.hip_velocity[i];
    (*qvel)[7 + 2 * j] = s.knee_velocity[i];
  }
}

// Leg actions (N x 2, normalized) of the mirror image: hips change sign.
std::vector<float> mirroredActions(const std::vector<float>& a,
                                   const agsp::learner::TokenMirror& mirror) {
  std::vector<float> m(a.size());
  for (std::size_t i = 0; i < a.size() / 2; ++i) {
    const int j = mirror.mirrorLeg(static_cast<int>(i));
    m[2 * j] = -a[2 * i];
    m[2 * j + 1] = a[2 * i + 1];
  }
  return m;
}

}  // namespace

// The mirror is physics, not a guess: the simulator started from the mirrored state and driven
// by the mirrored actions makes the mirrored (window, dV) pairs, every token block included.
TEST(TokenMirror, TheMirroredStateAndActionsMakeTheMirroredPairs) {
  for (int legs : {4, 8}) {
    agsp::sim::AntEnvConfig cfg;
    cfg.model.legs = legs;
    agsp::sim::AntEnv a(cfg), b(cfg);
    const ModuleView view = agsp::learner::makeModuleView(a.legs());
    const agsp::learner::TokenMirror mirror(view, true, true);
    a.reset(21);
    std::vector<double> qpos, qvel;
    mirroredState(a.state(), mirror, &qpos, &qvel);
    b.resetTo(qpos, qvel);
    agsp::learner::PredictorFeed fa(view, 5, true, true), fb(view, 5, true, true);
    ASSERT_EQ(mirror.tokenDim(), fa.tokenDim());
    fa.start(a.state());
    fb.start(b.state());
    std::mt19937_64 rng(legs);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    std::vector<float> act(view.envActionDim()), prov(act.size()), mine(fa.tokenDim());
    std::vector<double> env_a(act.size()), env_b(act.size());
    float largest_change = 0.0f;
    for (int k = 0; k < 12; ++k) {
      for (auto* v : {&act, &prov})
        for (float& x : *v) x = u(rng);
      fa.setProvisional(prov.data());
      fb.setProvisional(mirroredActions(prov, mirror).data());
      const auto act_b = mirroredActions(act, mirror);
      view.legActionsToEnv(act.data(), env_a.data());
      view.legActionsToEnv(act_b.data(), env_b.data());
      a.step(env_a);
      b.step(env_b);
      fa.advance(act.data(), a.state());
      fb.advance(act_b.data(), b.state());
      // TokenMirror::state is the simulated mirror image too.
      agsp::sim::AntState image;
      mirror.state(a.state(), &image);
      for (int c = 0; c < 3; ++c) {
        ASSERT_NEAR(image.position[c], b.state().position[c], 1e-4) << k;
        ASSERT_NEAR(image.linear_velocity[c], b.state().linear_velocity[c], 1e-3) << k;
        ASSERT_NEAR(image.angular_velocity[c], b.state().angular_velocity[c], 1e-3) << k;
      }
      for (int i = 0; i < legs; ++i) {
        ASSERT_NEAR(image.hip_angle[i], b.state().hip_angle[i], 1e-4) << k;
        ASSERT_NEAR(image.knee_velocity[i], b.state().knee_velocity[i], 1e-3) << k;
      }
      std::vector<float> back(act.size());
      mirror.legActions(act.data(), back.data());
      ASSERT_EQ(back, act_b);
      const int d = fa.tokenDim();
      const auto& wa = fa.lastWindow();
      const auto& wb = fb.lastWindow();
      for (int t = 0; t < 5; ++t) {
        mirror.token(wa.data() + t * d, mine.data());
        for (int i = 0; i < d; ++i)
          ASSERT_NEAR(mine[i], wb[t * d + i], 2e-4 * (1.0f + std::abs(wb[t * d + i])))
              << legs << " legs, step " << k << ", token " << t << ", value " << i;
      }
      float dv[3];
      agsp::learner::TokenMirror::target(fa.lastTarget(), dv);
      for (int c = 0; c < 3; ++c) {
        ASSERT_NEAR(dv[c], fb.lastTarget()[c], 2e-4) << legs << " legs, step " << k;
        largest_change = std::max(largest_change, std::abs(dv[c]));
      }
      if (a.done() || b.done()) break;
    }
    EXPECT_GT(largest_change, 0.05f);  // the body moved: the comparison was not of zeros
  }
}

TEST(TokenMirror, PairsLegsAtOppositeAnglesAndIsItsOwnInverse) {
  for (int legs : {4, 6, 8}) {
    agsp::sim::AntEnvConfig cfg;
    cfg.model.legs = legs;
    agsp::sim::AntEnv env(cfg);
    const ModuleView view = agsp::learner::makeModuleView(env.legs());
    const agsp::learner::TokenMirror mirror(view, false, false);
    for (int i = 0; i < legs; ++i) {
      const int j = mirror.mirrorLeg(i);
      EXPECT_NEAR(std::remainder(env.legs()[i].angle_deg + env.legs()[j].angle_deg, 360.0), 0.0,
                  1e-9);
      EXPECT_EQ(mirror.mirrorLeg(j), i);
    }
    std::vector<float> t(mirror.tokenDim()), once(t.size()), twice(t.size());
    for (std::size_t i = 0; i < t.size(); ++i) t[i] = 0.25f * static_cast<float>(i) - 3.0f;
    mirror.token(t.data(), once.data());
    mirror.token(once.data(), twice.data());
    EXPECT_EQ(twice, t);
    EXPECT_NE(once, t);
  }
  // gym's ant: front-left <-> (+x, -y) leg, (-x, +y) <-> (-x, -y)
  agsp::sim::AntEnvConfig four;
  four.model.legs = 4;
  const ModuleView view4 = agsp::learner::makeModuleView(agsp::sim::AntEnv(four).legs());
  const agsp::learner::TokenMirror m4(view4, false, false);
  EXPECT_EQ(m4.mirrorLeg(0), 1);
  EXPECT_EQ(m4.mirrorLeg(2), 3);
}

TEST(TokenMirror, AppendsTheMirroredRowsAfterTheOriginalOnes) {
  agsp::sim::AntEnvConfig cfg;
  cfg.model.legs = 4;
  const ModuleView view = agsp::learner::makeModuleView(agsp::sim::AntEnv(cfg).legs());
  const agsp::learner::TokenMirror mirror(view, false, false);
  const int d = mirror.tokenDim(), seq = 3, rows = 2;
  std::vector<float> windows(rows * seq * d), targets = {1, 2, 3, 4, 5, 6};
  for (std::size_t i = 0; i < windows.size(); ++i) windows[i] = static_cast<float>(i % 7) - 2.0f;
  const auto original = windows;
  mirror.appendMirrored(&windows, &targets);
  ASSERT_EQ(windows.size(), 2 * original.size());
  EXPECT_TRUE(std::equal(original.begin(), original.end(), windows.begin()));
  std::vector<float> m(d);
  mirror.token(original.data() + (rows * seq - 1) * d, m.data());
  EXPECT_TRUE(std::equal(m.begin(), m.end(), windows.end() - d));
  EXPECT_EQ(targets, (std::vector<float>{1, 2, 3, 4, 5, 6, 1, -2, 3, 4, -5, 6}));
  std::vector<float> ragged(d + 1), two = {0, 0, 0};
  EXPECT_THROW(mirror.appendMirrored(&ragged, &two), std::invalid_argument);
}

// A layout that is not left-right symmetric has no mirror image: refused by name.
TEST(TokenMirror, AnAsymmetricLayoutIsRefused) {
  std::vector<agsp::leg_controller::LegGeometry> legs(4);
  const double deg = 3.141592653589793 / 180.0;
  const double angles[] = {10, -80, -170, 100};
  for (int i = 0; i < 4; ++i) {
    legs[i].angle_rad = angles[i] * deg;
    legs[i].knee_sign = std::cos(angles[i] * deg) < 0 ? -1.0 : 1.0;
  }
  const ModuleView view(legs);
  try {
    agsp::learner::TokenMirror mirror(view, false, false);
    FAIL() << "an asymmetric layout was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("not left-right symmetric"), std::string::npos)
        << e.what();
  }
}
