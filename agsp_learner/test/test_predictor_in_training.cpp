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

#include "agsp_predictor/dv_predictor.h"

// The thesis's schedule: exactly predictor_updates updates after every predictor_interval
// policy learning steps (learning starts after the warm-up), none in between.
TEST(Trainer, PredictorTrainsOnSchedule) {
  TrainConfig c = small();
  c.method = "agsp";
  c.steps = 900;  // 700 learning steps after the 200-step warm-up
  c.predictor_interval = 200;
  c.predictor_updates = 7;
  Trainer t(c, freshDir("schedule"), false, nullptr);
  t.stopAfter(399);  // 199 learning steps: not trained yet
  t.run();
  ASSERT_NE(t.predictor(), nullptr);
  EXPECT_FALSE(t.predictor()->ready());
  EXPECT_EQ(t.predictor()->updates(), 0);
  t.stopAfter(1);  // the 200th learning step
  t.run();
  EXPECT_TRUE(t.predictor()->ready());
  EXPECT_EQ(t.predictor()->updates(), 7);
  t.stopAfter(1000);
  t.run();  // learning steps 201..700: trainings at 400 and 600
  EXPECT_EQ(t.predictor()->updates(), 21);
}


// A prediction that is not finite (here a linear model on a finite but huge window; in training
// only diverged weights) must stop the run, not enter every module's observation and the replay
// buffer as NaN.
TEST(DvPredictor, NonFinitePredictionIsAnError) {
  TrainConfig c = small();
  c.method = "agsp";
  c.predictor = "kalman";
  c.predictor_interval = 10;
  const int token_dim = 4, window = token_dim * c.agsp_seq_len;
  auto owned = agsp::predictor::makePredictor(agsp::learner::predictorConfig(c), token_dim);
  agsp::predictor::DvPredictor& g = *owned;
  std::mt19937 rng(3);
  std::normal_distribution<float> n(0.0f, 1.0f);
  std::vector<float> w(window), y(3);
  for (int i = 0; i < 200; ++i) {
    for (float& v : w) v = n(rng);
    for (int k = 0; k < 3; ++k) y[k] = 2.0f * w[k] + 1.5f * w[window - 1 - k];
    g.observeToken(w.data());
    g.addPair(w.data(), y.data());
  }
  for (int i = 0; i < c.predictor_interval; ++i) g.learningStep();
  ASSERT_TRUE(g.ready());
  float dv[3];
  g.predict(w.data(), dv);  // an ordinary window predicts
  for (float v : dv) EXPECT_TRUE(std::isfinite(v));
  std::vector<float> huge(window, 3e38f);
  try {
    g.predict(huge.data(), dv);
    ADD_FAILURE() << "a non-finite prediction was returned: " << dv[0] << " " << dv[1] << " "
                  << dv[2];
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("non-finite dV"), std::string::npos) << e.what();
  }
}
