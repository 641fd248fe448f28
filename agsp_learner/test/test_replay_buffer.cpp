#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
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

// Dumps of earlier layouts load: "AGRR" (no step record: steps unknown, the mixed sampler
// refuses them) and "AGRC" / "AGRS" (a cost column of the removed ceiling cost after not_done,
// skipped; AGRS with the step record).
TEST(ReplayBuffer, DumpsOfEarlierLayoutsLoad) {
  ReplayBuffer b(10, 1, 1);
  for (int i = 0; i < 10; ++i) addValue(b, static_cast<float>(i), i == 4);
  std::stringstream s;
  b.save(s);
  const std::string now = s.str();
  const std::size_t record = sizeof(std::int64_t) * 11 + sizeof(std::int16_t) * 20;
  const std::string rows = now.substr(0, now.size() - record), steps = now.substr(rows.size());
  const std::string cost(10 * sizeof(float), '\0');
  const auto withMagic = [](std::string d, std::int64_t magic) {
    d.replace(0, sizeof(magic), reinterpret_cast<const char*>(&magic), sizeof(magic));
    return d;
  };
  for (const auto& [dump, has_steps] :
       {std::pair<std::string, bool>{withMagic(rows, 0x41475252), false},
        {withMagic(rows + cost, 0x41475243), false},
        {withMagic(rows + cost + steps, 0x41475253), true}}) {
    std::stringstream in(dump);
    ReplayBuffer c(10, 1, 1);
    c.load(in);
    ASSERT_EQ(c.size(), 10);
    for (int i = 0; i < 10; ++i) {
      EXPECT_EQ(c.reward(i), b.reward(i)) << i;
      EXPECT_EQ(c.notDone(i), b.notDone(i)) << i;
      EXPECT_EQ(c.obsRow(i)[0], b.obsRow(i)[0]) << i;
      EXPECT_EQ(c.stepLegs(i), has_steps ? 1 : 0) << i;
    }
    std::mt19937_64 rng(1);
    std::vector<float> o(4), a(4), r(4), n(4), d(4);
    if (has_steps)
      EXPECT_NO_THROW(
          c.sampleJointMixed(4, {0}, rng, o.data(), a.data(), r.data(), n.data(), d.data()));
    else
      EXPECT_THROW(
          c.sampleJointMixed(4, {0}, rng, o.data(), a.data(), r.data(), n.data(), d.data()),
          std::logic_error);
  }
}

// Steps of different leg counts in one ring (training on a mix of bodies): a joint sample keeps
// its step's legs, takes offsets modulo that step's count, and never uses a step the ring has
// partly overwritten.
TEST(ReplayBuffer, MixedStepsKeepTheirOwnLegs) {
  ReplayBuffer b(23, 2, 1);  // not a multiple of 4 or 6: steps straddle the ring's end
  std::vector<float> o(12), a(6), n(12);
  for (int step = 0; step < 40; ++step) {
    const int legs = step % 3 == 0 ? 6 : 4;
    for (int l = 0; l < legs; ++l) {
      o[2 * l] = static_cast<float>(step);  // obs: (step, leg)
      o[2 * l + 1] = static_cast<float>(l);
      n[2 * l] = static_cast<float>(step);
      n[2 * l + 1] = static_cast<float>(l);
      a[l] = static_cast<float>(100 * legs + l);  // action: legs and leg
    }
    b.addRows(legs, o.data(), a.data(), static_cast<float>(step), n.data(), false);
  }
  const std::vector<int> offsets = {0, 1, -1};
  std::mt19937_64 rng(3);
  const int batch = 400;
  std::vector<float> so(batch * 2), sa(batch * 3), sr(batch), sn(batch * 3 * 2), sd(batch);
  b.sampleJointMixed(batch, offsets, rng, so.data(), sa.data(), sr.data(), sn.data(), sd.data());
  for (int k = 0; k < batch; ++k) {
    const int step = static_cast<int>(so[2 * k]), leg = static_cast<int>(so[2 * k + 1]);
    const int legs = step % 3 == 0 ? 6 : 4;
    EXPECT_EQ(sr[k], static_cast<float>(step));
    EXPECT_GE(step, 36);  // 23 rows: steps 36-39 whole, 35 partly overwritten
    for (int j = 0; j < 3; ++j) {
      const int want = ((leg + offsets[j]) % legs + legs) % legs;
      EXPECT_EQ(sa[3 * k + j], static_cast<float>(100 * legs + want)) << step << " " << leg;
      EXPECT_EQ(sn[(3 * k + j) * 2], static_cast<float>(step));  // the same step's next obs
      EXPECT_EQ(sn[(3 * k + j) * 2 + 1], static_cast<float>(want));
    }
  }
  // The record survives a dump; a dump without it is refused by the mixed sampler.
  std::stringstream s;
  b.save(s);
  ReplayBuffer c(23, 2, 1);
  c.load(s);
  for (std::int64_t i = 0; i < b.size(); ++i) {
    EXPECT_EQ(c.stepLegs(i), b.stepLegs(i));
    EXPECT_EQ(c.legInStep(i), b.legInStep(i));
  }
  // A damaged record (a leg index beyond its step's legs) is refused on load, by the row.
  std::string bytes = s.str();
  const std::size_t legs_at = bytes.size() - 2 * 23 * sizeof(std::int16_t);  // step_legs, then leg
  const std::int16_t bad = 9;
  bytes.replace(legs_at + 23 * sizeof(std::int16_t), sizeof(bad),
                reinterpret_cast<const char*>(&bad), sizeof(bad));
  std::stringstream damaged(bytes);
  ReplayBuffer d(23, 2, 1);
  try {
    d.load(damaged);
    ADD_FAILURE() << "a damaged step record loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("step record of row 0"), std::string::npos) << e.what();
  }
  EXPECT_EQ(d.size(), 0);
  std::mt19937_64 r1(9), r2(9);
  std::vector<float> so2(batch * 2), sa2(batch * 3);
  b.sampleJointMixed(batch, offsets, r1, so.data(), sa.data(), sr.data(), sn.data(), sd.data());
  c.sampleJointMixed(batch, offsets, r2, so2.data(), sa2.data(), sr.data(), sn.data(), sd.data());
  EXPECT_EQ(so, so2);
  EXPECT_EQ(sa, sa2);
}
