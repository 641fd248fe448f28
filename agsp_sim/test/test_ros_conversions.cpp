// Conversions sim state <-> agsp_msgs/AntState, message validation, and the lock-step gate.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "agsp_msgs/validate.h"
#include "agsp_sim/ant_env.h"
#include "agsp_sim/lockstep.h"
#include "agsp_sim/ros/conversions.h"

namespace {

using agsp::sim::AntEnv;
using agsp::sim::AntEnvConfig;

TEST(Conversions, RoundTripKeepsTheState) {
  AntEnvConfig cfg;
  cfg.model.legs = 6;
  AntEnv env(cfg);
  env.reset(3);
  std::vector<double> a(env.actionDim(), 0.3);
  env.step(a);
  agsp_msgs::AntState m;
  agsp::sim::toMsg(env.state(), 7, a.data(), &m);
  EXPECT_EQ(m.legs, 6);
  EXPECT_EQ(m.episode, 7u);
  EXPECT_EQ(m.step, 1u);
  ASSERT_EQ(m.last_action.size(), 12u);
  EXPECT_DOUBLE_EQ(m.last_action[5], 0.3);
  EXPECT_EQ(agsp::msgs::validate(m, 6), "");
  agsp::sim::AntState back;
  agsp::sim::fromMsg(m, &back);
  const auto& s = env.state();
  EXPECT_EQ(back.step, s.step);
  EXPECT_EQ(back.position, s.position);
  EXPECT_EQ(back.quaternion, s.quaternion);
  EXPECT_EQ(back.linear_velocity, s.linear_velocity);
  EXPECT_EQ(back.angular_velocity, s.angular_velocity);
  EXPECT_EQ(back.hip_angle, s.hip_angle);
  EXPECT_EQ(back.knee_angle, s.knee_angle);
  EXPECT_EQ(back.hip_velocity, s.hip_velocity);
  EXPECT_EQ(back.knee_velocity, s.knee_velocity);
  EXPECT_EQ(back.foot_force, s.foot_force);
}

TEST(Conversions, NoActionMeansZeros) {
  AntEnv env(AntEnvConfig{});
  env.reset(0);
  agsp_msgs::AntState m;
  agsp::sim::toMsg(env.state(), 0, nullptr, &m);
  ASSERT_EQ(m.last_action.size(), 8u);
  for (double v : m.last_action) EXPECT_EQ(v, 0.0);
}

agsp_msgs::AntState validState(int legs) {
  AntEnvConfig cfg;
  cfg.model.legs = legs;
  AntEnv env(cfg);
  env.reset(1);
  agsp_msgs::AntState m;
  agsp::sim::toMsg(env.state(), 0, nullptr, &m);
  return m;
}

TEST(Validate, RejectsWrongSizesAndNonFiniteValues) {
  EXPECT_EQ(agsp::msgs::validate(validState(4), 4), "");
  EXPECT_EQ(agsp::msgs::validate(validState(4), 0), "");  // any leg count
  EXPECT_NE(agsp::msgs::validate(validState(4), 8).find("expected 8"), std::string::npos);
  auto m = validState(4);
  m.knee_velocity.pop_back();
  EXPECT_NE(agsp::msgs::validate(m, 4).find("knee_velocity"), std::string::npos);
  m = validState(4);
  m.hip_position[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(agsp::msgs::validate(m, 4).find("not finite"), std::string::npos);
  m = validState(4);
  m.linear_velocity.y = std::numeric_limits<double>::infinity();
  EXPECT_NE(agsp::msgs::validate(m, 4).find("not finite"), std::string::npos);
  m = validState(4);
  m.last_action.resize(3);
  EXPECT_NE(agsp::msgs::validate(m, 4).find("last_action"), std::string::npos);
  m = validState(4);
  m.foot_force.pop_back();
  EXPECT_NE(agsp::msgs::validate(m, 4).find("foot_force"), std::string::npos);
  m.foot_force.clear();  // a robot without foot sensors may send none
  EXPECT_EQ(agsp::msgs::validate(m, 4), "");
  m = validState(4);
  m.foot_force[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(agsp::msgs::validate(m, 4).find("foot_force is not finite"), std::string::npos);
  m = validState(4);
  m.legs = 5;
  EXPECT_FALSE(agsp::msgs::validate(m, 0).empty());
}

TEST(LockstepGate, WaitsForEveryLegOfTheStep) {
  agsp::sim::LockstepGate g(4, 0.5);
  g.begin(2, 10, 100.0);
  EXPECT_FALSE(g.ready(100.1));
  using V = agsp::sim::LockstepGate::Verdict;
  EXPECT_EQ(g.command(0, 2, 10, 0.5, -0.5), V::kAccepted);
  EXPECT_EQ(g.command(1, 2, 9, 0.5, 0.5), V::kWrongStep);  // an old step's command
  EXPECT_EQ(g.command(4, 2, 10, 0.5, 0.5), V::kBadLeg);
  EXPECT_EQ(g.command(2, 2, 10, std::nan(""), 0.0), V::kNotFinite);
  EXPECT_EQ(g.command(0, 2, 10, 0.1, 0.1), V::kDuplicate);
  EXPECT_EQ(g.missing(), "1, 2, 3");
  EXPECT_EQ(g.command(1, 2, 10, 2.0, -3.0), V::kAccepted);  // clamped
  EXPECT_EQ(g.command(2, 2, 10, 0.0, 0.0), V::kAccepted);
  EXPECT_FALSE(g.complete());
  EXPECT_EQ(g.command(3, 2, 10, 0.25, 0.75), V::kAccepted);
  EXPECT_TRUE(g.complete());
  EXPECT_TRUE(g.ready(100.0));
  const std::vector<double> expect{0.5, -0.5, 1.0, -1.0, 0.0, 0.0, 0.25, 0.75};
  EXPECT_EQ(g.action(), expect);
}

TEST(LockstepGate, TimeoutGivesZeroTorqueToMissingLegs) {
  agsp::sim::LockstepGate g(4, 0.5);
  g.begin(0, 3, 10.0);
  g.command(2, 0, 3, 0.5, 0.5);
  EXPECT_FALSE(g.ready(10.49));
  EXPECT_TRUE(g.ready(10.5));
  const std::vector<double> expect{0, 0, 0, 0, 0.5, 0.5, 0, 0};
  EXPECT_EQ(g.action(), expect);
  g.begin(0, 4, 11.0);  // the next step starts empty
  for (double v : g.action()) EXPECT_EQ(v, 0.0);
  EXPECT_EQ(g.missing(), "0, 1, 2, 3");
  EXPECT_THROW(agsp::sim::LockstepGate(0, 1.0), std::invalid_argument);
  EXPECT_THROW(agsp::sim::LockstepGate(4, -1.0), std::invalid_argument);
}

// A reset right after a reset (or at start-up) opens step 0 again: the old episode's step-0
// answers, still in flight, must not drive the new episode's first step.
TEST(LockstepGate, RefusesAnAnswerToTheSameStepOfAnotherEpisode) {
  using V = agsp::sim::LockstepGate::Verdict;
  agsp::sim::LockstepGate g(2, 0.5);
  g.begin(7, 0, 1.0);
  EXPECT_EQ(g.command(0, 7, 0, 0.5, 0.5), V::kAccepted);
  g.begin(8, 0, 1.1);  // reset at step 0
  EXPECT_EQ(g.command(1, 7, 0, 0.9, 0.9), V::kWrongEpisode);
  EXPECT_EQ(g.command(0, 7, 0, 0.9, 0.9), V::kWrongEpisode);
  EXPECT_EQ(g.missing(), "0, 1");
  EXPECT_EQ(g.episode(), 8u);
  EXPECT_EQ(g.command(0, 8, 0, -0.25, 0.25), V::kAccepted);
  EXPECT_EQ(g.command(1, 8, 0, 0.5, -0.5), V::kAccepted);
  const std::vector<double> expect{-0.25, 0.25, 0.5, -0.5};
  EXPECT_EQ(g.action(), expect);
}

TEST(EpisodeSeed, MatchesTheInProcessTrainer) {
  EXPECT_EQ(agsp::sim::episodeSeed(0, 5), 5u);
  EXPECT_EQ(agsp::sim::episodeSeed(2, 1), 2000007u);
}

}  // namespace
