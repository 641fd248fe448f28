#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "agsp_leg_controller/colored_noise.h"

using agsp::leg_controller::ColoredNoise;

namespace {

// Pooled variance and lag-1 autocorrelation of `steps` samples of every channel (zero mean by
// construction, so both are taken about 0).
struct Moments {
  double var = 0.0, lag1 = 0.0;
};

Moments moments(ColoredNoise& n, int steps) {
  const int ch = n.channels();
  std::vector<float> prev(ch), cur(ch);
  double sq = 0.0, cross = 0.0;
  n.next(prev.data());
  for (int c = 0; c < ch; ++c) sq += prev[c] * prev[c];
  for (int t = 1; t < steps; ++t) {
    n.next(cur.data());
    for (int c = 0; c < ch; ++c) {
      sq += cur[c] * cur[c];
      cross += prev[c] * cur[c];
    }
    prev.swap(cur);
  }
  Moments m;
  m.var = sq / (static_cast<double>(steps) * ch);
  m.lag1 = cross / (static_cast<double>(steps - 1) * ch) / m.var;
  return m;
}

// The lag-1 autocorrelation the power law implies, from the spectrum alone (independent of the
// transform): sum_k w_k cos(2 pi k / n) / sum_k w_k, w_k the variance of frequency k.
double expectedLag1(double beta, int n) {
  double num = 0.0, den = 0.0;
  for (int k = 0; k <= n / 2; ++k) {
    const double f = static_cast<double>(k == 0 ? 1 : k) / n;
    const double w = (k == 0 || k == n / 2 ? 2.0 : 4.0) * std::pow(f, -beta);
    num += w * std::cos(2.0 * M_PI * k / n);
    den += w;
  }
  return num / den;
}

}  // namespace

TEST(ColoredNoise, WhiteIsIndependentWithUnitVariance) {
  ColoredNoise n(0.0, 64, 1000);
  EXPECT_EQ(n.length(), 1024);
  n.reset(7);
  const Moments m = moments(n, 1024);
  EXPECT_NEAR(m.var, 1.0, 0.03);
  EXPECT_NEAR(m.lag1, 0.0, 0.02);
}

TEST(ColoredNoise, PinkAndRedHaveThePowerLawsCorrelationAndUnitVariance) {
  double last_lag1 = 0.0;
  for (const double beta : {1.0, 2.0}) {
    ColoredNoise n(beta, 512, 256);
    n.reset(3);
    const Moments m = moments(n, 256);  // one whole sequence per channel
    const double want = expectedLag1(beta, 256);
    EXPECT_NEAR(m.var, 1.0, beta < 1.5 ? 0.05 : 0.12) << "beta " << beta;
    EXPECT_NEAR(m.lag1, want, 0.02) << "beta " << beta;
    EXPECT_GT(m.lag1, last_lag1 + 0.2) << "more correlated with a steeper spectrum, beta " << beta;
    last_lag1 = m.lag1;
  }
}

TEST(ColoredNoise, StreamsAreReproducibleAndSkipMatchesStepping) {
  ColoredNoise a(1.0, 3, 16), b(1.0, 3, 16);
  a.reset(42);
  b.reset(42);
  float x[3], y[3];
  // 40 steps cross two sequence boundaries (16 samples each).
  for (int t = 0; t < 37; ++t) a.next(x);
  b.skip(37);
  a.next(x);
  b.next(y);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(x[c], y[c]);
  b.reset(43);
  a.reset(42);
  a.next(x);
  b.next(y);
  EXPECT_NE(x[0], y[0]);
  a.reset(42);
  a.next(y);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(x[c], y[c]) << "reset restarts the stream";
}

TEST(ColoredNoise, BadArgumentsAreRefusedByName) {
  auto message = [](auto make) {
    try {
      make();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message([] { ColoredNoise(-0.5, 2, 100); }).find("beta"), std::string::npos);
  EXPECT_NE(message([] { ColoredNoise(std::nan(""), 2, 100); }).find("beta"), std::string::npos);
  EXPECT_NE(message([] { ColoredNoise(1.0, 0, 100); }).find("channels"), std::string::npos);
  EXPECT_NE(message([] { ColoredNoise(1.0, 2, 1); }).find("length"), std::string::npos);
}
