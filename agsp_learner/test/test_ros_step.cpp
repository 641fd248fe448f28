// The learner's ROS input: a Transition message -> validation -> Trainer::addStep.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "agsp_learner/ros_step.h"
#include "agsp_learner/trainer.h"
#include "agsp_sim/ant_env.h"
#include "agsp_sim/ros/conversions.h"

namespace {

agsp_msgs::Transition stepOf(agsp::sim::AntEnv& env, std::uint32_t episode) {
  agsp_msgs::Transition t;
  const std::vector<double> a(env.actionDim(), 0.1);
  agsp::sim::toMsg(env.state(), episode, nullptr, &t.state);
  const agsp::sim::StepResult r = env.step(a);
  agsp::sim::toMsg(env.state(), episode, a.data(), &t.next_state);
  t.action = a;
  t.reward = r.reward;
  t.terminated = r.terminated;
  t.truncated = r.truncated;
  return t;
}

TEST(RosStep, ADivergedTransitionIsTerminalWithoutItsNextState) {
  agsp::sim::AntEnvConfig cfg;
  cfg.model.legs = 4;
  agsp::sim::AntEnv env(cfg);
  env.reset(11);
  agsp_msgs::Transition t = stepOf(env, 0);
  EXPECT_EQ(agsp::learner::validateTransition(t, 4), "");
  // MuJoCo diverged: the next state holds NaN. Without the flag that is a malformed message...
  t.next_state.linear_velocity.x = std::numeric_limits<double>::quiet_NaN();
  t.terminated = true;
  EXPECT_NE(agsp::learner::validateTransition(t, 4), "");
  // ...with it a terminal transition the trainer learns from (its next state unused).
  t.non_finite = true;
  EXPECT_EQ(agsp::learner::validateTransition(t, 4), "");

  agsp::learner::TrainConfig c;
  c.legs = 4;
  c.method = "agsp";
  c.steps = 50;
  c.warmup_steps = 10;
  c.batch = 8;
  c.hidden = {16};
  c.eval_interval = 1000;
  c.checkpoint_interval = 1000;
  c.replay_capacity = 1000;
  c.agsp_layers = 1;
  c.agsp_d_model = 8;
  c.agsp_heads = 2;
  c.agsp_batch = 8;
  c.predictor_interval = 1000;
  const std::string dir = testing::TempDir() + "agsp_ros_step";
  std::filesystem::remove_all(dir);
  agsp::learner::Trainer trainer(c, dir, false, nullptr);
  agsp::learner::TransitionFeeder feeder;
  env.reset(12);
  for (int k = 0; k < 5; ++k) feeder.feed(stepOf(env, 0), &trainer);
  feeder.feed(t, &trainer);
  EXPECT_TRUE(feeder.result.non_finite);
  EXPECT_TRUE(feeder.result.terminated);
  // The next state handed over is the (finite) state itself, only its step is the message's.
  EXPECT_EQ(feeder.next.linear_velocity, feeder.state.linear_velocity);
  EXPECT_EQ(feeder.next.step, static_cast<int>(t.next_state.step));
  EXPECT_EQ(trainer.envSteps(), 6);
  EXPECT_EQ(trainer.episodes(), 1);  // the diverged step ended the episode
}

}  // namespace

// A bag record's bytes are checked against the Transition layout before ROS deserializes them:
// a valid record passes; a damaged array length (which ROS would allocate before failing) or a
// cut record is named with its position.
TEST(RosStep, TheWireCheckBoundsADamagedRecord) {
  agsp::sim::AntEnvConfig cfg;
  cfg.model.legs = 4;
  agsp::sim::AntEnv env(cfg);
  env.reset(3);
  agsp_msgs::Transition t = stepOf(env, 0);
  const std::uint32_t size = ros::serialization::serializationLength(t);
  std::vector<std::uint8_t> bytes(size);
  ros::serialization::OStream out(bytes.data(), size);
  ros::serialization::serialize(out, t);
  EXPECT_EQ(agsp::learner::checkTransitionWire(bytes.data(), bytes.size(), 4), "");
  EXPECT_NE(agsp::learner::checkTransitionWire(bytes.data(), bytes.size(), 8), "");
  // The state's hip_position length: after header (12 + 4 + frame_id), env_id, seq, the state's
  // header and fixed fields.
  const std::size_t frame = t.header.frame_id.size(), state_frame = t.state.header.frame_id.size();
  const std::size_t hip = 16 + frame + 10 + 16 + state_frame + 4 + 4 + 2 + 56 + 48;
  std::uint32_t claimed = 0;
  std::memcpy(&claimed, bytes.data() + hip, 4);
  ASSERT_EQ(claimed, 4u);
  std::vector<std::uint8_t> damaged = bytes;
  const std::uint32_t huge = 268435456;
  std::memcpy(damaged.data() + hip, &huge, 4);
  const std::string why = agsp::learner::checkTransitionWire(damaged.data(), damaged.size(), 4);
  EXPECT_NE(why.find("state.hip_position claims 268435456"), std::string::npos) << why;
  EXPECT_NE(why.find("byte " + std::to_string(hip)), std::string::npos) << why;
  const std::string cut = agsp::learner::checkTransitionWire(bytes.data(), bytes.size() - 9, 4);
  EXPECT_NE(cut.find("past the record's end"), std::string::npos) << cut;
  std::vector<std::uint8_t> longer = bytes;
  longer.push_back(0);
  EXPECT_NE(agsp::learner::checkTransitionWire(longer.data(), longer.size(), 4), "");
}
