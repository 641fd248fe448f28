#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <utility>

#include "agsp_leg_controller/command_timing.h"

using Timing = agsp::leg_controller::CommandTiming<std::shared_ptr<int>>;

namespace {
std::shared_ptr<int> state(int step) { return std::make_shared<int>(step); }
}  // namespace

// A state waits for its prediction up to prediction_timeout, then is answered with zeros once.
TEST(CommandTiming, AStateWaitsForItsPredictionThenActsWithZeros) {
  Timing t(0.05, 0.5, true, 0.0);
  t.heard(1.0);
  t.wait(state(1), 1.0);
  EXPECT_FALSE(t.tick(1.04).prediction_late);
  const auto late = t.tick(1.06);
  EXPECT_TRUE(late.prediction_late);
  EXPECT_FALSE(late.watchdog);
  ASSERT_TRUE(t.pending());
  EXPECT_EQ(*t.pending(), 1);
  t.drop();  // the caller answered it
  EXPECT_FALSE(t.tick(1.07).prediction_late);
}

// A newer state replaces the waiting one, but the wait keeps running from the first: states
// faster than the timeout with a silent predictor still get answers.
TEST(CommandTiming, TheWaitRunsFromTheFirstUnansweredState) {
  Timing t(0.05, 0.5, true, 0.0);
  for (int k = 0; k < 5; ++k) {
    const double now = 0.02 * k;
    t.heard(now);
    t.wait(state(k), now);
    if (k < 3) EXPECT_FALSE(t.tick(now).prediction_late) << k;
  }
  EXPECT_TRUE(t.tick(0.08).prediction_late);  // 0.08 s after state 0, 0 s after state 4
  EXPECT_EQ(*t.pending(), 4);
  t.drop();
  t.heard(0.1);
  t.wait(state(5), 0.1);  // a fresh wait after an answer
  EXPECT_FALSE(t.tick(0.14).prediction_late);
  EXPECT_TRUE(t.tick(0.16).prediction_late);
}

// No state for watchdog_timeout: zero torque on every tick, reported once per silence, and a
// state the watchdog caught is dropped, never answered late.
TEST(CommandTiming, TheWatchdogTripsOncePerSilenceAndDropsTheWaitingState) {
  Timing t(0.05, 0.5, true, 0.0);
  t.heard(0.0);
  t.wait(state(7), 0.0);
  // The timer starved past both timeouts: the watchdog wins.
  const auto first = t.tick(0.6);
  EXPECT_TRUE(first.watchdog);
  EXPECT_TRUE(first.tripped_now);
  EXPECT_FALSE(first.prediction_late);
  EXPECT_FALSE(t.pending());
  const auto again = t.tick(0.7);
  EXPECT_TRUE(again.watchdog);
  EXPECT_FALSE(again.tripped_now);
  EXPECT_TRUE(t.tripped());
  t.heard(0.8);
  EXPECT_FALSE(t.tripped());
  EXPECT_FALSE(t.tick(1.29).watchdog);
  const auto later = t.tick(1.31);
  EXPECT_TRUE(later.watchdog);
  EXPECT_TRUE(later.tripped_now);
}

TEST(CommandTiming, TimeoutsAreChecked) {
  const double nan = std::nan(""), inf = INFINITY;
  for (const auto& [p, w] :
       {std::pair<double, double>{0.0, 0.5}, {0.05, 0.0}, {nan, 0.5}, {0.05, inf}, {-1.0, 0.5}}) {
    EXPECT_THROW(Timing(p, w, false, 0.0), std::invalid_argument) << p << " " << w;
  }
  EXPECT_THROW(Timing(0.5, 0.5, true, 0.0), std::invalid_argument);
  EXPECT_THROW(Timing(0.6, 0.5, true, 0.0), std::invalid_argument);
  EXPECT_NO_THROW(Timing(0.6, 0.5, false, 0.0));  // no prediction to wait for
}

// A prediction that comes after the watchdog time (the queue starved before the timer could
// trip) does not answer its state either; within the time it does.
TEST(CommandTiming, APredictionAfterTheWatchdogTimeAnswersNothing) {
  Timing t(0.05, 0.5, true, 0.0);
  t.heard(1.0);
  t.wait(state(3), 1.0);
  EXPECT_FALSE(t.dropIfStale(1.4));
  ASSERT_TRUE(t.pending());
  EXPECT_TRUE(t.dropIfStale(1.51));
  EXPECT_FALSE(t.pending());
  EXPECT_FALSE(t.dropIfStale(1.6));  // nothing left to drop
}
