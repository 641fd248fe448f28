#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "agsp_leg_controller/file_checksum.h"
#include "agsp_predictor/dv_predictor.h"
#include "agsp_predictor/pair_set.h"
#include "agsp_predictor/token_feed.h"

namespace fs = std::filesystem;
using agsp::predictor::DvPredictor;
using agsp::predictor::PredictorConfig;

namespace {

PredictorConfig small() {
  PredictorConfig c;
  c.layers = 1;
  c.d_model = 8;
  c.heads = 2;
  c.batch = 16;
  c.interval = 50;
  c.updates = 40;
  return c;
}

constexpr int kTokenDim = 6;

// 300 pairs of a linear law into the predictor (the same stream for the same generator).
void feed(DvPredictor& g, std::mt19937 r, float scale) {
  std::normal_distribution<float> n(0.0f, 1.0f);
  const int window = g.windowSize();
  std::vector<float> w(window), y(3);
  for (int i = 0; i < 300; ++i) {
    for (float& v : w) v = scale * n(r);
    for (int k = 0; k < 3; ++k) y[k] = 0.5f * w[k] - 0.2f * w[window - 1 - k];
    g.observeToken(w.data());
    g.addPair(w.data(), y.data());
  }
}

bool interval(DvPredictor& g, long steps) {
  bool trained = false;
  for (long i = 0; i < steps; ++i) trained = g.learningStep();
  return trained;
}

std::string freshDir(const std::string& name) {
  const std::string d = testing::TempDir() + "agsp_dv_" + name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A policy.json holding `predictor` as its "predictor" entry.
void writePolicyJson(const std::string& dir, const std::string& predictor) {
  std::ofstream(dir + "/policy.json")
      << "{\"format\": \"agsp_policy\", \"predictor\": " << predictor << "}\n";
}

std::string loadError(const std::string& dir) {
  try {
    agsp::predictor::loadExportedPredictor(dir);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// async: the training started at one schedule point trains on the pairs and statistics of that
// point (not on what arrives while it runs) and predicts from the next point, with exactly the
// weights the synchronous predictor has right after the first point.
TEST(DvPredictor, AsyncTrainingEqualsSyncOneIntervalLater) {
  PredictorConfig c = small();
  std::mt19937 rng(5);
  std::normal_distribution<float> n(0.0f, 1.0f);
  std::vector<float> probe(kTokenDim * c.seq_len);
  for (float& v : probe) v = n(rng);
  float sync_dv[3], async_dv[3];

  auto sync = agsp::predictor::makePredictor(c, kTokenDim);
  feed(*sync, std::mt19937(1), 1.0f);
  ASSERT_TRUE(interval(*sync, c.interval));
  sync->predict(probe.data(), sync_dv);

  c.async = true;
  auto async = agsp::predictor::makePredictor(c, kTokenDim);
  EXPECT_TRUE(async->asynchronous());
  feed(*async, std::mt19937(1), 1.0f);
  ASSERT_TRUE(interval(*async, c.interval));  // starts the training in the background
  EXPECT_FALSE(async->ready());
  EXPECT_EQ(async->updates(), 0);
  feed(*async, std::mt19937(2), 3.0f);        // other pairs and statistics while it trains
  ASSERT_TRUE(interval(*async, c.interval));  // hands it over, starts the next one
  ASSERT_TRUE(async->ready());
  EXPECT_EQ(async->updates(), c.updates);
  async->predict(probe.data(), async_dv);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(sync_dv[k], async_dv[k]) << k;

  // A checkpoint taken while a training runs holds its result: the copy hands over the same
  // weights at the next point as the original.
  std::stringstream state;
  async->save(state);
  auto copy = agsp::predictor::makePredictor(c, kTokenDim);
  copy->load(state);
  ASSERT_TRUE(interval(*async, c.interval));
  ASSERT_TRUE(interval(*copy, c.interval));
  EXPECT_EQ(async->updates(), 2 * c.updates);
  EXPECT_EQ(copy->updates(), 2 * c.updates);
  float a[3], b[3];
  async->predict(probe.data(), a);
  copy->predict(probe.data(), b);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(a[k], b[k]) << k;
  EXPECT_NE(a[0], async_dv[0]);  // the second training changed the weights
}

// Every kind behind the interface: not ready (zeros) until its first schedule point, learned
// kinds fit the linear law better than the naive ones afterwards, and an export loads back to
// the same predictions.
TEST(DvPredictor, EveryKindTrainsExportsAndReloads) {
  std::mt19937 rng(9);
  std::normal_distribution<float> n(0.0f, 1.0f);
  std::vector<float> probe(kTokenDim * 5);
  for (float& v : probe) v = n(rng);
  const float truth0 = 0.5f * probe[0] - 0.2f * probe[probe.size() - 1];
  for (const std::string kind : {"agsp", "kalman", "zero", "last"}) {
    SCOPED_TRACE(kind);
    PredictorConfig c = small();
    c.kind = kind;
    c.updates = 300;
    auto p = agsp::predictor::makePredictor(c, kTokenDim);
    EXPECT_EQ(p->kind(), kind);
    float dv[3] = {9, 9, 9};
    if (kind == "agsp" || kind == "kalman") {
      EXPECT_FALSE(p->ready());
      p->predict(probe.data(), dv);
      EXPECT_EQ(dv[0], 0.0f);
    }
    feed(*p, std::mt19937(1), 1.0f);
    interval(*p, c.interval);
    EXPECT_TRUE(p->ready());
    p->predict(probe.data(), dv);
    if (kind == "kalman") {
      EXPECT_NEAR(dv[0], truth0, 1e-2);  // the law is linear
    }
    if (kind == "agsp") {
      EXPECT_EQ(p->updates(), c.updates);
      EXPECT_TRUE(std::isfinite(p->lastLoss()));
    }
    if (kind == "zero") {
      EXPECT_EQ(dv[0], 0.0f);
    }
    if (p->exportFile().empty()) continue;  // naive kinds have no weights to export
    const std::string dir = freshDir("export_" + kind);
    writePolicyJson(dir, p->exportTo(dir));
    EXPECT_FALSE(fs::exists(dir + "/" + p->exportFile() + ".tmp"));
    const auto e = agsp::predictor::loadExportedPredictor(dir);
    EXPECT_EQ(e.config.kind, kind);
    EXPECT_EQ(e.token_dim, kTokenDim);
    ASSERT_TRUE(e.predictor->ready());
    float back[3];
    e.predictor->predict(probe.data(), back);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(back[k], dv[k]) << k;
  }
}

// A damaged or replaced weights file is refused by its checksum; an export without a checksum
// loads (older runs) but warns; exports of features that left the suite are refused by name;
// a policy.json cannot point outside its run.
TEST(DvPredictor, ExportsAreCheckedBeforeTheyPredict) {
  PredictorConfig c = small();
  auto p = agsp::predictor::makePredictor(c, kTokenDim);
  feed(*p, std::mt19937(1), 1.0f);
  interval(*p, c.interval);
  const std::string dir = freshDir("checked");
  const std::string entry = p->exportTo(dir);
  writePolicyJson(dir, entry);
  ASSERT_EQ(loadError(dir), "");
  {
    std::fstream f(dir + "/predictor.pt", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(200);
    f.put('\x55');
  }
  EXPECT_NE(loadError(dir).find("predictor weights"), std::string::npos) << loadError(dir);

  // Without the checksum field the same damaged file is not caught by it, but it warns.
  std::string unchecked = entry;
  const auto at = unchecked.find(", \"file_fnv1a\"");
  unchecked.erase(at, unchecked.find(',', at + 2) - at);
  p->exportTo(dir);  // intact weights again
  writePolicyJson(dir, unchecked);
  testing::internal::CaptureStderr();
  EXPECT_EQ(loadError(dir), "");
  EXPECT_NE(testing::internal::GetCapturedStderr().find("no checksum"), std::string::npos);

  for (const std::string removed : {"foot_force", "provisional_action"}) {
    std::string old = entry;
    old.insert(old.size() - 1, ", \"" + removed + "\": true");
    writePolicyJson(dir, old);
    EXPECT_NE(loadError(dir).find(removed), std::string::npos) << loadError(dir);
  }
  std::string outside = entry;
  outside.replace(outside.find("\"predictor.pt\""), 14, "\"../predictor.pt\"");
  writePolicyJson(dir, outside);
  EXPECT_NE(loadError(dir).find("must name a file in the run"), std::string::npos);
}

TEST(DvPredictor, ConfigsAreValidatedByName) {
  PredictorConfig c = small();
  c.kind = "oracle";
  EXPECT_THROW(agsp::predictor::makePredictor(c, kTokenDim), std::invalid_argument);
  c = small();
  c.kind = "kalman";
  c.async = true;
  try {
    agsp::predictor::makePredictor(c, kTokenDim);
    ADD_FAILURE() << "an asynchronous Kalman baseline was made";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("predictor_async"), std::string::npos) << e.what();
  }
}

// A pair set survives its file exactly; a damaged or cut file is refused by name before it
// allocates what a damaged count claims.
TEST(PairSet, RoundTripsAndRefusesDamage) {
  agsp::predictor::PairSet s;
  s.legs = 4;
  s.seq_len = 2;
  s.token_dim = agsp::predictor::TokenFeed::tokenDimFor(4);
  const int rows = 7;
  for (int i = 0; i < rows * s.windowSize(); ++i) s.windows.push_back(0.01f * i);
  for (int i = 0; i < 3 * rows; ++i) {
    s.targets.push_back(0.1f * i);
    s.world.push_back(-0.1f * i);
  }
  for (int i = 0; i < rows; ++i) {
    s.yaw_cs.push_back(std::cos(0.3f * i));
    s.yaw_cs.push_back(std::sin(0.3f * i));
  }
  s.episode_start = {0, 4};
  s.env_steps = 8;
  const std::string path = freshDir("pairs") + "/a.pairs";
  agsp::predictor::savePairSet(s, path);
  const auto back = agsp::predictor::loadPairSet(path);
  EXPECT_EQ(back.windows, s.windows);
  EXPECT_EQ(back.targets, s.targets);
  EXPECT_EQ(back.world, s.world);
  EXPECT_EQ(back.yaw_cs, s.yaw_cs);
  EXPECT_TRUE(back.run_pred.empty());
  EXPECT_EQ(back.episode_start, s.episode_start);
  EXPECT_EQ(back.env_steps, 8);
  EXPECT_EQ(back.rows(), rows);

  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream o;
    o << in.rdbuf();
    bytes = o.str();
  }
  // The trailer is the suite's one file checksum (the one exports and checkpoints carry).
  std::uint64_t trailer = 0;
  std::memcpy(&trailer, bytes.data() + bytes.size() - sizeof(trailer), sizeof(trailer));
  EXPECT_EQ(trailer, agsp::leg_controller::bytesChecksum(bytes.substr(0, bytes.size() - 8)));
  // Another version (version 1 had another checksum basis) is refused by its version.
  std::string older = bytes;
  const std::uint32_t v1 = 1;
  std::memcpy(older.data() + 4, &v1, sizeof(v1));
  std::ofstream(path, std::ios::binary | std::ios::trunc) << older;
  try {
    agsp::predictor::loadPairSet(path);
    ADD_FAILURE() << "a version-1 pair set was loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("version 1 is not supported"), std::string::npos)
        << e.what();
  }
  std::string damaged = bytes;
  damaged[40] ^= 0x10;
  std::ofstream(path, std::ios::binary | std::ios::trunc) << damaged;
  EXPECT_THROW(agsp::predictor::loadPairSet(path), std::runtime_error);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes.substr(0, bytes.size() / 2);
  EXPECT_THROW(agsp::predictor::loadPairSet(path), std::runtime_error);

  s.yaw_cs.pop_back();  // inconsistent arrays are never written
  EXPECT_THROW(agsp::predictor::savePairSet(s, path + "2"), std::runtime_error);
  EXPECT_FALSE(fs::exists(path + "2"));
}
