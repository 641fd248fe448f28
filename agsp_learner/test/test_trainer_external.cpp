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

// Steps simulated elsewhere (the ROS learner's path): storage, episodes, gaps and resume.
namespace {

struct ExternalRun {
  agsp::sim::AntEnv env;
  std::mt19937_64 rng{11};
  std::vector<double> a;
  explicit ExternalRun(const TrainConfig& c)
      : env([&] {
          agsp::sim::AntEnvConfig e;
          e.model.legs = c.legs;
          e.max_steps = c.max_episode_steps;
          return e;
        }()),
        a(env.actionDim()) {}
  // One random step fed to the trainer; returns the reward.
  double step(Trainer* t, int env_id = 0) {
    if (env.done() || env.state().step == 0) env.reset(rng());
    const agsp::sim::AntState before = env.state();
    std::uniform_real_distribution<double> u(-0.3, 0.3);  // gentle: episodes do not end by falling
    for (double& v : a) v = u(rng);
    const agsp::sim::StepResult r = env.step(a);
    const double dv[3] = {0.01, 0.0, -0.01};
    t->addStep(env_id, before, dv, a.data(), env.state(), dv, r);
    return r.reward;
  }
};

// Episode `row` of a run's metrics.csv (1 = the first): its length and return.
std::pair<long, double> episodeLengthAndReturn(const std::string& dir, std::size_t row) {
  const auto rows = lines(dir + "/metrics.csv");
  if (rows.size() <= row) return {-1, 0.0};
  std::stringstream in(rows[row]);
  std::string ep, steps, ret;
  std::getline(in, ep, ',');
  std::getline(in, steps, ',');
  std::getline(in, ret, ',');
  return {std::stol(steps), std::stod(ret)};
}

}  // namespace

TEST(TrainerExternal, LearnsFromFedStepsAndCountsEpisodes) {
  TrainConfig c = small();
  c.steps = 400;
  c.max_episode_steps = 100;
  const std::string dir = freshDir("external");
  Trainer t(c, dir, false, nullptr);
  ExternalRun run(c);
  run.env.reset(5);
  double first_return = 0;
  for (int k = 0; k < 400; ++k) {
    const bool in_first = k < 100;
    const double r = run.step(&t);
    if (in_first) first_return += r;
  }
  EXPECT_TRUE(t.finished());
  EXPECT_EQ(t.envSteps(), 400);
  EXPECT_GT(t.updates(), 0);
  EXPECT_TRUE(std::isfinite(t.lastCriticLoss()));
  // First episode: 100 steps unless it fell earlier; its return is the sum of the fed rewards.
  const auto [length, ret] = episodeLengthAndReturn(dir, 1);
  ASSERT_GT(length, 0);
  if (length == 100) {
    EXPECT_NEAR(ret, first_return, 1e-4);
  }
  EXPECT_TRUE(fs::exists(dir + "/policy.json"));  // exported at the last step
  EXPECT_TRUE(fs::exists(dir + "/checkpoint.bin"));
  EXPECT_THROW(run.step(&t), std::logic_error);
}

TEST(TrainerExternal, ADivergedStepReachesNeitherTheCriticNorThePredictor) {
  TrainConfig c = small();
  c.method = "agsp";
  c.steps = 360;
  c.max_episode_steps = 1000;
  c.predictor_interval = 40;
  Trainer t(c, freshDir("external_diverged"), false, nullptr);
  ExternalRun run(c);
  run.env.reset(5);
  for (int k = 0; k < 30; ++k) run.step(&t);
  // MuJoCo diverged on this step: the env reports it and terminates, the next state holds NaN.
  const agsp::sim::AntState before = run.env.state();
  agsp::sim::StepResult r = run.env.step(std::vector<double>(run.env.actionDim(), 0.1));
  agsp::sim::AntState next = run.env.state();
  next.linear_velocity[0] = std::numeric_limits<double>::quiet_NaN();
  next.hip_velocity[1] = std::numeric_limits<double>::infinity();
  r.non_finite = r.terminated = true;
  r.truncated = false;
  r.forward = r.contact = 0;
  r.reward = r.healthy - r.ctrl;
  const std::vector<double> a(run.env.actionDim(), 0.1);
  const double dv[3] = {0.01, 0.0, -0.01};
  t.addStep(0, before, dv, a.data(), next, dv, r);
  EXPECT_EQ(t.episodes(), 1);
  // Every later minibatch may sample the terminal row, every predictor training the statistics.
  while (!t.finished()) run.step(&t);
  EXPECT_GT(t.updates(), 100);
  EXPECT_TRUE(std::isfinite(t.lastCriticLoss())) << t.lastCriticLoss();
  EXPECT_TRUE(std::isfinite(t.lastActorLoss())) << t.lastActorLoss();
  ASSERT_NE(t.predictor(), nullptr);
  EXPECT_GT(t.predictor()->updates(), 0);
  EXPECT_TRUE(std::isfinite(t.predictor()->lastLoss())) << t.predictor()->lastLoss();
}

TEST(TrainerExternal, AnEpisodeJoinedLateCountsOnlyItsFedSteps) {
  // A learner that joins a sim's episode late (after a gap or a resume) sums the rewards of the
  // steps it is fed: its metrics row must give that many steps, not the env step it ended at.
  TrainConfig c = small();
  c.steps = 400;
  c.max_episode_steps = 100;
  const std::string dir = freshDir("external_late");
  Trainer t(c, dir, false, nullptr);
  ExternalRun run(c);
  run.env.reset(5);
  const std::vector<double> zero(run.env.actionDim(), 0.0);
  for (int k = 0; k < 60; ++k) run.env.step(zero);
  ASSERT_FALSE(run.env.done());
  int fed = 0;
  while (!run.env.done()) {
    run.step(&t);
    ++fed;
  }
  const auto rows = lines(dir + "/metrics.csv");
  ASSERT_EQ(rows.size(), 2u);
  std::stringstream row(rows[1]);
  std::string field;
  for (int k = 0; k < 4; ++k) std::getline(row, field, ',');  // episode, env_steps, return, length
  EXPECT_EQ(std::stoi(field), fed) << rows[1];
  EXPECT_LE(fed, 40);
}

TEST(TrainerExternal, AGapStartsANewEpisodeAndResumeContinues) {
  TrainConfig c = small();
  c.method = "agsp";
  c.steps = 300;
  c.max_episode_steps = 1000;
  c.predictor_interval = 50;
  const std::string dir = freshDir("external_gap");
  {
    std::ostringstream log;
    Trainer t(c, dir, false, &log);
    ExternalRun run(c);
    run.env.reset(5);
    for (int k = 0; k < 50; ++k) run.step(&t);
    // Skip ten steps of the episode (lost messages): the trainer must not glue the windows.
    std::vector<double> zero(run.env.actionDim(), 0.0);
    for (int k = 0; k < 10; ++k) run.env.step(zero);
    for (int k = 0; k < 100; ++k) run.step(&t);
    EXPECT_EQ(t.envSteps(), 150);
    EXPECT_NE(log.str().find("expected step 50, got 60"), std::string::npos) << log.str();
    EXPECT_EQ(t.inputCursor(), 150);  // never set: the steps learned from
    t.setInputCursor(163);            // e.g. bag messages read, 13 of them rejected
    t.checkpointNow();
  }
  c.steps = 300;
  Trainer resumed(c, dir, true, nullptr);
  EXPECT_EQ(resumed.envSteps(), 150);
  EXPECT_EQ(resumed.inputCursor(), 163);
  ExternalRun run(c);
  run.env.reset(9);
  for (int k = 0; k < 150; ++k) run.step(&resumed);
  EXPECT_TRUE(resumed.finished());
  ASSERT_NE(resumed.predictor(), nullptr);
  EXPECT_GT(resumed.predictor()->updates(), 0);
}

// Diverged learning (here rewards so large that the critic's loss overflows) stops the run at
// once with an error naming the cause; the last checkpoint, written while everything was
// finite, stays as it was and resumes.
TEST(TrainerExternal, DivergedLearningStopsAndKeepsTheLastCheckpoint) {
  TrainConfig c = small();
  c.steps = 1200;
  const std::string dir = freshDir("external_diverged");
  ExternalRun run(c);
  run.env.reset(5);
  std::string checkpoint;
  {
    Trainer t(c, dir, false, nullptr);
    for (int k = 0; k < 300; ++k) run.step(&t);  // checkpoint at 300
    checkpoint = fileBytes(dir + "/checkpoint.bin");
    ASSERT_FALSE(checkpoint.empty());
    std::string why;
    int fed = 0;
    try {
      for (; fed < 600; ++fed) {
        if (run.env.done() || run.env.state().step == 0) run.env.reset(run.rng());
        const agsp::sim::AntState before = run.env.state();
        agsp::sim::StepResult r = run.env.step(run.a);
        r.reward = 3e38;  // finite, but its square is not
        const double dv[3] = {0, 0, 0};
        t.addStep(0, before, dv, run.a.data(), run.env.state(), dv, r);
      }
    } catch (const std::runtime_error& e) {
      why = e.what();
    }
    EXPECT_LT(fed, 600) << "the run went on with a non-finite critic loss";
    EXPECT_NE(why.find("critic loss is not finite"), std::string::npos) << why;
  }
  EXPECT_EQ(fileBytes(dir + "/checkpoint.bin"), checkpoint);
  Trainer resumed(c, dir, true, nullptr);
  EXPECT_EQ(resumed.envSteps(), 300);
  EXPECT_TRUE(resumed.td3().finite());
}

// The termination penalty is the learner's (Td3's targets): the buffer and the episode's return
// in metrics.csv keep the env's rewards. With a rate target it adapts after every training
// episode by lr * (terminated - target), floored at 0.
TEST(TrainerExternal, TheTerminationPenaltyIsTheLearnersAndAdapts) {
  for (const bool adaptive : {false, true}) {
    TrainConfig c = small();
    c.warmup_steps = 0;  // every episode counts for the adaptive penalty
    c.termination_penalty = 50;
    if (adaptive) {
      c.termination_rate_target = 0.25;
      c.termination_penalty_lr = 4;
    }
    const std::string dir = freshDir(adaptive ? "termination_penalty_adaptive" : "termination_penalty");
    Trainer t(c, dir, false, nullptr);
    ExternalRun run(c);
    run.env.reset(5);
    const int legs = c.legs;
    std::vector<double> fed;
    double first_return = 0;
    for (int k = 0; k < 30; ++k) {
      const agsp::sim::AntState before = run.env.state();
      for (double& v : run.a) v = 0.1;
      agsp::sim::StepResult r = run.env.step(run.a);
      ASSERT_FALSE(r.terminated);
      if (k == 9) {  // this step ends the episode, as a bound above the range would
        r.terminated = true;
        r.cause = agsp::sim::EndCause::kAboveRange;
      }
      if (k == 19) r.truncated = true;  // the second episode runs out of time
      const double dv[3] = {0, 0, 0};
      t.addStep(0, before, dv, run.a.data(), run.env.state(), dv, r);
      fed.push_back(r.reward);
      if (k <= 9) first_return += r.reward;
      if (k == 9 || k == 19) run.env.reset(6 + k);
      // 50 -> +4 * 0.75 after the terminated episode -> -4 * 0.25 after the truncated one.
      const double want = !adaptive || k < 9 ? 50.0 : k < 19 ? 53.0 : 52.0;
      EXPECT_DOUBLE_EQ(t.td3().terminationPenalty(), want) << k;
    }
    const auto& b = t.replay();
    ASSERT_EQ(b.size(), 30 * legs);
    for (int k = 0; k < 30; ++k) {
      for (int l = 0; l < legs; ++l) {
        EXPECT_EQ(b.reward(k * legs + l), static_cast<float>(fed[k])) << k;
        EXPECT_EQ(b.notDone(k * legs + l), k == 9 ? 0.0f : 1.0f) << k;
      }
    }
    const auto [length, ret] = episodeLengthAndReturn(dir, 1);
    EXPECT_EQ(length, 10);
    EXPECT_NEAR(ret, first_return, 1e-5);
  }
}
