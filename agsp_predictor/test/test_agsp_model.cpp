#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "agsp_predictor/agsp_model.h"
#include "agsp_predictor/metrics.h"
#include "agsp_predictor/sequence.h"

using namespace agsp::predictor;  // NOLINT: test file

namespace {

AgspConfig small(int token_dim) {
  AgspConfig c;
  c.token_dim = token_dim;
  c.d_model = 32;
  c.layers = 2;
  c.heads = 8;
  c.batch = 64;
  return c;
}

// A driven nonlinear oscillator: token_t = (x_t, v_t, u_{t-1}); u_t = sin(w t + phi) is
// predictable from the window; the target is v_{t+1} - v_t.
struct Oscillator {
  std::vector<float> windows, targets;
  Oscillator(int sequences, int seq_len, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1), phase(0, 6.283);
    for (int s = 0; s < sequences; ++s) {
      double x = u(rng), v = u(rng), phi = phase(rng), prev_u = 0;
      const double w = 0.7, dt = 0.2;
      TokenHistory h(seq_len, 3);
      for (int t = 0; t < 12; ++t) {
        const float token[3] = {static_cast<float>(x), static_cast<float>(v),
                                static_cast<float>(prev_u)};
        h.push(token);
        const double ut = std::sin(w * t + phi);
        const double acc = -2.0 * std::tanh(2.0 * x) - 0.3 * v + ut;
        const double v_next = v + dt * acc;
        if (t >= seq_len) {
          windows.insert(windows.end(), h.window().begin(), h.window().end());
          targets.push_back(static_cast<float>(v_next - v));
          targets.push_back(0.5f * static_cast<float>(v_next - v));
          targets.push_back(static_cast<float>(x * 0.1));
        }
        x += dt * v;
        v = v_next;
        prev_u = ut;
      }
    }
  }
  int rows() const { return static_cast<int>(targets.size() / 3); }
};

}  // namespace

TEST(AgspModel, ShapesAndBound) {
  AgspConfig c = small(7);
  AgspModel m(c);
  std::vector<float> w(4 * 5 * 7);
  for (std::size_t i = 0; i < w.size(); ++i) w[i] = 1e3f * std::sin(static_cast<float>(i));
  RunningStats tokens(7), targets(3);
  const float big[3] = {100, -100, 50}, other[3] = {-100, 100, -50};
  targets.add(big);
  targets.add(other);  // huge target scale: raw outputs must still be clamped
  std::vector<float> t(7, 0.0f);
  tokens.add(t.data());
  m.setNormalization(tokens, targets);
  std::vector<float> out(4 * 3);
  m.predict(w.data(), 4, out.data());
  for (float v : out) {
    EXPECT_TRUE(std::isfinite(v));
    EXPECT_LE(std::fabs(v), 3.0f);
  }
  EXPECT_THROW(AgspModel(AgspConfig{}), std::invalid_argument);  // token_dim 0
  AgspConfig bad = small(7);
  bad.objective = "magic";
  EXPECT_THROW(AgspModel{bad}, std::invalid_argument);
}

TEST(AgspModel, TheThesisArchitectureRuns) {
  AgspConfig c;  // 8 layers, 8 heads, expansion 4, seq 5
  c.token_dim = 11 + 6 * 8;
  AgspModel m(c);
  std::vector<float> w(2 * 5 * c.token_dim, 0.1f), out(6), t(6, 0.01f);
  m.predict(w.data(), 2, out.data());
  EXPECT_NO_THROW(m.update(w.data(), t.data(), 2));
  EXPECT_EQ(m.updates(), 1);
}

TEST(AgspModel, BeatsNaivePredictorsOnSyntheticDynamics) {
  const Oscillator train(400, 5, 1), test(100, 5, 2);
  AgspConfig c = small(3);
  c.seed = 3;
  AgspModel m(c);
  RunningStats tokens(3), targets(3);
  for (int i = 0; i < train.rows(); ++i) {
    for (int k = 0; k < 5; ++k) tokens.add(&train.windows[(i * 5 + k) * 3]);
    targets.add(&train.targets[i * 3]);
  }
  m.setNormalization(tokens, targets);
  std::mt19937 rng(4);
  std::uniform_int_distribution<int> pick(0, train.rows() - 1);
  std::vector<float> w(64 * 15), t(64 * 3);
  for (int u = 0; u < 600; ++u) {
    for (int b = 0; b < 64; ++b) {
      const int i = pick(rng);
      std::copy_n(&train.windows[i * 15], 15, &w[b * 15]);
      std::copy_n(&train.targets[i * 3], 3, &t[b * 3]);
    }
    m.update(w.data(), t.data(), 64);
  }
  PredictionMetrics agsp, zero, last;
  std::vector<float> p(test.rows() * 3);
  m.predict(test.windows.data(), test.rows(), p.data());
  for (int i = 0; i < test.rows(); ++i) {
    const float z[3] = {0, 0, 0};
    // "last": the change between the window's last two velocities
    const float* win = &test.windows[i * 15];
    const float dv = win[12 + 1] - win[9 + 1];
    const float l[3] = {dv, 0.5f * dv, 0.1f * win[12]};
    agsp.add(&p[i * 3], &test.targets[i * 3]);
    zero.add(z, &test.targets[i * 3]);
    last.add(l, &test.targets[i * 3]);
  }
  EXPECT_GT(agsp.r2()[0], 0.9) << "R2 agsp " << agsp.r2()[0] << " last " << last.r2()[0];
  EXPECT_GT(agsp.r2()[0], last.r2()[0]);
  EXPECT_GT(agsp.r2()[0], zero.r2()[0]);
  EXPECT_LT(agsp.normalizedError(), last.normalizedError());
}

// fitUniform is agsp_predictor_study's training loop: the same draws
// (mt19937_64, uniform rows with replacement) as that hand-written loop, bit for bit, so their
// results reproduce; another seed draws other batches.
TEST(AgspModel, FitUniformDrawsSeededBatches) {
  const Oscillator data(40, 5, 5);
  AgspConfig c = small(3);
  c.batch = 16;
  c.ema = 0.999;  // the averaged copy is updated in every step too
  AgspModel a(c), b(c), other(c);
  const auto la = a.fitUniform(data.windows.data(), data.targets.data(), data.rows(), 20, 7);
  other.fitUniform(data.windows.data(), data.targets.data(), data.rows(), 20, 8);
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> pick(0, data.rows() - 1);
  std::vector<float> w(16 * 15), t(16 * 3);
  AgspLosses lb;
  for (int u = 0; u < 20; ++u) {
    for (int r = 0; r < 16; ++r) {
      const int i = pick(rng);
      std::copy_n(&data.windows[i * 15], 15, &w[r * 15]);
      std::copy_n(&data.targets[i * 3], 3, &t[r * 3]);
    }
    lb = b.update(w.data(), t.data(), 16);
  }
  EXPECT_EQ(a.updates(), 20);
  EXPECT_EQ(la.loss, lb.loss);
  std::vector<float> pa(data.rows() * 3), pb(pa.size()), po(pa.size());
  a.predict(data.windows.data(), data.rows(), pa.data());
  b.predict(data.windows.data(), data.rows(), pb.data());
  other.predict(data.windows.data(), data.rows(), po.data());
  EXPECT_EQ(pa, pb);
  EXPECT_NE(pa, po);
  EXPECT_THROW(a.fitUniform(data.windows.data(), data.targets.data(), 0, 1, 7),
               std::invalid_argument);
  EXPECT_THROW(a.fitUniform(data.windows.data(), data.targets.data(), 1, -1, 7),
               std::invalid_argument);
}

TEST(AgspModel, SaveLoadAndExportRoundTrip) {
  AgspConfig c = small(4);
  c.objective = "rl";
  AgspModel a(c);
  std::vector<float> w(8 * 5 * 4), t(8 * 3);
  for (std::size_t i = 0; i < w.size(); ++i) w[i] = std::cos(0.3f * i);
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = 0.1f * std::sin(0.7f * i);
  for (int u = 0; u < 3; ++u) a.update(w.data(), t.data(), 8);
  std::stringstream s;
  a.save(s);
  c.seed = 42;
  AgspModel b(c);
  b.load(s);
  std::vector<float> pa(24), pb(24);
  a.predict(w.data(), 8, pa.data());
  b.predict(w.data(), 8, pb.data());
  EXPECT_EQ(pa, pb);
  const auto la = a.update(w.data(), t.data(), 8), lb = b.update(w.data(), t.data(), 8);
  EXPECT_EQ(la.loss, lb.loss);  // optimizer moments and noise generator restored too
  const std::string path = testing::TempDir() + "agsp_export.pt";
  a.exportTo(path);
  AgspModel e(c);
  e.importFrom(path);
  a.predict(w.data(), 8, pa.data());
  e.predict(w.data(), 8, pb.data());
  EXPECT_EQ(pa, pb);
  AgspModel wrong(small(5));
  EXPECT_THROW(wrong.importFrom(path), std::runtime_error);
  // A damaged archive length (3 GiB in a state of a few hundred kB) is refused against the
  // bytes left, before anything that size is allocated.
  std::string damaged = s.str();
  const std::uint64_t huge = 3ULL << 30;
  std::memcpy(damaged.data(), &huge, sizeof(huge));
  std::istringstream in(damaged);
  AgspModel d(c);
  try {
    d.load(in);
    ADD_FAILURE() << "a state with a damaged length loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("an archive of 3221225472 bytes"), std::string::npos)
        << e.what();
  }
}

// Module::load takes any stored shape: a file of another width or depth must be refused by
// name, not indexed with this config's sizes (the batch-1 path) or silently cut down.
TEST(AgspModel, WeightsOfAnotherArchitectureAreRefused) {
  const AgspConfig c = small(4);
  const std::string path = testing::TempDir() + "agsp_arch.pt";
  AgspModel(c).exportTo(path);
  const auto refusal = [&path](const AgspConfig& other) {
    AgspModel m(other);
    try {
      m.importFrom(path);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  AgspConfig wider = c, narrower = c, shallower = c, deeper = c, wider_ema = c;
  wider.d_model = 64;
  narrower.d_model = 16;
  shallower.layers = 1;
  deeper.layers = 3;
  wider_ema.d_model = 64;
  wider_ema.ema = 0.999;
  for (const AgspConfig& o : {wider, narrower, wider_ema}) {
    const std::string why = refusal(o);
    EXPECT_NE(why.find("has shape"), std::string::npos)
        << "d_model " << o.d_model << ": '" << why << "'";
  }
  const std::string why_shallow = refusal(shallower);  // the file has a layer this one lacks
  EXPECT_NE(why_shallow.find("does not have"), std::string::npos) << why_shallow;
  EXPECT_FALSE(refusal(deeper).empty());  // a layer the file lacks
  EXPECT_TRUE(refusal(c).empty()) << refusal(c);
  // The checkpoint path (load) checks the same way.
  AgspModel a(c);
  std::stringstream state;
  a.save(state);
  AgspModel w(wider);
  EXPECT_THROW(w.load(state), std::runtime_error);
}

// Training runs the hand-written pass (its gradients equal LibTorch autograd's: test_agsp_net);
// it must reduce the loss, and a saved model must continue it exactly (resumed runs).
TEST(AgspModel, TrainsAndASavedModelContinuesExactly) {
  AgspConfig c = small(6);
  c.layers = 3;
  AgspModel fast(c);
  std::vector<float> windows(static_cast<std::size_t>(16) * c.seq_len * 6), targets(16 * 3);
  std::mt19937 rng(2);
  std::normal_distribution<float> g(0.0f, 1.0f);
  for (auto& v : windows) v = g(rng);
  for (auto& v : targets) v = 0.5f * g(rng);
  RunningStats tokens(6), stats(3);
  for (std::size_t i = 0; i < windows.size(); i += 6) tokens.add(&windows[i]);
  for (int i = 0; i < 16; ++i) stats.add(&targets[i * 3]);
  fast.setNormalization(tokens, stats);
  double first_fast = 0.0, last_fast = 0.0;
  for (int u = 0; u < 30; ++u) {
    const auto lf = fast.update(windows.data(), targets.data(), 16);
    if (u == 0) first_fast = lf.loss;
    last_fast = lf.loss;
  }
  EXPECT_LT(last_fast, 0.5 * first_fast);  // it trained

  std::stringstream s;
  fast.save(s);
  AgspConfig other = c;
  other.seed = 77;
  AgspModel resumed(other);
  resumed.load(s);
  for (int u = 0; u < 3; ++u) {
    EXPECT_EQ(fast.update(windows.data(), targets.data(), 16).loss,
              resumed.update(windows.data(), targets.data(), 16).loss);
  }
}

// Predictions run a plain C++ copy of the network; they must equal the LibTorch module's forward
// (referencePredict, the oracle) for the thesis architecture, row by row and batched, after
// training changes the weights and the normalization, and after a load.
TEST(AgspModel, ThePlainForwardMatchesTheLibTorchForward) {
  AgspConfig c;  // 8 layers, 8 heads, expansion 4, seq 5
  c.token_dim = 11;
  c.d_model = 32;
  c.batch = 16;
  AgspModel m(c);
  std::mt19937 rng(4);
  std::normal_distribution<float> g(0.0f, 1.0f);
  const int w = c.seq_len * c.token_dim;
  std::vector<float> windows(static_cast<std::size_t>(c.batch) * w), targets(3 * c.batch);
  for (auto& v : windows) v = 2.0f * g(rng) + 0.5f;
  for (auto& v : targets) v = 0.3f * g(rng);
  auto compare = [&](const char* when) {
    std::vector<float> batch(3 * c.batch), plain(3 * c.batch);
    m.referencePredict(windows.data(), c.batch, batch.data());  // the LibTorch module
    m.predict(windows.data(), c.batch, plain.data());
    for (int r = 0; r < c.batch; ++r) {
      float one[3];
      m.predict(&windows[static_cast<std::size_t>(r) * w], 1, one);
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(one[k], batch[r * 3 + k], 2e-5) << when << " row " << r;
        EXPECT_EQ(one[k], plain[r * 3 + k]) << when << " row " << r;
      }
    }
  };
  compare("fresh");
  RunningStats tokens(c.token_dim), dv(3);
  for (int r = 0; r < c.batch * c.seq_len; ++r)
    tokens.add(&windows[static_cast<std::size_t>(r) * c.token_dim]);
  for (int r = 0; r < c.batch; ++r) dv.add(&targets[r * 3]);
  m.setNormalization(tokens, dv);
  compare("normalized");
  for (int u = 0; u < 20; ++u) m.update(windows.data(), targets.data(), c.batch);
  compare("trained");
  std::stringstream s;
  m.save(s);
  AgspModel copy(c);
  copy.load(s);
  float a[3], b[3];
  m.predict(windows.data(), 1, a);
  copy.predict(windows.data(), 1, b);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(a[k], b[k]);
}

// Weight averaging (AgspConfig::ema): update() trains the same weights as without it, predict()
// and exportTo() use the average, checkpoints carry it, and the batch-1 path follows it.
TEST(AgspModel, WeightAveraging) {
  AgspConfig c = small(4);
  c.batch = 8;
  c.lr = 1e-2;
  AgspConfig avg_cfg = c;
  avg_cfg.ema = 0.9;
  AgspModel plain(c), avg(avg_cfg);
  std::mt19937 rng(5);
  std::normal_distribution<float> g(0.0f, 1.0f);
  std::vector<float> w(8 * 5 * 4), t(8 * 3);
  for (auto& v : w) v = g(rng);
  for (auto& v : t) v = 0.5f * g(rng);
  std::vector<float> pp(24), pa(24);
  plain.predict(w.data(), 8, pp.data());
  avg.predict(w.data(), 8, pa.data());
  EXPECT_EQ(pp, pa);  // the average starts at the initial weights
  for (int u = 0; u < 20; ++u) {
    EXPECT_EQ(plain.update(w.data(), t.data(), 8).loss, avg.update(w.data(), t.data(), 8).loss)
        << "averaging must not change what is trained, update " << u;
  }
  plain.predict(w.data(), 8, pp.data());
  avg.predict(w.data(), 8, pa.data());
  double diff = 0.0;
  for (int i = 0; i < 24; ++i) diff += std::fabs(pp[i] - pa[i]);
  EXPECT_GT(diff, 1e-3) << "the averaged weights lag the trained ones";
  for (int r = 0; r < 8; ++r) {
    float one[3];
    avg.predict(&w[static_cast<std::size_t>(r) * 20], 1, one);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(one[k], pa[r * 3 + k], 2e-5) << "row " << r;
  }

  // A decay of ~0 follows the trained weights exactly.
  AgspConfig follow_cfg = c;
  follow_cfg.ema = 1e-12;
  AgspModel follow(follow_cfg);
  for (int u = 0; u < 20; ++u) follow.update(w.data(), t.data(), 8);
  std::vector<float> pf(24);
  follow.predict(w.data(), 8, pf.data());
  for (int i = 0; i < 24; ++i) EXPECT_NEAR(pf[i], pp[i], 1e-6) << i;

  // Checkpoints carry the average; exports hold it, so a model without averaging runs it.
  std::stringstream s;
  avg.save(s);
  AgspModel resumed(avg_cfg);
  resumed.load(s);
  std::vector<float> pr(24);
  resumed.predict(w.data(), 8, pr.data());
  EXPECT_EQ(pr, pa);
  EXPECT_EQ(avg.update(w.data(), t.data(), 8).loss, resumed.update(w.data(), t.data(), 8).loss);
  avg.predict(w.data(), 8, pa.data());
  const std::string path = testing::TempDir() + "agsp_ema_export.pt";
  avg.exportTo(path);
  AgspModel runtime(c);
  runtime.importFrom(path);
  runtime.predict(w.data(), 8, pr.data());
  EXPECT_EQ(pr, pa);

  for (double bad : {-0.1, 1.0, 1.5}) {
    AgspConfig b = c;
    b.ema = bad;
    EXPECT_THROW(AgspModel m(b), std::invalid_argument) << bad;
  }
}

