#include <gtest/gtest.h>

#include "agsp_predictor/naive_predictors.h"

using agsp::predictor::NaivePredictor;

TEST(NaivePredictor, ZeroAlwaysPredictsNoChange) {
  NaivePredictor p(NaivePredictor::Kind::kZero);
  p.observe({1, 2, 3});
  p.observe({4, 6, 8});
  const auto dv = p.predict();
  EXPECT_EQ(dv[0], 0.0);
  EXPECT_EQ(dv[1], 0.0);
  EXPECT_EQ(dv[2], 0.0);
}

TEST(NaivePredictor, LastRepeatsTheLastObservedChange) {
  NaivePredictor p(NaivePredictor::Kind::kLast);
  p.observe({1, 2, 3});
  EXPECT_EQ(p.predict()[0], 0.0);  // one velocity: no change seen yet
  p.observe({4, 6, 8});
  auto dv = p.predict();
  EXPECT_DOUBLE_EQ(dv[0], 3.0);
  EXPECT_DOUBLE_EQ(dv[1], 4.0);
  EXPECT_DOUBLE_EQ(dv[2], 5.0);
  p.reset();
  p.observe({9, 9, 9});
  EXPECT_EQ(p.predict()[0], 0.0);  // history forgotten
}
