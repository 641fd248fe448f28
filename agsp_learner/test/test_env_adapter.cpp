#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "agsp_learner/env_adapter.h"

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

