#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "agsp_learner/n_step.h"
#include "agsp_learner/replay_buffer.h"

using agsp::learner::ReplayBuffer;

namespace {
void addValue(ReplayBuffer& b, float v, bool terminal = false) {
  std::vector<float> o(b.obsDim(), v), a(b.actDim(), -v), n(b.obsDim(), v + 0.5f);
  b.addRows(1, o.data(), a.data(), v, n.data(), terminal);
}
}  // namespace

TEST(ReplayBuffer, WrapsAroundOverwritingTheOldest) {
  ReplayBuffer b(5, 3, 2);
  for (int i = 0; i < 7; ++i) addValue(b, static_cast<float>(i), i == 6);
  EXPECT_EQ(b.size(), 5);
  EXPECT_EQ(b.next(), 2);
  EXPECT_EQ(b.obsRow(0)[0], 5.0f);  // slots 0, 1 overwritten by rows 5, 6
  EXPECT_EQ(b.obsRow(1)[2], 6.0f);
  EXPECT_EQ(b.obsRow(2)[0], 2.0f);
  EXPECT_EQ(b.actRow(1)[1], -6.0f);
  EXPECT_EQ(b.notDone(1), 0.0f);  // terminal
  EXPECT_EQ(b.notDone(0), 1.0f);
  EXPECT_THROW(ReplayBuffer(0, 3, 2), std::invalid_argument);
}

TEST(ReplayBuffer, PoolsAllLegsOfAStepWithTheSharedReward) {
  const int legs = 8, obs = 46;
  ReplayBuffer b(100, obs, 2);
  std::vector<float> o(legs * obs), a(legs * 2), n(legs * obs);
  for (int l = 0; l < legs; ++l) {
    o[l * obs] = static_cast<float>(l);
    n[l * obs] = static_cast<float>(10 + l);
    a[2 * l + 1] = static_cast<float>(-l);
  }
  b.addRows(legs, o.data(), a.data(), 2.5f, n.data(), true);
  ASSERT_EQ(b.size(), legs);
  for (int l = 0; l < legs; ++l) {
    EXPECT_EQ(b.obsRow(l)[0], l);
    EXPECT_EQ(b.actRow(l)[1], -l);
    EXPECT_EQ(b.reward(l), 2.5f);
    EXPECT_EQ(b.notDone(l), 0.0f);
  }
}

TEST(ReplayBuffer, SamplesUniformly) {
  const int n = 20, draws = 200000;
  ReplayBuffer b(n, 1, 1);
  for (int i = 0; i < n; ++i) addValue(b, static_cast<float>(i));
  std::mt19937_64 rng(1);
  std::vector<float> o(100), a(100), r(100), no(100), d(100);
  std::vector<int> count(n, 0);
  for (int k = 0; k < draws / 100; ++k) {
    b.sample(100, rng, o.data(), a.data(), r.data(), no.data(), d.data());
    for (int i = 0; i < 100; ++i) {
      ASSERT_EQ(no[i], o[i] + 0.5f);  // rows stay intact
      ++count[static_cast<int>(o[i])];
    }
  }
  // Chi-square with 19 degrees of freedom: 43.8 is the 0.999 quantile.
  const double expected = static_cast<double>(draws) / n;
  double chi2 = 0;
  for (int c : count) chi2 += (c - expected) * (c - expected) / expected;
  EXPECT_LT(chi2, 43.8);
}

TEST(ReplayBuffer, SaveLoadRoundTrip) {
  ReplayBuffer a(10, 2, 1), b(10, 2, 1), other(10, 3, 1);
  for (int i = 0; i < 13; ++i) addValue(a, static_cast<float>(i), i % 4 == 0);
  std::stringstream s;
  a.save(s);
  b.load(s);
  EXPECT_EQ(b.size(), a.size());
  EXPECT_EQ(b.next(), a.next());
  for (int i = 0; i < a.size(); ++i) {
    EXPECT_EQ(b.obsRow(i)[1], a.obsRow(i)[1]);
    EXPECT_EQ(b.notDone(i), a.notDone(i));
  }
  std::stringstream t;
  a.save(t);
  EXPECT_THROW(other.load(t), std::runtime_error);
  std::stringstream cut(s.str().substr(0, 60));
  EXPECT_THROW(b.load(cut), std::runtime_error);
  // A damaged write position (after the 5-value header) is refused, not used to write past the
  // ring.
  for (std::int64_t bad : {std::int64_t{-1}, std::int64_t{10}, std::int64_t{1} << 40}) {
    std::string bytes = s.str();
    std::memcpy(&bytes[5 * sizeof(std::int64_t)], &bad, sizeof(bad));
    std::stringstream damaged(bytes);
    EXPECT_THROW(b.load(damaged), std::runtime_error) << bad;
  }
  ReplayBuffer partial(10, 2, 1);
  for (int i = 0; i < 4; ++i) addValue(partial, static_cast<float>(i), false);
  std::stringstream p;
  partial.save(p);
  std::string bytes = p.str();
  const std::int64_t elsewhere = 7;  // not full: the next row must follow the last
  std::memcpy(&bytes[5 * sizeof(std::int64_t)], &elsewhere, sizeof(elsewhere));
  std::stringstream damaged(bytes);
  EXPECT_THROW(b.load(damaged), std::runtime_error);
}

TEST(ReplayBuffer, JointSamplesKeepEveryLegOfTheStepInTheLegsOrder) {
  const int legs = 4;
  ReplayBuffer b(40, 1, 2);
  for (int step = 0; step < 10; ++step) {
    std::vector<float> o(legs), a(2 * legs), n(legs);
    for (int l = 0; l < legs; ++l) {
      o[l] = step * 10 + l;
      n[l] = 1000 + step * 10 + l;
      a[2 * l] = step * 10 + l;
      a[2 * l + 1] = -(step * 10 + l);
    }
    b.addRows(legs, o.data(), a.data(), static_cast<float>(step), n.data(), false);
  }
  std::mt19937_64 rng(3);
  std::vector<float> o(50), a(50 * 2 * legs), r(50), n(50 * legs), d(50);
  b.sampleJoint(50, legs, rng, o.data(), a.data(), r.data(), n.data(), d.data());
  for (int i = 0; i < 50; ++i) {
    const int step = static_cast<int>(o[i]) / 10, leg = static_cast<int>(o[i]) % 10;
    EXPECT_EQ(r[i], static_cast<float>(step));
    for (int k = 0; k < legs; ++k) {
      const int j = (leg + k) % legs;
      EXPECT_EQ(a[(i * legs + k) * 2], step * 10 + j);
      EXPECT_EQ(n[i * legs + k], 1000 + step * 10 + j);
    }
  }
  ReplayBuffer odd(10, 1, 2);
  std::vector<float> x(3), y(6);
  odd.addRows(3, x.data(), y.data(), 0.0f, x.data(), false);
  EXPECT_THROW(odd.sampleJoint(1, 4, rng, o.data(), a.data(), r.data(), n.data(), d.data()),
               std::logic_error);
}

namespace {
// One step of a 2-row env (obs_dim 1, act_dim 1): obs rows (10t, 10t+1), action rows (-t, -t-1),
// next obs rows (10t+10, 10t+11).
void pushStep(agsp::learner::NStepQueue& q, int t, double reward, bool terminal, bool truncated,
              ReplayBuffer& b) {
  const float obs[2] = {10.0f * t, 10.0f * t + 1}, act[2] = {-1.0f * t, -1.0f * t - 1};
  const float next[2] = {10.0f * t + 10, 10.0f * t + 11};
  q.push(obs, act, reward, next, terminal, truncated, b);
}
}  // namespace

// n = 1 is the plain 1-step transition: reward float(r), weight 1, 0 when terminal.
TEST(NStepQueue, OneStepIsThePlainTransition) {
  ReplayBuffer b(100, 1, 1);
  agsp::learner::NStepQueue q(1, 0.99, 2, 1, 1);
  pushStep(q, 0, 0.1, false, false, b);
  pushStep(q, 1, 0.3, false, true, b);
  pushStep(q, 2, 0.7, true, false, b);
  ASSERT_EQ(b.size(), 6);
  EXPECT_EQ(q.pending(), 0);
  EXPECT_EQ(b.reward(0), static_cast<float>(0.1));
  EXPECT_EQ(b.notDone(0), 1.0f);
  EXPECT_EQ(b.notDone(2), 1.0f);  // truncation bootstraps
  EXPECT_EQ(b.notDone(4), 0.0f);  // termination does not
  EXPECT_EQ(b.obsRow(5)[0], 21.0f);
}

// n = 3, gamma 0.5: each step's transition carries the next three rewards and the state three
// steps on with weight gamma^2; a termination flushes the pending steps with weight 0, a
// truncation (or a broken-off stream) with gamma^(m-1) at the last state.
TEST(NStepQueue, SumsTheNextRewardsAndFlushesAtEpisodeEnds) {
  const double g = 0.5;
  ReplayBuffer b(100, 1, 1);
  agsp::learner::NStepQueue q(3, g, 2, 1, 1);
  pushStep(q, 0, 1, false, false, b);
  pushStep(q, 1, 2, false, false, b);
  EXPECT_EQ(b.size(), 0);
  EXPECT_EQ(q.pending(), 2);
  pushStep(q, 2, 4, false, false, b);
  ASSERT_EQ(b.size(), 2);  // step 0, both rows
  EXPECT_FLOAT_EQ(b.reward(0), 1 + g * 2 + g * g * 4);
  EXPECT_FLOAT_EQ(b.notDone(0), g * g);
  EXPECT_EQ(b.obsRow(0)[0], 0.0f);
  EXPECT_EQ(b.obsRow(1)[0], 1.0f);
  EXPECT_EQ(b.actRow(1)[0], -1.0f);
  pushStep(q, 3, 8, false, false, b);
  pushStep(q, 4, 16, true, false, b);  // terminal: steps 2, 3, 4 leave
  ASSERT_EQ(b.size(), 10);
  EXPECT_EQ(q.pending(), 0);
  EXPECT_FLOAT_EQ(b.reward(2), 2 + g * 4 + g * g * 8);  // step 1
  EXPECT_FLOAT_EQ(b.notDone(2), g * g);
  EXPECT_FLOAT_EQ(b.reward(4), 4 + g * 8 + g * g * 16);  // step 2
  EXPECT_FLOAT_EQ(b.reward(6), 8 + g * 16);
  EXPECT_FLOAT_EQ(b.reward(8), 16);
  for (int i = 4; i < 10; ++i) EXPECT_EQ(b.notDone(i), 0.0f) << i;

  // Truncated after two steps: 2-step and 1-step returns, bootstrapped from the last state.
  ReplayBuffer c(100, 1, 1);
  agsp::learner::NStepQueue t(3, g, 2, 1, 1);
  pushStep(t, 0, 1, false, false, c);
  pushStep(t, 1, 2, false, true, c);
  ASSERT_EQ(c.size(), 4);
  EXPECT_FLOAT_EQ(c.reward(0), 1 + g * 2);
  EXPECT_FLOAT_EQ(c.notDone(0), g);
  EXPECT_FLOAT_EQ(c.reward(2), 2);
  EXPECT_FLOAT_EQ(c.notDone(2), 1.0f);
  // A broken-off stream: flush() ends the pending steps like a truncation.
  pushStep(t, 5, 3, false, false, c);
  t.flush(c);
  ASSERT_EQ(c.size(), 6);
  EXPECT_FLOAT_EQ(c.reward(4), 3);
  EXPECT_FLOAT_EQ(c.notDone(4), 1.0f);
  EXPECT_EQ(t.pending(), 0);
}

// A saved queue continues exactly; one of another shape is refused.
TEST(NStepQueue, SaveAndLoadContinueExactly) {
  ReplayBuffer a(100, 1, 1), b(100, 1, 1);
  agsp::learner::NStepQueue qa(4, 0.9, 2, 1, 1), qb(4, 0.9, 2, 1, 1);
  for (int t = 0; t < 3; ++t) pushStep(qa, t, t + 0.5, false, false, a);
  std::stringstream dump;
  qa.save(dump);
  qb.load(dump);
  EXPECT_EQ(qb.pending(), 3);
  for (int t = 3; t < 6; ++t) {
    pushStep(qa, t, t + 0.5, false, false, a);
    pushStep(qb, t, t + 0.5, false, false, b);
  }
  ASSERT_EQ(a.size(), b.size());
  for (std::int64_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.reward(i), b.reward(i));
    EXPECT_EQ(a.notDone(i), b.notDone(i));
    EXPECT_EQ(a.obsRow(i)[0], b.obsRow(i)[0]);
  }
  std::stringstream again;
  qa.save(again);
  agsp::learner::NStepQueue other(3, 0.9, 2, 1, 1);
  EXPECT_THROW(other.load(again), std::runtime_error);
  EXPECT_THROW(agsp::learner::NStepQueue(0, 0.9, 2, 1, 1), std::invalid_argument);
}
