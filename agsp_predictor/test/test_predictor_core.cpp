#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "agsp_predictor/kalman_predictor.h"
#include "agsp_predictor/metrics.h"
#include "agsp_predictor/sequence.h"

using namespace agsp::predictor;  // NOLINT: test file

TEST(TokenHistory, OldestFirstZeroPaddedAndReset) {
  TokenHistory h(3, 2);
  const float a[2] = {1, 2}, b[2] = {3, 4}, c[2] = {5, 6}, d[2] = {7, 8};
  h.push(a);
  EXPECT_EQ(h.window(), (std::vector<float>{0, 0, 0, 0, 1, 2}));
  h.push(b);
  h.push(c);
  h.push(d);
  EXPECT_EQ(h.window(), (std::vector<float>{3, 4, 5, 6, 7, 8}));
  EXPECT_EQ(h.filled(), 3);
  h.reset();
  EXPECT_EQ(h.window(), (std::vector<float>(6, 0.0f)));
  EXPECT_THROW(h.replaceNewest(a), std::logic_error);  // no token to replace yet
  h.push(a);
  h.push(b);
  h.replaceNewest(c);  // only the newest token changes
  EXPECT_EQ(h.window(), (std::vector<float>{0, 0, 1, 2, 5, 6}));
  EXPECT_EQ(h.filled(), 2);
}

TEST(SequenceBuffer, WrapsAndSamplesStoredPairs) {
  SequenceBuffer buf(4, 2, 1);
  for (int i = 0; i < 6; ++i) {
    const float t[3] = {static_cast<float>(i), 0, 0};
    const float w[2] = {static_cast<float>(i), static_cast<float>(i)};
    buf.add(w, t);
  }
  EXPECT_EQ(buf.size(), 4);
  std::uint64_t rng = 1;
  std::vector<float> w(2 * 50), t(3 * 50);
  buf.sample(50, &rng, w.data(), t.data());
  for (int i = 0; i < 50; ++i) {
    EXPECT_GE(t[3 * i], 2.0f);  // rows 0 and 1 were overwritten
    EXPECT_EQ(w[2 * i], t[3 * i]);
  }
  // By age, oldest first: pairs 2..5, wherever the ring put them (and before it wrapped).
  for (int age = 0; age < 4; ++age)
    EXPECT_EQ(buf.targetRow(buf.rowByAge(age))[0], 2.0f + age) << age;
  EXPECT_THROW(buf.rowByAge(4), std::out_of_range);
  EXPECT_THROW(buf.rowByAge(-1), std::out_of_range);
  SequenceBuffer partial(4, 2, 1);
  for (int i = 0; i < 3; ++i) {
    const float tp[3] = {static_cast<float>(i), 0, 0}, wp[2] = {0, 0};
    partial.add(wp, tp);
  }
  for (int age = 0; age < 3; ++age)
    EXPECT_EQ(partial.targetRow(partial.rowByAge(age))[0], age) << age;
  EXPECT_THROW(partial.rowByAge(3), std::out_of_range);
  std::stringstream s;
  buf.save(s);
  SequenceBuffer copy(4, 2, 1);
  copy.load(s);
  EXPECT_EQ(copy.size(), 4);
  EXPECT_EQ(copy.targetRow(1)[0], buf.targetRow(1)[0]);
  // The write position is the header's 4th value: out of range the next add would write past the
  // ring.
  for (std::int64_t bad : {std::int64_t{-1}, std::int64_t{4}, std::int64_t{1} << 40}) {
    std::string bytes = s.str();
    std::memcpy(&bytes[3 * sizeof(std::int64_t)], &bad, sizeof(bad));
    std::stringstream damaged(bytes);
    EXPECT_THROW(copy.load(damaged), std::runtime_error) << bad;
  }
}

TEST(RunningStats, MeanAndStd) {
  RunningStats s(2);
  for (float x : {1.0f, 2.0f, 3.0f, 4.0f}) {
    const float v[2] = {x, 5.0f};
    s.add(v);
  }
  EXPECT_NEAR(s.mean()[0], 2.5, 1e-6);
  EXPECT_NEAR(s.stddev()[0], std::sqrt(1.25), 1e-6);
  EXPECT_NEAR(s.stddev(1e-3)[1], 1e-3, 1e-9);  // constant feature floored
  const float bad[2] = {1.0f, std::nanf("")};
  EXPECT_THROW(s.add(bad), std::invalid_argument);
  EXPECT_EQ(s.count(), 4);  // refused whole: the statistics are unchanged
  EXPECT_NEAR(s.mean()[0], 2.5, 1e-6);
  EXPECT_NEAR(s.mean()[1], 5.0, 1e-6);
}

TEST(PredictionMetrics, PerfectZeroAndHandCase) {
  PredictionMetrics perfect, zero, hand;
  std::mt19937 rng(1);
  std::normal_distribution<float> g;
  for (int i = 0; i < 100; ++i) {
    const float t[3] = {g(rng), g(rng), g(rng)}, z[3] = {0, 0, 0};
    perfect.add(t, t);
    zero.add(z, t);
  }
  EXPECT_NEAR(perfect.normalizedError(), 0.0, 1e-12);
  EXPECT_NEAR(perfect.within30(), 1.0, 1e-12);
  EXPECT_NEAR(perfect.meanR2(), 1.0, 1e-12);
  EXPECT_NEAR(zero.normalizedError(), 1.0, 1e-9);  // |0 - t| / |t|
  EXPECT_EQ(zero.within30(), 0.0);
  EXPECT_LT(zero.meanR2(), 0.05);
  const float p[3] = {1.1f, 0.0f, -1.0f}, t[3] = {1.0f, 0.0f, -1.0f};
  hand.add(p, t);
  EXPECT_NEAR(hand.normalizedError(), 0.1 / 2.0, 1e-6);
  EXPECT_EQ(hand.within30(), 1.0);
  EXPECT_NEAR(hand.mae()[0], 0.1, 1e-6);
}

// The two readings of "divided by |dV|": the L1 norm (the default columns) or the Euclidean norm
// (the l2 columns), over the same scored steps; a change below min_change is not scored.
TEST(PredictionMetrics, L1AndEuclideanDenominatorsOverTheSameScoredSteps) {
  PredictionMetrics m;
  const double t[3] = {0.3, 0.4, 0.0}, p[3] = {0.42, 0.46, 0.0};  // errors 0.12 + 0.06 = 0.18
  m.add(p, t);
  const double tiny[3] = {1e-4, 0.0, 0.0}, off[3] = {1.0, 1.0, 1.0};
  m.add(off, tiny);
  EXPECT_EQ(m.steps(), 2);
  EXPECT_EQ(m.scoredSteps(), 1);
  EXPECT_NEAR(m.normalizedError(), 0.18 / 0.7, 1e-12);  // within 30% on the L1 reading
  EXPECT_EQ(m.within30(), 1.0);
  EXPECT_NEAR(m.normalizedErrorL2(), 0.18 / 0.5, 1e-12);  // not on the Euclidean one
  EXPECT_EQ(m.within30L2(), 0.0);
}

TEST(KalmanPredictor, ExactOnALinearSystem) {
  const int f = 10;
  KalmanPredictor kf(f, 1.0, 1e-9);
  std::mt19937 rng(2);
  std::normal_distribution<float> g;
  std::vector<float> a(3 * f), b(3);
  for (auto& v : a) v = g(rng);
  for (auto& v : b) v = g(rng);
  auto truth = [&](const std::vector<float>& x, float* y) {
    for (int k = 0; k < 3; ++k) {
      y[k] = b[k];
      for (int i = 0; i < f; ++i) y[k] += a[k * f + i] * x[i];
    }
  };
  std::vector<float> x(f);
  float y[3], p[3];
  kf.predict(x.data(), p);  // before any fit: zeros
  for (int k = 0; k < 3; ++k) EXPECT_EQ(p[k], 0.0f);
  EXPECT_FALSE(kf.fit());
  for (int n = 0; n < 100; ++n) {
    for (auto& v : x) v = g(rng);
    truth(x, y);
    kf.update(x.data(), y);
  }
  EXPECT_TRUE(kf.fit());
  for (int n = 0; n < 20; ++n) {
    for (auto& v : x) v = g(rng);
    truth(x, y);
    kf.predict(x.data(), p);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(p[k], y[k], 1e-3);
  }
  std::stringstream s;
  kf.save(s);
  KalmanPredictor copy(f, 1.0, 1e-9);
  copy.load(s);
  float p1[3], p2[3];
  kf.predict(x.data(), p1);
  copy.predict(x.data(), p2);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(p1[k], p2[k]);
  KalmanPredictor other(f + 1);
  std::stringstream s2;
  kf.save(s2);
  EXPECT_THROW(other.load(s2), std::runtime_error);
}

// The prior acts on standardized features: rescaling an input (radians vs. milliradians) or
// adding a constant one changes nothing, and a constant feature gets no weight.
TEST(KalmanPredictor, ScaleFreeAndIgnoresConstantFeatures) {
  const int f = 4;
  KalmanPredictor plain(f, 1.0, 0.5), scaled(f + 1, 1.0, 0.5);
  std::mt19937 rng(5);
  std::normal_distribution<float> g;
  for (int n = 0; n < 200; ++n) {
    const float x[f] = {g(rng), g(rng), g(rng), g(rng)};
    const float y[3] = {x[0] - 2 * x[1] + 0.1f * g(rng), x[2] + x[3], 0.5f * x[0] + 3.0f};
    const float xs[f + 1] = {1000 * x[0], x[1], 0.001f * x[2], x[3], 7.0f};
    plain.update(x, y);
    scaled.update(xs, y);
  }
  ASSERT_TRUE(plain.fit());
  ASSERT_TRUE(scaled.fit());
  for (int n = 0; n < 10; ++n) {
    const float x[f] = {g(rng), g(rng), g(rng), g(rng)};
    const float xs[f + 1] = {1000 * x[0], x[1], 0.001f * x[2], x[3], 7.0f};
    float p[3], q[3];
    plain.predict(x, p);
    scaled.predict(xs, q);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(p[k], q[k], 1e-3 * (1 + std::fabs(p[k])));
  }
  // The ridge shrinks: a strong prior pulls the prediction towards the mean of the targets.
  KalmanPredictor strong(f, 1.0, 1e6);
  const float x0[f] = {1, 1, 1, 1}, y0[3] = {5, 5, 5}, x1[f] = {-1, -1, -1, -1}, y1[3] = {-3, -3, -3};
  strong.update(x0, y0);
  strong.update(x1, y1);
  ASSERT_TRUE(strong.fit());
  float p[3];
  strong.predict(x0, p);
  EXPECT_NEAR(p[0], 1.0, 1e-3);  // the mean of 5 and -3
}
