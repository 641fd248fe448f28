// Conversions sim state <-> agsp_msgs/AntState and Transition, message validation, markers.
#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "agsp_msgs/validate.h"
#include "agsp_sim/ant_env.h"
#include "agsp_sim/lockstep.h"
#include "agsp_sim/ros/conversions.h"
#include "agsp_sim/ros/markers.h"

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

// The ROS shell's side of the protocol: the real env behind a LockstepShell that keeps the last
// published state, as the nodelet does.
struct EnvShell : agsp::sim::LockstepShell {
  explicit EnvShell(int legs)
      : env([legs] {
          AntEnvConfig c;
          c.model.legs = legs;
          return c;
        }()) {}
  AntEnv env;
  agsp::sim::PublishedState last;
  std::vector<agsp::sim::PendingTransition> transitions;
  const agsp::sim::AntState& resetEnv(std::uint64_t seed) override { return env.reset(seed); }
  const agsp::sim::AntState& stepEnv(const std::vector<double>& a,
                                     agsp::sim::StepResult* r) override {
    *r = env.step(a);
    return env.state();
  }
  void publishState(const agsp::sim::PublishedState& s, bool resend) override {
    if (!resend) last = s;
  }
  void publishTransition(const agsp::sim::PendingTransition& t) override {
    transitions.push_back(t);
  }
  void report(const agsp::sim::LockstepEvent&) override {}
};

double length(const visualization_msgs::Marker& m) {
  const auto& a = m.points.at(0);
  const auto& b = m.points.at(1);
  return std::sqrt((b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y) +
                   (b.z - a.z) * (b.z - a.z));
}

const visualization_msgs::Marker& byNs(const visualization_msgs::MarkerArray& m,
                                       const std::string& ns) {
  for (const auto& x : m.markers) {
    if (x.ns == ns) return x;
  }
  throw std::runtime_error("no marker " + ns);
}

// The predicted-dV arrow of a state shows the prediction its step used (it used to be drawn
// after the next state had cleared it: always zero length).
TEST(Markers, ThePredictedArrowShowsThePredictionTheStepUsed) {
  EnvShell sh(4);
  agsp::sim::LockstepConfig c;
  c.legs = 4;
  c.wait_for_prediction = true;
  c.dt = sh.env.dt();
  agsp::sim::LockstepProtocol p(c, &sh);
  p.tick(0.0, true, false);
  std_msgs::Header h;
  h.frame_id = "odom";
  std::deque<geometry_msgs::Point> path;
  visualization_msgs::MarkerArray m;
  agsp::sim::fillMarkers(sh.last, h, path, &m);
  EXPECT_DOUBLE_EQ(length(byNs(m, "predicted_dv")), 0.0);  // no step yet
  const auto v0 = sh.last.state.linear_velocity;
  for (int i = 0; i < 4; ++i) p.command(i, 0, 0, 0.5, -0.5, 0.01);
  p.prediction(0, 0, {0.6, -0.8, 0.0}, 0.02);
  ASSERT_EQ(sh.last.state.step, 1);
  agsp::sim::fillMarkers(sh.last, h, path, &m);
  const auto& pred = byNs(m, "predicted_dv");
  EXPECT_EQ(pred.type, visualization_msgs::Marker::ARROW);
  EXPECT_NEAR(length(pred), agsp::sim::kDvArrowScale * 1.0, 1e-12);
  EXPECT_NEAR(pred.points[1].y - pred.points[0].y, -0.8 * agsp::sim::kDvArrowScale, 1e-12);
  EXPECT_DOUBLE_EQ(pred.points[0].z, sh.env.state().position[2]);  // at the torso
  const auto& truth = byNs(m, "true_dv");
  const auto& v1 = sh.env.state().linear_velocity;
  EXPECT_GT(length(truth), 0.0);
  EXPECT_NEAR(truth.points[1].x - truth.points[0].x, agsp::sim::kDvArrowScale * (v1[0] - v0[0]),
              1e-12);
}

TEST(Conversions, PublishedStateAndTransitionMessages) {
  EnvShell sh(4);
  agsp::sim::LockstepConfig c;
  c.legs = 4;
  c.dt = sh.env.dt();
  agsp::sim::LockstepProtocol p(c, &sh);
  p.tick(0.0, true, false);
  for (int k = 0; k < 2; ++k) {
    p.prediction(0, k, {0.1 * (k + 1), 0.0, 0.0}, 0.0);
    for (int i = 0; i < 4; ++i) p.command(i, 0, k, 0.25, -0.25, 0.0);
  }
  ASSERT_EQ(sh.transitions.size(), 1u);
  agsp_msgs::AntState s;
  agsp::sim::toMsg(sh.last, "odom", &s);
  EXPECT_EQ(s.header.frame_id, "odom");
  EXPECT_DOUBLE_EQ(s.header.stamp.toSec(), 1.1);
  EXPECT_EQ(s.step, 2u);
  EXPECT_EQ(s.last_action,
            (std::vector<double>{0.25, -0.25, 0.25, -0.25, 0.25, -0.25, 0.25, -0.25}));
  agsp_msgs::Transition t;
  agsp::sim::toMsg(sh.transitions[0], 3, "odom", &t);
  EXPECT_EQ(t.env_id, 3);
  EXPECT_EQ(t.seq, 0u);
  EXPECT_EQ(t.state.step, 0u);
  EXPECT_EQ(t.next_state.step, 1u);
  EXPECT_DOUBLE_EQ(t.header.stamp.toSec(), 1.05);
  EXPECT_DOUBLE_EQ(t.next_state.header.stamp.toSec(), 1.05);
  EXPECT_DOUBLE_EQ(t.predicted_dv[0], 0.1);
  EXPECT_DOUBLE_EQ(t.next_predicted_dv[0], 0.2);
  EXPECT_EQ(t.action.size(), 8u);
  EXPECT_DOUBLE_EQ(t.reward, t.forward + t.healthy - t.ctrl - t.contact);
  EXPECT_DOUBLE_EQ(t.true_dv[0], t.next_state.linear_velocity.x - t.state.linear_velocity.x);
  EXPECT_EQ(agsp::msgs::validate(t.next_state, 4), "");
}

TEST(EpisodeSeed, MatchesTheInProcessTrainer) {
  EXPECT_EQ(agsp::sim::episodeSeed(0, 5), 5u);
  EXPECT_EQ(agsp::sim::episodeSeed(2, 1), 2000007u);
}

}  // namespace
