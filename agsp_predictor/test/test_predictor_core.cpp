#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <sstream>
#include <vector>

#include "agsp_predictor/metrics.h"
#include "agsp_predictor/rls_predictor.h"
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
  std::stringstream s;
  buf.save(s);
  SequenceBuffer copy(4, 2, 1);
  copy.load(s);
  EXPECT_EQ(copy.size(), 4);
  EXPECT_EQ(copy.targetRow(1)[0], buf.targetRow(1)[0]);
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

TEST(RlsPredictor, ExactOnALinearSystem) {
  const int f = 10;
  RlsPredictor rls(f);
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
  float y[3];
  for (int n = 0; n < 100; ++n) {
    for (auto& v : x) v = g(rng);
    truth(x, y);
    rls.update(x.data(), y);
  }
  for (int n = 0; n < 20; ++n) {
    for (auto& v : x) v = g(rng);
    truth(x, y);
    float p[3];
    rls.predict(x.data(), p);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(p[k], y[k], 1e-3);
  }
  std::stringstream s;
  rls.save(s);
  RlsPredictor copy(f);
  copy.load(s);
  float p1[3], p2[3];
  rls.predict(x.data(), p1);
  copy.predict(x.data(), p2);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(p1[k], p2[k]);
}
