#include <gtest/gtest.h>

#include "agsp_learner/recent_rate.h"

using agsp::learner::RecentRate;

// A fast start (the warm-up) does not inflate the rate once it is older than the window.
TEST(RecentRate, AveragesOverTheRecentWindowOnly) {
  RecentRate r(60.0);
  EXPECT_EQ(r.rate(), 0.0);
  r.add(0.0, 0.0);
  EXPECT_EQ(r.rate(), 0.0);
  r.add(10.0, 10000.0);  // 1000 steps/s warm-up
  EXPECT_DOUBLE_EQ(r.rate(), 1000.0);
  for (int k = 1; k <= 30; ++k) r.add(10.0 + 10.0 * k, 10000.0 + 400.0 * k);  // then 40 steps/s
  EXPECT_NEAR(r.rate(), 40.0, 1e-9);
  // The same time twice: no division by zero.
  RecentRate same(60.0);
  same.add(5.0, 1.0);
  same.add(5.0, 2.0);
  EXPECT_EQ(same.rate(), 0.0);
}
