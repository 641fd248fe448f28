// LockstepProtocol without ROS: a scripted env and a recording shell; times are plain numbers.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "agsp_sim/lockstep.h"

namespace {

using agsp::sim::AntState;
using agsp::sim::CommandVerdict;
using agsp::sim::EpisodeEnd;
using agsp::sim::LockstepConfig;
using agsp::sim::LockstepEvent;
using agsp::sim::LockstepProtocol;
using agsp::sim::PendingTransition;
using agsp::sim::PublishedState;
using agsp::sim::StepResult;
using Kind = LockstepEvent::Kind;
using Dv = std::array<double, 3>;
const double kNaN = std::numeric_limits<double>::quiet_NaN();

// Env: each step adds (0.1, 0, -0.05) to the torso velocity and rewards 1; it terminates at
// step terminate_at (torso at z_at_end) and truncates at truncate_at.
struct FakeShell : agsp::sim::LockstepShell {
  explicit FakeShell(int legs) : legs(legs) {}
  int legs;
  int terminate_at = -1, truncate_at = 1000;
  double z_at_end = 0.1;
  bool non_finite = false, throw_next = false;
  AntState env;
  std::vector<std::uint64_t> seeds;
  std::vector<std::vector<double>> actions;
  std::vector<PublishedState> states;  // first publications
  int resends = 0;
  std::vector<PendingTransition> transitions;
  std::vector<LockstepEvent> events;

  const AntState& resetEnv(std::uint64_t seed) override {
    seeds.push_back(seed);
    env = AntState();
    env.position = {0, 0, 0.55};
    env.quaternion = {1, 0, 0, 0};
    env.hip_angle.assign(legs, 0.0);
    env.knee_angle.assign(legs, 0.0);
    env.hip_velocity.assign(legs, 0.0);
    env.knee_velocity.assign(legs, 0.0);
    env.foot_force.assign(legs, 0.0);
    return env;
  }
  const AntState& stepEnv(const std::vector<double>& action, StepResult* r) override {
    if (throw_next) {
      throw_next = false;
      throw std::runtime_error("mujoco diverged");
    }
    actions.push_back(action);
    ++env.step;
    env.linear_velocity[0] += 0.1;
    env.linear_velocity[2] -= 0.05;
    r->reward = 1.0;
    if (env.step == terminate_at) {
      r->terminated = true;
      r->non_finite = non_finite;
      env.position[2] = z_at_end;
      // As AntEnv classifies it (healthy range [0.2, 1.0]).
      r->cause = non_finite        ? agsp::sim::EndCause::kNonFinite
                 : z_at_end > 1.0  ? agsp::sim::EndCause::kAboveRange
                                   : agsp::sim::EndCause::kBelowRange;
    } else if (env.step >= truncate_at) {
      r->truncated = true;
    }
    return env;
  }
  void publishState(const PublishedState& s, bool resend) override {
    if (resend) {
      ++resends;
    } else {
      states.push_back(s);
    }
  }
  void publishTransition(const PendingTransition& t) override { transitions.push_back(t); }
  void report(const LockstepEvent& e) override { events.push_back(e); }
  int count(Kind k) const {
    int n = 0;
    for (const auto& e : events) n += e.kind == k;
    return n;
  }
};

LockstepConfig config(int legs = 4) {
  LockstepConfig c;
  c.legs = legs;
  c.command_timeout = 0.5;
  c.seed = 11;
  return c;
}

std::uint32_t stepOf(const LockstepProtocol& p) {
  return static_cast<std::uint32_t>(p.current().state.step);
}

// Every leg answers the open state with (v, -v).
void answerAll(LockstepProtocol& p, double t, double v = 0.2) {
  for (int i = 0; i < p.config().legs; ++i) p.command(i, p.current().episode, stepOf(p), v, -v, t);
}

TEST(LockstepProtocol, WaitsForTheControllersBeforeTheFirstState) {
  FakeShell sh(4);
  LockstepProtocol p(config(), &sh);
  p.tick(0.0, false, false);
  EXPECT_FALSE(p.started());
  EXPECT_EQ(p.command(0, 0, 0, 0.1, 0.1, 0.0), CommandVerdict::kNotStarted);
  p.tick(0.1, true, false);
  ASSERT_TRUE(p.started());
  ASSERT_EQ(sh.states.size(), 1u);
  EXPECT_EQ(sh.seeds, std::vector<std::uint64_t>{agsp::sim::episodeSeed(11, 0)});
  EXPECT_EQ(sh.states[0].state.step, 0);
  EXPECT_EQ(sh.states[0].last_action, std::vector<double>(8, 0.0));
  EXPECT_DOUBLE_EQ(sh.states[0].stamp, 1.0);
}

TEST(LockstepProtocol, WithALearnerLagItAlsoWaitsForTheLearner) {
  FakeShell sh(4);
  LockstepConfig c = config();
  c.learner_lag = 1;
  LockstepProtocol p(c, &sh);
  p.tick(0.0, true, false);
  EXPECT_FALSE(p.started());
  p.tick(0.1, true, true);
  EXPECT_TRUE(p.started());
}

// A resumed training's sim continues the learner's episode count: its first episode is the
// learner's next one (index and seed), not episode 0 again; max_episodes counts its own.
TEST(LockstepProtocol, AResumedRunContinuesTheEpisodeCount) {
  FakeShell sh(2);
  sh.terminate_at = 1;
  LockstepConfig c = config(2);
  c.max_episodes = 2;
  LockstepProtocol p(c, &sh);
  p.setFirstEpisode(16);
  p.tick(0.0, true, false);
  ASSERT_TRUE(p.started());
  EXPECT_EQ(p.current().episode, 16u);
  p.setFirstEpisode(3);  // ignored once started
  EXPECT_EQ(p.current().episode, 16u);
  answerAll(p, 0.1);
  EXPECT_FALSE(p.stopped());
  EXPECT_EQ(p.current().episode, 17u);
  answerAll(p, 0.2);
  EXPECT_TRUE(p.stopped());  // two episodes of its own
  EXPECT_EQ(sh.seeds, (std::vector<std::uint64_t>{agsp::sim::episodeSeed(11, 16),
                                                   agsp::sim::episodeSeed(11, 17)}));
}

TEST(LockstepProtocol, StepsOnceEveryLegHasAnsweredWithClampedTorques) {
  FakeShell sh(4);
  LockstepProtocol p(config(), &sh);
  p.tick(0.0, true, false);
  EXPECT_EQ(p.command(0, 0, 0, 0.5, -0.5, 0.01), CommandVerdict::kAccepted);
  EXPECT_EQ(p.command(1, 0, 0, 2.0, -3.0, 0.01), CommandVerdict::kAccepted);
  EXPECT_EQ(p.command(2, 0, 0, 0.0, 0.0, 0.01), CommandVerdict::kAccepted);
  p.tick(0.2, true, false);
  EXPECT_TRUE(sh.actions.empty());
  EXPECT_EQ(p.missingLegs(), "3");
  EXPECT_EQ(p.command(3, 0, 0, 0.25, 0.75, 0.3), CommandVerdict::kAccepted);
  ASSERT_EQ(sh.actions.size(), 1u);
  const std::vector<double> expect{0.5, -0.5, 1.0, -1.0, 0.0, 0.0, 0.25, 0.75};
  EXPECT_EQ(sh.actions[0], expect);
  ASSERT_EQ(sh.states.size(), 2u);
  EXPECT_EQ(sh.states[1].state.step, 1);
  EXPECT_EQ(sh.states[1].last_action, expect);
  EXPECT_DOUBLE_EQ(sh.states[1].stamp, 1.05);
  // Its transition waits for the next step (the prediction of state 1 is not known yet).
  EXPECT_TRUE(sh.transitions.empty());
  EXPECT_FALSE(p.waitingForControllers());
  EXPECT_EQ(p.stats().zero_torque_commands, 0u);
}

TEST(LockstepProtocol, ResendsTheFirstStateUntilEveryLegHasAnsweredOnce) {
  FakeShell sh(4);
  LockstepProtocol p(config(), &sh);
  p.tick(0.0, true, false);
  for (int i = 0; i < 3; ++i) p.command(i, 0, 0, 0.1, 0.1, 0.1);
  p.tick(0.49, true, false);
  EXPECT_EQ(sh.resends, 0);
  p.tick(0.5, true, false);  // no zero-torque timeout yet: the state is sent again
  EXPECT_EQ(sh.resends, 1);
  EXPECT_EQ(sh.count(Kind::kWaitingForControllers), 1);
  EXPECT_TRUE(sh.actions.empty());
  EXPECT_TRUE(p.waitingForControllers());
  EXPECT_EQ(p.stats().zero_torque_commands, 0u);
  // The resend opens the step afresh: every leg answers it again.
  EXPECT_EQ(p.missingLegs(), "0, 1, 2, 3");
  p.tick(0.9, true, false);
  EXPECT_EQ(sh.resends, 1);
  p.tick(1.0, true, false);
  EXPECT_EQ(sh.resends, 2);
  answerAll(p, 1.1);
  EXPECT_EQ(sh.actions.size(), 1u);
  EXPECT_EQ(sh.states.size(), 2u);
}

TEST(LockstepProtocol, AMissingLegTimesOutToZeroTorqueOnceAllHaveAnswered) {
  FakeShell sh(4);
  LockstepProtocol p(config(), &sh);
  p.tick(0.0, true, false);
  answerAll(p, 0.25);  // step 1 opens at 0.25
  for (int i = 0; i < 3; ++i) p.command(i, 0, 1, 0.3, 0.3, 0.3);
  p.tick(0.74, true, false);
  EXPECT_EQ(sh.actions.size(), 1u);
  p.tick(0.75, true, false);
  ASSERT_EQ(sh.actions.size(), 2u);
  const std::vector<double> expect{0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.0, 0.0};
  EXPECT_EQ(sh.actions[1], expect);
  EXPECT_EQ(sh.resends, 0);
  EXPECT_EQ(p.stats().zero_torque_commands, 1u);
  EXPECT_EQ(p.stats().zero_torque_steps, 1u);
  ASSERT_EQ(sh.count(Kind::kMissingCommands), 1);
  for (const auto& e : sh.events) {
    if (e.kind == Kind::kMissingCommands) {
      EXPECT_EQ(e.step, 1u);
      EXPECT_EQ(e.count, 1);
    }
  }
  // No leg answers at all: all four are zero torque.
  p.tick(1.25, true, false);
  ASSERT_EQ(sh.actions.size(), 3u);
  EXPECT_EQ(sh.actions[2], std::vector<double>(8, 0.0));
  EXPECT_EQ(p.stats().zero_torque_commands, 5u);
  EXPECT_EQ(p.stats().zero_torque_steps, 2u);
}

TEST(LockstepProtocol, DuplicateStaleAndWrongCommandsDoNotStep) {
  FakeShell sh(4);
  LockstepProtocol p(config(), &sh);
  p.tick(0.0, true, false);
  answerAll(p, 0.1, 0.2);  // step 1 open
  EXPECT_EQ(p.command(0, 0, 1, 0.4, 0.4, 0.2), CommandVerdict::kAccepted);
  EXPECT_EQ(p.command(0, 0, 1, -0.9, -0.9, 0.2), CommandVerdict::kDuplicate);
  EXPECT_EQ(p.command(1, 0, 0, 0.9, 0.9, 0.2), CommandVerdict::kWrongStep);  // stale
  EXPECT_EQ(p.command(1, 0, 2, 0.9, 0.9, 0.2), CommandVerdict::kWrongStep);  // not yet open
  EXPECT_EQ(p.command(1, 1, 1, 0.9, 0.9, 0.2), CommandVerdict::kWrongEpisode);
  EXPECT_EQ(p.command(4, 0, 1, 0.9, 0.9, 0.2), CommandVerdict::kBadLeg);
  EXPECT_EQ(p.command(-1, 0, 1, 0.9, 0.9, 0.2), CommandVerdict::kBadLeg);
  EXPECT_EQ(sh.actions.size(), 1u);
  EXPECT_EQ(p.missingLegs(), "1, 2, 3");
  EXPECT_EQ(p.stats().rejected_commands, 2u);  // the bad legs; stale answers are normal traffic
  EXPECT_EQ(sh.count(Kind::kBadLeg), 2);
  for (int i = 1; i < 4; ++i) p.command(i, 0, 1, 0.1, 0.1, 0.3);
  ASSERT_EQ(sh.actions.size(), 2u);
  EXPECT_EQ(sh.actions[1][0], 0.4);  // the first answer counts
}

TEST(LockstepProtocol, ANonFiniteCommandIsRejectedAndAnswersWithZeroTorque) {
  FakeShell sh(4);
  LockstepProtocol p(config(), &sh);
  p.tick(0.0, true, false);
  answerAll(p, 0.1);
  EXPECT_EQ(p.command(2, 0, 1, kNaN, 0.5, 0.2), CommandVerdict::kNonFinite);
  EXPECT_EQ(p.stats().rejected_commands, 1u);
  EXPECT_EQ(sh.count(Kind::kNonFiniteCommand), 1);
  for (int i : {0, 1, 3}) p.command(i, 0, 1, 0.3, 0.3, 0.2);
  ASSERT_EQ(sh.actions.size(), 2u);  // no wait for the timeout
  const std::vector<double> expect{0.3, 0.3, 0.3, 0.3, 0.0, 0.0, 0.3, 0.3};
  EXPECT_EQ(sh.actions[1], expect);
  EXPECT_EQ(p.stats().zero_torque_commands, 0u);
  for (const auto& a : sh.actions)
    for (double v : a) EXPECT_TRUE(std::isfinite(v));
}

// A reset at step 0 opens step 0 again: the old episode's step-0 answers, still in flight, must
// not drive the new episode's first step.
TEST(LockstepProtocol, RefusesTheOldEpisodesAnswersAfterAReset) {
  FakeShell sh(2);
  LockstepProtocol p(config(2), &sh);
  p.tick(0.0, true, false);
  EXPECT_EQ(p.command(0, 0, 0, 0.5, 0.5, 0.1), CommandVerdict::kAccepted);
  ASSERT_TRUE(p.reset(nullptr, 0.2));
  EXPECT_EQ(p.episode(), 1u);
  EXPECT_EQ(p.command(1, 0, 0, 0.9, 0.9, 0.2), CommandVerdict::kWrongEpisode);
  EXPECT_EQ(p.command(0, 0, 0, 0.9, 0.9, 0.2), CommandVerdict::kWrongEpisode);
  EXPECT_EQ(p.missingLegs(), "0, 1");
  EXPECT_EQ(p.command(0, 1, 0, -0.25, 0.25, 0.3), CommandVerdict::kAccepted);
  EXPECT_EQ(p.command(1, 1, 0, 0.5, -0.5, 0.3), CommandVerdict::kAccepted);
  ASSERT_EQ(sh.actions.size(), 1u);
  EXPECT_EQ(sh.actions[0], (std::vector<double>{-0.25, 0.25, 0.5, -0.5}));
  EXPECT_EQ(sh.seeds, (std::vector<std::uint64_t>{agsp::sim::episodeSeed(11, 0),
                                                  agsp::sim::episodeSeed(11, 1)}));
  // The reset right after a published state still moves the clock on.
  ASSERT_EQ(sh.states.size(), 3u);
  EXPECT_GT(sh.states[1].stamp, sh.states[0].stamp);
  EXPECT_GT(sh.states[2].stamp, sh.states[1].stamp);
}

TEST(LockstepProtocol, ATransitionCarriesThePredictionsOfItsStateAndNextState) {
  FakeShell sh(4);
  LockstepConfig c = config();
  c.wait_for_prediction = true;
  LockstepProtocol p(c, &sh);
  p.tick(0.0, true, false);
  answerAll(p, 0.1);
  EXPECT_TRUE(sh.actions.empty());  // every leg answered, the prediction is missing
  EXPECT_FALSE(p.prediction(0, 1, {1, 1, 1}, 0.1));  // not the open state's
  EXPECT_FALSE(p.prediction(0, 0, {kNaN, 0, 0}, 0.1));
  EXPECT_TRUE(p.prediction(0, 0, {0.1, 0.2, 0.3}, 0.15));
  ASSERT_EQ(sh.actions.size(), 1u);
  EXPECT_TRUE(sh.transitions.empty());
  // Without its prediction, a step waits until the command timeout.
  answerAll(p, 0.2);
  p.tick(0.64, true, false);
  EXPECT_EQ(sh.actions.size(), 1u);
  EXPECT_TRUE(p.prediction(0, 1, {0.4, 0.5, 0.6}, 0.64));
  ASSERT_EQ(sh.actions.size(), 2u);
  ASSERT_EQ(sh.transitions.size(), 1u);
  const PendingTransition& t = sh.transitions[0];
  EXPECT_EQ(t.seq, 0u);
  EXPECT_EQ(t.state.state.step, 0);
  EXPECT_EQ(t.next_state.state.step, 1);
  EXPECT_EQ(t.predicted_dv, (Dv{0.1, 0.2, 0.3}));
  EXPECT_EQ(t.next_predicted_dv, (Dv{0.4, 0.5, 0.6}));
  EXPECT_NEAR(t.true_dv[0], 0.1, 1e-12);
  EXPECT_NEAR(t.true_dv[2], -0.05, 1e-12);
  EXPECT_EQ(t.action, sh.actions[0]);
  EXPECT_DOUBLE_EQ(t.result.reward, 1.0);
  EXPECT_FALSE(t.result.terminated || t.result.truncated);
}

// rviz draws the prediction the step into a state used: it must survive the opening of the
// next state (which clears the open state's prediction).
TEST(LockstepProtocol, TheLastStepPredictionIsTheOneTheStepUsed) {
  FakeShell sh(4);
  LockstepConfig c = config();
  c.wait_for_prediction = true;
  LockstepProtocol p(c, &sh);
  p.tick(0.0, true, false);
  EXPECT_EQ(p.lastStepPrediction(), (Dv{0, 0, 0}));
  answerAll(p, 0.1);
  p.prediction(0, 0, {0.3, -0.4, 0.0}, 0.1);
  ASSERT_EQ(sh.states.size(), 2u);
  EXPECT_EQ(sh.states[1].step_prediction, (Dv{0.3, -0.4, 0.0}));
  EXPECT_NEAR(sh.states[1].step_true_dv[0], 0.1, 1e-12);
  EXPECT_EQ(p.lastStepPrediction(), (Dv{0.3, -0.4, 0.0}));
  // A reset has no step into its state.
  p.reset(nullptr, 0.2);
  EXPECT_EQ(sh.states.back().step_prediction, (Dv{0, 0, 0}));
  EXPECT_EQ(sh.states.back().step_true_dv, (Dv{0, 0, 0}));
}

TEST(LockstepProtocol, LearnerBackPressureHoldsTheStepUntilTheAck) {
  FakeShell sh(4);
  LockstepConfig c = config();
  c.learner_lag = 1;
  c.ack_timeout = 10.0;
  LockstepProtocol p(c, &sh);
  p.tick(0.0, true, true);
  answerAll(p, 0.1);  // step 0 -> 1; its transition waits for the next step
  ASSERT_EQ(sh.actions.size(), 1u);
  answerAll(p, 0.2);  // transition 0 goes out, then the learner is one behind: no step
  ASSERT_EQ(sh.transitions.size(), 1u);
  EXPECT_EQ(sh.actions.size(), 1u);
  p.tick(5.0, true, true);
  EXPECT_EQ(sh.actions.size(), 1u);
  p.acknowledged(0, 5.1);
  ASSERT_EQ(sh.actions.size(), 2u);
  EXPECT_EQ(p.stats().ack_timeouts, 0u);
  // An old acknowledgement does not count twice.
  answerAll(p, 5.2);
  EXPECT_EQ(sh.transitions.size(), 2u);
  p.acknowledged(0, 5.5);
  EXPECT_EQ(sh.actions.size(), 2u);
  // No acknowledgement for ack_timeout: it goes on and says so.
  p.tick(15.25, true, true);
  EXPECT_EQ(sh.actions.size(), 2u);
  p.tick(15.5, true, true);
  EXPECT_EQ(sh.actions.size(), 3u);
  EXPECT_EQ(p.stats().ack_timeouts, 1u);
  EXPECT_EQ(sh.count(Kind::kLearnerAckTimeout), 1);
  EXPECT_EQ(p.stats().transitions_published, 2u);
}

TEST(LockstepProtocol, ATruncatedEpisodesLastStateWaitsForItsPrediction) {
  FakeShell sh(4);
  sh.truncate_at = 3;
  LockstepConfig c = config();
  c.wait_for_prediction = true;
  LockstepProtocol p(c, &sh);
  p.tick(0.0, true, false);
  double t = 0.0;
  for (int k = 0; k < 3; ++k) {
    t += 0.01;
    p.prediction(0, k, {0.01 * k, 0, 0}, t);
    answerAll(p, t);
  }
  ASSERT_EQ(sh.actions.size(), 3u);
  EXPECT_EQ(stepOf(p), 3u);  // the last state is out, awaiting its prediction
  EXPECT_EQ(sh.transitions.size(), 2u);
  answerAll(p, t);  // the legs' answers to it are never stepped
  EXPECT_EQ(sh.actions.size(), 3u);
  p.prediction(0, 3, {0.03, -0.5, 0.25}, t + 0.01);
  ASSERT_EQ(sh.transitions.size(), 3u);
  const PendingTransition& last = sh.transitions[2];
  EXPECT_TRUE(last.result.truncated);
  EXPECT_FALSE(last.result.terminated);
  EXPECT_EQ(last.next_state.state.step, 3);
  EXPECT_EQ(last.next_predicted_dv, (Dv{0.03, -0.5, 0.25}));
  // The next episode starts at step 0 with a later stamp than the last state.
  EXPECT_EQ(p.episode(), 1u);
  ASSERT_GE(sh.states.size(), 2u);
  const PublishedState& first = sh.states.back();
  EXPECT_EQ(first.episode, 1u);
  EXPECT_EQ(first.state.step, 0);
  EXPECT_GT(first.stamp, sh.states[sh.states.size() - 2].stamp);
  ASSERT_EQ(sh.count(Kind::kEpisodeEnded), 1);
  for (const auto& e : sh.events) {
    if (e.kind != Kind::kEpisodeEnded) continue;
    EXPECT_EQ(e.episode, 0u);
    EXPECT_EQ(e.length, 3);
    EXPECT_DOUBLE_EQ(e.episode_return, 3.0);
    EXPECT_EQ(e.end, EpisodeEnd::kTruncated);
  }
}

TEST(LockstepProtocol, ATruncatedEpisodesLastPredictionTimesOut) {
  FakeShell sh(4);
  sh.truncate_at = 1;
  LockstepConfig c = config();
  c.wait_for_prediction = true;
  LockstepProtocol p(c, &sh);
  p.tick(0.0, true, false);
  p.prediction(0, 0, {0.1, 0, 0}, 0.0);
  answerAll(p, 0.25);  // the last state opens at 0.25
  p.tick(0.74, true, false);
  EXPECT_TRUE(sh.transitions.empty());
  p.tick(0.75, true, false);
  ASSERT_EQ(sh.transitions.size(), 1u);
  EXPECT_EQ(sh.transitions[0].next_predicted_dv, (Dv{0, 0, 0}));
  EXPECT_EQ(p.episode(), 1u);
}

TEST(LockstepProtocol, ATerminalTransitionGoesOutAtOnceWithoutANextPrediction) {
  FakeShell sh(4);
  sh.terminate_at = 2;
  sh.z_at_end = 1.2;
  LockstepConfig c = config();
  c.wait_for_prediction = true;
  LockstepProtocol p(c, &sh);
  p.tick(0.0, true, false);
  for (int k = 0; k < 2; ++k) {
    p.prediction(0, k, {0.5, 0.5, 0.5}, 0.1);
    answerAll(p, 0.1);
  }
  ASSERT_EQ(sh.transitions.size(), 2u);
  EXPECT_TRUE(sh.transitions[1].result.terminated);
  EXPECT_EQ(sh.transitions[1].next_predicted_dv, (Dv{0, 0, 0}));
  EXPECT_EQ(sh.transitions[1].predicted_dv, (Dv{0.5, 0.5, 0.5}));
  EXPECT_EQ(p.episode(), 1u);
  EXPECT_EQ(p.current().state.step, 0);
  ASSERT_EQ(sh.count(Kind::kEpisodeEnded), 1);
  for (const auto& e : sh.events) {
    if (e.kind != Kind::kEpisodeEnded) continue;
    EXPECT_EQ(e.end, EpisodeEnd::kAbove);
    EXPECT_EQ(e.length, 2);
    EXPECT_DOUBLE_EQ(e.episode_return, 2.0);
  }
}

TEST(LockstepProtocol, NamesHowAnEpisodeEnded) {
  for (const auto& [z, nonfinite, want] :
       {std::tuple{0.1, false, EpisodeEnd::kBelow}, std::tuple{1.5, false, EpisodeEnd::kAbove},
        std::tuple{0.5, true, EpisodeEnd::kNonFinite}}) {
    FakeShell sh(2);
    sh.terminate_at = 1;
    sh.z_at_end = z;
    sh.non_finite = nonfinite;
    LockstepProtocol p(config(2), &sh);
    p.tick(0.0, true, false);
    answerAll(p, 0.1);
    ASSERT_EQ(sh.count(Kind::kEpisodeEnded), 1);
    for (const auto& e : sh.events) {
      if (e.kind == Kind::kEpisodeEnded) {
        EXPECT_EQ(e.end, want) << agsp::sim::toString(want);
      }
    }
  }
}

TEST(LockstepProtocol, AResetSendsTheLastTransitionAsTruncated) {
  FakeShell sh(4);
  LockstepProtocol p(config(), &sh);
  p.tick(0.0, true, false);
  answerAll(p, 0.1);
  answerAll(p, 0.2);  // transition 0 out, transition 1 pending
  ASSERT_EQ(sh.transitions.size(), 1u);
  for (int i = 0; i < 2; ++i) p.command(i, 0, 2, 0.1, 0.1, 0.3);  // step 2 half answered
  ASSERT_TRUE(p.reset(nullptr, 0.4));
  ASSERT_EQ(sh.transitions.size(), 2u);
  EXPECT_TRUE(sh.transitions[1].result.truncated);
  EXPECT_EQ(sh.transitions[1].next_state.state.step, 2);
  EXPECT_EQ(sh.actions.size(), 2u);  // the interrupted step never ran
  for (const auto& e : sh.events) {
    if (e.kind == Kind::kEpisodeEnded) {
      EXPECT_EQ(e.end, EpisodeEnd::kReset);
    }
  }
  std::uint64_t seed = 42;
  ASSERT_TRUE(p.reset(&seed, 0.5));
  EXPECT_EQ(sh.seeds.back(), 42u);
  EXPECT_EQ(sh.transitions.size(), 2u);  // nothing pending any more
}

TEST(LockstepProtocol, StopsAfterMaxEpisodes) {
  FakeShell sh(2);
  sh.terminate_at = 1;
  LockstepConfig c = config(2);
  c.max_episodes = 2;
  LockstepProtocol p(c, &sh);
  p.tick(0.0, true, false);
  answerAll(p, 0.1);
  EXPECT_FALSE(p.stopped());
  answerAll(p, 0.2);
  EXPECT_TRUE(p.stopped());
  EXPECT_EQ(sh.count(Kind::kStopped), 1);
  EXPECT_EQ(sh.count(Kind::kEpisodeEnded), 2);
  EXPECT_FALSE(p.reset(nullptr, 0.3));
  const std::size_t n = sh.actions.size();
  answerAll(p, 0.4);
  p.tick(5.0, true, false);
  EXPECT_EQ(sh.actions.size(), n);
}

TEST(LockstepProtocol, AFailedStepStartsANewEpisode) {
  FakeShell sh(2);
  LockstepProtocol p(config(2), &sh);
  p.tick(0.0, true, false);
  sh.throw_next = true;
  answerAll(p, 0.1);
  EXPECT_EQ(sh.count(Kind::kStepFailed), 1);
  EXPECT_EQ(p.episode(), 1u);
  EXPECT_EQ(p.current().state.step, 0);
  EXPECT_TRUE(sh.transitions.empty());
  ASSERT_EQ(sh.states.size(), 2u);
  EXPECT_GT(sh.states[1].stamp, sh.states[0].stamp);
}

TEST(LockstepProtocol, StampsIncreaseOverEveryKindOfEpisodeEnd) {
  FakeShell sh(2);
  sh.truncate_at = 2;
  LockstepConfig c = config(2);
  c.wait_for_prediction = true;
  LockstepProtocol p(c, &sh);
  p.tick(0.0, true, false);
  double t = 0.0;
  for (int k = 0; k < 12; ++k) {
    t += 0.01;
    if (k % 5 == 4) p.reset(nullptr, t);
    p.prediction(p.current().episode, stepOf(p), {0, 0, 0}, t);
    answerAll(p, t);
  }
  ASSERT_GT(sh.states.size(), 10u);
  for (std::size_t i = 1; i < sh.states.size(); ++i)
    EXPECT_GT(sh.states[i].stamp, sh.states[i - 1].stamp) << i;
}

TEST(LockstepProtocol, FreeModeStepsWithTheLatestCommands) {
  FakeShell sh(2);
  LockstepConfig c = config(2);
  c.lockstep = false;
  c.command_timeout = 0.5;
  LockstepProtocol p(c, &sh);
  p.tick(0.0, false, false);  // free mode does not wait for the controllers
  ASSERT_TRUE(p.started());
  EXPECT_EQ(p.command(0, 99, 99, 0.5, 2.0, 0.01), CommandVerdict::kAccepted);  // any step
  EXPECT_EQ(p.command(1, 0, 0, 0.1, 0.2, 0.01), CommandVerdict::kAccepted);
  EXPECT_TRUE(sh.actions.empty());  // commands do not step; ticks do
  p.tick(0.05, false, false);
  ASSERT_EQ(sh.actions.size(), 1u);
  EXPECT_EQ(sh.actions[0], (std::vector<double>{0.5, 1.0, 0.1, 0.2}));
  p.tick(0.10, false, false);  // the transition of the first tick goes out with the second
  EXPECT_EQ(sh.transitions.size(), 1u);
  EXPECT_EQ(sh.actions[1], sh.actions[0]);
  EXPECT_EQ(p.command(1, 0, 0, kNaN, 0.2, 0.2), CommandVerdict::kNonFinite);
  p.tick(0.25, false, false);
  EXPECT_EQ(sh.actions.back(), (std::vector<double>{0.5, 1.0, 0.0, 0.0}));
  EXPECT_EQ(p.stats().zero_torque_commands, 0u);
}

TEST(LockstepProtocol, FreeModeReportsASilentLegOnceAndItsReturnOnce) {
  FakeShell sh(2);
  LockstepConfig c = config(2);
  c.lockstep = false;
  LockstepProtocol p(c, &sh);
  p.tick(0.0, false, false);
  // Legs that never commanded are zero torque but not "stopped".
  EXPECT_EQ(p.stats().zero_torque_commands, 0u);
  p.tick(0.05, false, false);
  EXPECT_EQ(p.stats().zero_torque_commands, 2u);
  EXPECT_EQ(sh.count(Kind::kLegSilent), 0);
  p.command(0, 0, 0, 0.3, 0.3, 0.1);
  p.command(1, 0, 0, 0.3, 0.3, 0.1);
  for (double t = 0.15; t < 0.6; t += 0.05) {
    p.command(0, 0, 0, 0.3, 0.3, t);
    p.tick(t, false, false);
  }
  EXPECT_EQ(sh.count(Kind::kLegSilent), 0);
  for (double t = 0.65; t < 2.0; t += 0.05) {
    p.command(0, 0, 0, 0.3, 0.3, t);
    p.tick(t, false, false);
  }
  ASSERT_EQ(sh.count(Kind::kLegSilent), 1);
  EXPECT_EQ(sh.actions.back(), (std::vector<double>{0.3, 0.3, 0.0, 0.0}));
  p.command(1, 0, 0, -0.3, -0.3, 2.0);
  EXPECT_EQ(sh.count(Kind::kLegBack), 1);
  p.command(1, 0, 0, -0.3, -0.3, 2.01);
  EXPECT_EQ(sh.count(Kind::kLegBack), 1);
  p.tick(2.05, false, false);
  EXPECT_EQ(sh.actions.back(), (std::vector<double>{0.3, 0.3, -0.3, -0.3}));
  for (const auto& e : sh.events) {
    if (e.kind == Kind::kLegSilent || e.kind == Kind::kLegBack) {
      EXPECT_EQ(e.leg, 1);
    }
  }
}

// A disabled leg (a dead module) gives no torque from disabled_from_step on: its commands are
// ignored and nothing waits for it, also when its controller never runs.
TEST(LockstepProtocol, ADisabledLegGivesNoTorqueAndNothingWaitsForIt) {
  FakeShell sh(4);
  LockstepConfig c = config();
  c.disabled_legs = {2};
  c.disabled_from_step = 2;
  LockstepProtocol p(c, &sh);
  p.tick(0.0, true, false);
  answerAll(p, 0.1, 0.5);  // steps 0 and 1: leg 2 acts as any other
  answerAll(p, 0.2, 0.5);
  ASSERT_EQ(sh.actions.size(), 2u);
  EXPECT_EQ(sh.actions[1][4], 0.5);
  // From step 2 its command is ignored and the others' answers step at once.
  EXPECT_EQ(p.command(2, 0, 2, 0.9, 0.9, 0.3), CommandVerdict::kDisabled);
  for (int i : {0, 1, 3}) p.command(i, 0, 2, 0.5, -0.5, 0.3);
  ASSERT_EQ(sh.actions.size(), 3u);
  EXPECT_EQ(sh.actions[2], (std::vector<double>{0.5, -0.5, 0.5, -0.5, 0.0, 0.0, 0.5, -0.5}));
  EXPECT_EQ(p.stats().zero_torque_commands, 0u);  // not a missing command
  EXPECT_EQ(p.stats().rejected_commands, 0u);
  EXPECT_EQ(sh.count(Kind::kMissingCommands), 0);
  // Disabled from the first step: the episode starts without that leg's controller.
  FakeShell sh2(4);
  c.disabled_from_step = 0;
  LockstepProtocol q(c, &sh2);
  q.tick(0.0, true, false);
  for (int i : {0, 1, 3}) q.command(i, 0, 0, 0.2, 0.2, 0.1);
  ASSERT_EQ(sh2.actions.size(), 1u);
  EXPECT_EQ(sh2.resends, 0);
  EXPECT_EQ(sh2.actions[0][4], 0.0);
  EXPECT_FALSE(q.waitingForControllers());
  // Free mode: zero torque for it, not counted as a silent leg.
  FakeShell sh3(4);
  c.lockstep = false;
  LockstepProtocol f(c, &sh3);
  f.tick(0.0, false, false);
  for (int i = 0; i < 4; ++i) f.command(i, 0, 0, 0.3, 0.3, 0.01);
  f.tick(0.05, false, false);
  ASSERT_EQ(sh3.actions.size(), 1u);
  EXPECT_EQ(sh3.actions[0], (std::vector<double>{0.3, 0.3, 0.3, 0.3, 0.0, 0.0, 0.3, 0.3}));
  EXPECT_EQ(f.stats().zero_torque_commands, 0u);
}

TEST(LockstepProtocol, RefusesABadConfig) {
  FakeShell sh(4);
  LockstepConfig c = config();
  c.legs = 0;
  EXPECT_THROW(LockstepProtocol(c, &sh), std::invalid_argument);
  c = config();
  c.command_timeout = 0.0;
  EXPECT_THROW(LockstepProtocol(c, &sh), std::invalid_argument);
  c = config();
  c.dt = -1;
  EXPECT_THROW(LockstepProtocol(c, &sh), std::invalid_argument);
  EXPECT_THROW(LockstepProtocol(config(), nullptr), std::invalid_argument);
  for (const std::vector<int>& bad : {std::vector<int>{4}, std::vector<int>{-1},
                                      std::vector<int>{1, 1}, std::vector<int>{0, 1, 2, 3}}) {
    c = config();
    c.disabled_legs = bad;
    EXPECT_THROW(LockstepProtocol(c, &sh), std::invalid_argument);
  }
}

// The core library must stay ROS-free: no ROS library among its dependencies.
TEST(SimCore, LinksNoRosLibrary) {
  FILE* f = popen("ldd " AGSP_SIM_CORE_LIB, "r");
  ASSERT_NE(f, nullptr);
  std::string out;
  char buf[512];
  while (fgets(buf, sizeof(buf), f)) out += buf;
  ASSERT_EQ(pclose(f), 0) << out;
  EXPECT_NE(out.find("libmujoco"), std::string::npos) << out;
  for (const char* lib : {"libroscpp", "librosconsole", "librostime", "libcpp_common", "libnodelet",
                          "libtf2", "libxmlrpcpp"})
    EXPECT_EQ(out.find(lib), std::string::npos) << lib << " in\n" << out;
}

}  // namespace
