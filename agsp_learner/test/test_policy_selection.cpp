#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "agsp_learner/policy_selection.h"

using agsp::learner::PolicySelection;
using O = PolicySelection::Outcome;

TEST(PolicySelection, OneEpisodeRoundsSelectEveryEpisodeAtOrAboveTheBar) {
  PolicySelection p(3, 10000);
  EXPECT_EQ(p.roundEpisodes(), 1);
  EXPECT_EQ(p.endEpisode(500, 1000), O::kSelected);  // the first round always sets the bar
  EXPECT_EQ(p.bar(), 500);
  EXPECT_EQ(p.endEpisode(400, 2000), O::kRejected);
  EXPECT_EQ(p.bar(), 500);
  EXPECT_EQ(p.endEpisode(500, 3000), O::kSelected);  // equal to the bar is no worse
  EXPECT_EQ(p.endEpisode(900, 4000), O::kSelected);
  EXPECT_EQ(p.bar(), 900);
}

TEST(PolicySelection, LateRoundsNeedEveryEpisodeAboveTheLoweredBar) {
  PolicySelection p(3, 5000);
  EXPECT_EQ(p.endEpisode(1000, 6000), O::kSelected);
  // The switch comes at the end of the round that reaches late_from: bar 1000 -> 900.
  EXPECT_EQ(p.roundEpisodes(), 3);
  EXPECT_DOUBLE_EQ(p.bar(), 900);
  EXPECT_EQ(p.endEpisode(950, 7000), O::kContinue);
  EXPECT_EQ(p.endEpisode(2000, 8000), O::kContinue);
  EXPECT_EQ(p.episodesInRound(), 2);
  EXPECT_EQ(p.endEpisode(920, 9000), O::kSelected);  // the round's worst, 920, is the new bar
  EXPECT_DOUBLE_EQ(p.bar(), 920);
  EXPECT_EQ(p.endEpisode(1500, 10000), O::kContinue);
  EXPECT_EQ(p.endEpisode(100, 11000), O::kRejected);  // one bad episode ends the round early
  EXPECT_EQ(p.episodesInRound(), 0);
  EXPECT_DOUBLE_EQ(p.bar(), 920);
}

TEST(PolicySelection, TheLoweredBarIsSignSafe) {
  PolicySelection p(2, 0);
  EXPECT_EQ(p.endEpisode(-200, 100), O::kSelected);
  EXPECT_DOUBLE_EQ(p.bar(), -220);  // lowered, not raised (0.9 * -200 would be -180)
}

TEST(PolicySelection, SaveAndLoadContinueTheRound) {
  PolicySelection a(4, 0), b(4, 0);
  a.endEpisode(800, 100);
  a.endEpisode(900, 200);
  a.endEpisode(750, 300);
  std::stringstream dump;
  a.save(dump);
  b.load(dump);
  EXPECT_EQ(b.episodesInRound(), a.episodesInRound());
  EXPECT_EQ(b.bar(), a.bar());
  EXPECT_EQ(a.endEpisode(760, 400), b.endEpisode(760, 400));
  EXPECT_EQ(a.endEpisode(700, 500), b.endEpisode(700, 500));
  EXPECT_EQ(a.bar(), b.bar());
  std::stringstream cut(dump.str().substr(0, 6));
  EXPECT_THROW(b.load(cut), std::runtime_error);
  EXPECT_THROW(PolicySelection(0, 0), std::invalid_argument);
}
