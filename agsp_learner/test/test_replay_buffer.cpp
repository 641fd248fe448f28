#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <sstream>
#include <stdexcept>
#include <vector>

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
  std::vector<int> all;
  for (int k = 0; k < legs; ++k) all.push_back(k);
  b.sampleJoint(50, legs, all, rng, o.data(), a.data(), r.data(), n.data(), d.data());
  for (int i = 0; i < 50; ++i) {
    const int step = static_cast<int>(o[i]) / 10, leg = static_cast<int>(o[i]) % 10;
    EXPECT_EQ(r[i], static_cast<float>(step));
    for (int k = 0; k < legs; ++k) {
      const int j = (leg + k) % legs;
      EXPECT_EQ(a[(i * legs + k) * 2], step * 10 + j);
      EXPECT_EQ(n[i * legs + k], 1000 + step * 10 + j);
    }
  }
  // A local view's critic: the own leg, then one neighbour on each side (offsets 0, +1, -1).
  const std::vector<int> local = {0, 1, -1};
  std::vector<float> al(50 * 2 * 3), nl(50 * 3);
  b.sampleJoint(50, legs, local, rng, o.data(), al.data(), r.data(), nl.data(), d.data());
  for (int i = 0; i < 50; ++i) {
    const int step = static_cast<int>(o[i]) / 10, leg = static_cast<int>(o[i]) % 10;
    for (int k = 0; k < 3; ++k) {
      const int j = (leg + local[k] + legs) % legs;
      EXPECT_EQ(al[(i * 3 + k) * 2], step * 10 + j);
      EXPECT_EQ(nl[i * 3 + k], 1000 + step * 10 + j);
    }
  }
  ReplayBuffer odd(10, 1, 2);
  std::vector<float> x(3), y(6);
  odd.addRows(3, x.data(), y.data(), 0.0f, x.data(), false);
  EXPECT_THROW(odd.sampleJoint(1, 4, all, rng, o.data(), a.data(), r.data(), n.data(), d.data()),
               std::logic_error);
}

// The per-step cost is its own column: sampled beside the reward (which it leaves alone), saved
// and loaded; a dump from before the column (magic "AGRR", no costs) loads with cost 0.
TEST(ReplayBuffer, KeepsEachStepsCostApartFromItsReward) {
  ReplayBuffer b(10, 1, 1);
  for (int i = 0; i < 10; ++i) {
    const float o = static_cast<float>(i), a = 0.0f;
    b.addRows(1, &o, &a, o, &o, false, i % 2 == 0 ? 1.0f : 0.0f);
  }
  std::mt19937_64 rng(2);
  std::vector<float> o(50), a(50), r(50), no(50), d(50), cost(50, -1.0f);
  b.sample(50, rng, o.data(), a.data(), r.data(), no.data(), d.data(), cost.data());
  for (int i = 0; i < 50; ++i) {
    EXPECT_EQ(r[i], o[i]);
    EXPECT_EQ(cost[i], static_cast<int>(o[i]) % 2 == 0 ? 1.0f : 0.0f) << o[i];
  }
  // The cost draws nothing from the generator: with and without it, the same rows.
  std::mt19937_64 r1(4), r2(4);
  std::vector<float> o2(50);
  b.sample(50, r1, o.data(), a.data(), r.data(), no.data(), d.data(), cost.data());
  b.sample(50, r2, o2.data(), a.data(), r.data(), no.data(), d.data());
  EXPECT_EQ(o, o2);

  std::stringstream s;
  b.save(s);
  ReplayBuffer c(10, 1, 1);
  c.load(s);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(c.cost(i), b.cost(i)) << i;

  // The old layout: magic AGRR and no cost column at the end.
  std::string old = s.str();
  old.resize(old.size() - 10 * sizeof(float));
  const std::int64_t magic = 0x41475252;
  old.replace(0, sizeof(magic), reinterpret_cast<const char*>(&magic), sizeof(magic));
  std::stringstream o_in(old);
  c.load(o_in);
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(c.cost(i), 0.0f) << i;
    EXPECT_EQ(c.reward(i), b.reward(i)) << i;
  }
}
