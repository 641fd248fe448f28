#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "agsp_sim/ant_env.h"

namespace {

using agsp::sim::AntEnv;
using agsp::sim::AntEnvConfig;

AntEnvConfig config(int legs, bool noise = true) {
  AntEnvConfig c;
  c.model.legs = legs;
  c.reset_noise = noise;
  return c;
}

std::vector<double> randomActions(std::mt19937_64& rng, int n) {
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> a(n);
  for (auto& v : a) v = u(rng);
  return a;
}

struct StepResultLike {
  bool terminated, truncated;
};

}  // namespace

TEST(AntEnv, RewardComponentsAddUp) {
  AntEnv env(config(4));
  env.reset(1);
  std::mt19937_64 rng(7);
  for (int k = 0; k < 100 && !env.done(); ++k) {
    const double x0 = env.torsoX();
    const auto a = randomActions(rng, env.actionDim());
    const auto r = env.step(a);
    EXPECT_NEAR(r.reward, r.forward + r.healthy - r.ctrl - r.contact, 1e-12);
    EXPECT_NEAR(r.forward, (env.torsoX() - x0) / 0.05, 1e-9);
    EXPECT_DOUBLE_EQ(r.healthy, 1.0);
    double sq = 0;
    for (double v : a) sq += v * v;
    EXPECT_NEAR(r.ctrl, 0.5 * sq, 1e-12);  // gym's control cost for 4 legs
    EXPECT_GE(r.contact, 0.0);
  }
  EXPECT_DOUBLE_EQ(env.dt(), 0.05);
}

TEST(AntEnv, ThesisCtrlCostNormalizesByLegCount) {
  AntEnv env(config(8));
  env.reset(0);
  std::vector<double> a(16, 0.5);
  EXPECT_NEAR(env.step(a).ctrl, 0.5 * 16 * 0.25 / 8, 1e-12);
  auto c = config(8);
  c.ctrl_cost_mode = agsp::sim::CtrlCostMode::kSum;
  AntEnv gym_like(c);
  gym_like.reset(0);
  EXPECT_NEAR(gym_like.step(a).ctrl, 0.5 * 16 * 0.25, 1e-12);
  EXPECT_THROW(agsp::sim::parseCtrlCostMode("mean"), std::invalid_argument);
}

TEST(AntEnv, ActionsAreClipped) {
  AntEnv env(config(4));
  env.reset(0);
  std::vector<double> a(8, 5.0);
  a[3] = -7.0;
  const auto r = env.step(a);
  for (int i = 0; i < 8; ++i) EXPECT_DOUBLE_EQ(env.lastAction()[i], i == 3 ? -1.0 : 1.0);
  EXPECT_NEAR(r.ctrl, 0.5 * 8, 1e-12);
}

TEST(AntEnv, NonFiniteOrMissizedActionIsRejectedAndNothingApplied) {
  AntEnv env(config(4));
  env.reset(2);
  std::vector<double> qpos(env.data()->qpos, env.data()->qpos + env.model()->nq);
  std::vector<double> a(8, 0.1);
  a[5] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(env.step(a), std::invalid_argument);
  a[5] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(env.step(a), std::invalid_argument);
  EXPECT_THROW(env.step(std::vector<double>(7, 0.0)), std::invalid_argument);
  for (int i = 0; i < env.model()->nq; ++i) EXPECT_EQ(env.data()->qpos[i], qpos[i]);
  EXPECT_EQ(env.state().step, 0);
  for (int i = 0; i < env.actionDim(); ++i) EXPECT_EQ(env.data()->ctrl[i], 0.0);
  EXPECT_NO_THROW(env.step(std::vector<double>(8, 0.0)));  // the episode is still usable
}

TEST(AntEnv, TorsoOutsideHealthyRangeTerminates) {
  AntEnv env(config(4, false));
  env.reset(0);
  env.data()->qpos[2] = 1.5;  // thrown up: z > 1.0
  mj_forward(env.model(), env.data());
  const auto r = env.step(std::vector<double>(8, 0.0));
  EXPECT_TRUE(r.terminated);
  EXPECT_FALSE(r.truncated);
  EXPECT_FALSE(r.non_finite);
  EXPECT_TRUE(env.done());
  EXPECT_THROW(env.step(std::vector<double>(8, 0.0)), std::logic_error);
}

TEST(AntEnv, TorsoBelowHealthyRangeTerminates) {
  // MuJoCo's contacts push a torso placed inside the floor back above 0.2 within one step, so
  // raise the lower bound instead: the ant settles from z 0.75 to about 0.55 with zero torque.
  auto c = config(4, false);
  c.healthy_z_min = 0.6;
  AntEnv env(c);
  env.reset(0);
  int steps = 0;
  StepResultLike last{};
  while (!env.done() && steps < 200) {
    const auto r = env.step(std::vector<double>(8, 0.0));
    last = {r.terminated, r.truncated};
    ++steps;
  }
  EXPECT_TRUE(last.terminated);
  EXPECT_FALSE(last.truncated);
  EXPECT_LT(env.state().position[2], 0.6);
  EXPECT_GT(steps, 1);
}

TEST(AntEnv, NonFiniteStateTerminates) {
  AntEnv env(config(4, false));
  env.reset(0);
  env.data()->qvel[0] = std::numeric_limits<double>::quiet_NaN();
  const auto r = env.step(std::vector<double>(8, 0.0));
  EXPECT_TRUE(r.terminated);
  EXPECT_TRUE(r.non_finite);
  EXPECT_TRUE(std::isfinite(r.reward));
}

TEST(AntEnv, TruncatesAt1000StepsWithoutTerminating) {
  AntEnv env(config(4, false));
  env.reset(0);
  const std::vector<double> zero(8, 0.0);
  for (int k = 1; k < 1000; ++k) {
    const auto r = env.step(zero);
    ASSERT_FALSE(r.terminated) << k;
    ASSERT_FALSE(r.truncated) << k;
  }
  const auto r = env.step(zero);
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminated);
  EXPECT_EQ(env.state().step, 1000);
  EXPECT_TRUE(env.done());
}

TEST(AntEnv, SameSeedSameTrajectory) {
  for (int legs : {4, 8}) {
    AntEnv a(config(legs)), b(config(legs));
    a.reset(42);
    b.reset(42);
    std::mt19937_64 ra(3), rb(3);
    for (int k = 0; k < 200 && !a.done(); ++k) {
      const auto ra_r = a.step(randomActions(ra, a.actionDim()));
      const auto rb_r = b.step(randomActions(rb, b.actionDim()));
      ASSERT_EQ(ra_r.reward, rb_r.reward) << k;
      for (int i = 0; i < a.model()->nq; ++i) ASSERT_EQ(a.data()->qpos[i], b.data()->qpos[i]);
    }
    AntEnv c(config(legs));
    c.reset(43);
    EXPECT_NE(c.state().position[0], AntEnv(config(legs)).reset(42).position[0]);
  }
}

TEST(AntEnv, ResetNoiseFollowsGym) {
  AntEnv env(config(8));
  const auto* m = env.model();
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    env.reset(seed);
    for (int i = 7; i < m->nq; ++i) EXPECT_LE(std::fabs(env.data()->qpos[i] - m->qpos0[i]), 0.1);
    for (int i = 0; i < 3; ++i) EXPECT_LE(std::fabs(env.data()->qpos[i] - m->qpos0[i]), 0.1);
    EXPECT_NEAR(mju_norm(env.data()->qpos + 3, 4), 1.0, 1e-12);
  }
  AntEnv quiet(config(8, false));
  const auto& s = quiet.reset(5);
  EXPECT_DOUBLE_EQ(s.position[2], 0.75);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(s.knee_angle[i], 0.0);
  for (int i = 0; i < m->nv; ++i) EXPECT_EQ(quiet.data()->qvel[i], 0.0);
}

TEST(AntEnv, ContactCostOnceFeetTouchTheFloor) {
  AntEnv env(config(4, false));
  env.reset(0);
  double contact = 0.0, foot = 0.0;
  for (int k = 0; k < 40; ++k) {
    contact = env.step(std::vector<double>(8, 0.0)).contact;
    foot = 0.0;
    for (double f : env.state().foot_force) foot += f;
  }
  EXPECT_GT(contact, 0.0);  // cfrc_ext is filled (mj_rnePostConstraint runs)
  EXPECT_GT(foot, 0.0);
  EXPECT_LT(contact, 0.5e-3 * 6 * env.model()->nbody + 1e-12);  // each clipped term <= 1
}

TEST(AntEnv, StateExposesJointsInLegOrder) {
  AntEnv env(config(8));
  const auto& s = env.reset(9);
  const auto* m = env.model();
  for (int i = 0; i < 8; ++i) {
    const int knee = mj_name2id(m, mjOBJ_JOINT, ("knee_" + std::to_string(i)).c_str());
    EXPECT_EQ(s.knee_angle[i], env.data()->qpos[m->jnt_qposadr[knee]]);
    EXPECT_EQ(s.knee_velocity[i], env.data()->qvel[m->jnt_dofadr[knee]]);
  }
  EXPECT_EQ(s.contact_forces.size(), static_cast<std::size_t>(6 * m->nbody));
}

TEST(AntEnv, SnapshotRestoresTheExactTrajectory) {
  AntEnv a(config(4)), b(config(4));
  a.reset(8);
  std::mt19937_64 rng(4);
  for (int k = 0; k < 30; ++k) a.step(randomActions(rng, 8));
  const auto snap = a.snapshot();
  b.reset(99);
  b.restore(snap);
  EXPECT_EQ(b.state().step, 30);
  std::mt19937_64 ra(5), rb(5);
  for (int k = 0; k < 50 && !a.done(); ++k) {
    const auto x = a.step(randomActions(ra, 8));
    const auto y = b.step(randomActions(rb, 8));
    ASSERT_EQ(x.reward, y.reward) << k;
    ASSERT_EQ(x.forward, y.forward) << k;
  }
  AntEnv eight(config(8));
  EXPECT_THROW(eight.restore(snap), std::invalid_argument);
  auto cut = snap;
  cut.pop_back();
  EXPECT_THROW(b.restore(cut), std::invalid_argument);
}

// resetTo starts from the state given: a reset's own qpos/qvel give the reset's trajectory.
TEST(AntEnv, ResetToTheStateOfAResetGivesItsTrajectory) {
  AntEnv a(config(8)), b(config(8));
  a.reset(11);
  const auto* m = a.model();
  const std::vector<double> qpos(a.data()->qpos, a.data()->qpos + m->nq),
      qvel(a.data()->qvel, a.data()->qvel + m->nv);
  b.reset(12);
  for (int k = 0; k < 5; ++k) b.step(std::vector<double>(16, 0.5));
  const auto& s = b.resetTo(qpos, qvel);
  EXPECT_EQ(s.step, 0);
  EXPECT_FALSE(b.done());
  EXPECT_EQ(s.knee_angle[3], a.state().knee_angle[3]);
  std::mt19937_64 ra(6), rb(6);
  for (int k = 0; k < 40 && !a.done(); ++k) {
    const auto x = a.step(randomActions(ra, 16));
    const auto y = b.step(randomActions(rb, 16));
    ASSERT_NEAR(x.reward, y.reward, 1e-9) << k;
    for (int i = 0; i < m->nq; ++i) ASSERT_NEAR(a.data()->qpos[i], b.data()->qpos[i], 1e-9) << k;
  }
}

TEST(AntEnv, ResetToRejectsAWrongSizeOrANonFiniteValueByName) {
  AntEnv env(config(4));
  env.reset(0);
  const auto* m = env.model();
  std::vector<double> qpos(env.data()->qpos, env.data()->qpos + m->nq),
      qvel(env.data()->qvel, env.data()->qvel + m->nv);
  try {
    env.resetTo(std::vector<double>(qpos.begin(), qpos.end() - 1), qvel);
    FAIL() << "a short qpos was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("qpos has 14 values, the model needs 15"),
              std::string::npos)
        << e.what();
  }
  qvel[4] = std::numeric_limits<double>::quiet_NaN();
  try {
    env.resetTo(qpos, qvel);
    FAIL() << "a NaN qvel was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("qvel[4] is not finite"), std::string::npos) << e.what();
  }
}

// A limp leg's motors give no torque from the next step on, the other legs' act as commanded;
// every reset repairs it.
TEST(AntEnv, ALimpLegGivesNoTorqueUntilTheNextReset) {
  using agsp::sim::LegFault;
  AntEnv env(config(4));
  env.reset(3);
  const std::vector<double> push(8, 0.7);
  env.setLegFault(2, LegFault::kLimp);
  EXPECT_EQ(env.legFault(2), LegFault::kLimp);
  const auto r = env.step(push);
  for (int i = 0; i < 8; ++i) {
    const double want = i / 2 == 2 ? 0.0 : 0.7;
    EXPECT_EQ(env.lastAction()[i], want) << i;
    EXPECT_EQ(env.data()->ctrl[i], want) << i;
  }
  EXPECT_DOUBLE_EQ(r.ctrl, 0.5 * 6 * 0.49);  // the control cost of the torque applied
  env.reset(3);
  EXPECT_EQ(env.legFault(2), LegFault::kNone);
  env.step(push);
  EXPECT_EQ(env.lastAction()[4], 0.7);
  EXPECT_THROW(env.setLegFault(4, LegFault::kLimp), std::invalid_argument);
  EXPECT_THROW(env.setLegFault(-1, LegFault::kLimp), std::invalid_argument);
  // Locking needs the lockable model; the default model (the training runs') has none.
  EXPECT_THROW(env.setLegFault(0, LegFault::kLocked), std::logic_error);
}

// A locked leg's joints stay where they were when it locked while full torque drives every
// other joint; the lockable model moves exactly as the default one until a leg locks.
TEST(AntEnv, ALockedLegHoldsItsJointsAndTheLockableModelIsTheSameOtherwise) {
  using agsp::sim::LegFault;
  AntEnvConfig lc = config(4);
  lc.model.lockable_joints = true;
  AntEnv plain(config(4)), env(lc);
  plain.reset(5);
  env.reset(5);
  std::mt19937_64 ra(2), rb(2);
  for (int k = 0; k < 20; ++k) {
    const auto x = plain.step(randomActions(ra, 8));
    const auto y = env.step(randomActions(rb, 8));
    ASSERT_EQ(x.reward, y.reward) << k;
  }
  const double hip = env.state().hip_angle[1], knee = env.state().knee_angle[1];
  const double other = env.state().hip_angle[0];
  env.setLegFault(1, LegFault::kLocked);
  double moved = 0;
  for (int k = 0; k < 40 && !env.done(); ++k) {
    const std::vector<double> a = {k % 10 < 5 ? 1.0 : -1.0, 1, 1, -1, 1, 1, 1, 1};
    env.step(a);
    EXPECT_NEAR(env.state().hip_angle[1], hip, 0.02) << k;
    EXPECT_NEAR(env.state().knee_angle[1], knee, 0.02) << k;
    moved = std::max(moved, std::abs(env.state().hip_angle[0] - other));
  }
  EXPECT_GT(moved, 0.2);  // the free hip swings under the same torques
  env.reset(5);
  EXPECT_EQ(env.legFault(1), LegFault::kNone);
  EXPECT_EQ(env.model()->eq_active[0], 0);
}
