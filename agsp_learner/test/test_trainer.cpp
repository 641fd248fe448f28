#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "../src/cli_args.h"  // header-only, the tools' option parser
#include "agsp_learner/evaluator.h"
#include "agsp_learner/global_predictor.h"
#include "agsp_learner/predictor_feed.h"
#include "agsp_learner/predictor_refine.h"
#include "agsp_learner/replay_buffer.h"
#include "agsp_learner/td3.h"
#include "agsp_learner/trainer.h"
#include "agsp_leg_controller/file_checksum.h"
#include "agsp_leg_controller/policy_runtime.h"
#include "agsp_sim/ant_env.h"

namespace fs = std::filesystem;
using agsp::learner::Td3;
using agsp::learner::TrainConfig;
using agsp::learner::Trainer;

namespace {

std::string freshDir(const std::string& name) {
  const std::string d = testing::TempDir() + "agsp_trainer_" + name;
  fs::remove_all(d);
  return d;
}

TrainConfig small() {
  TrainConfig c;
  c.legs = 4;
  c.steps = 1200;
  c.warmup_steps = 200;
  c.hidden = {32, 32};
  c.batch = 32;
  c.max_episode_steps = 150;
  c.eval_interval = 400;
  c.eval_episodes = 1;
  c.checkpoint_interval = 300;
  c.replay_capacity = 5000;
  c.seed = 3;
  // A small predictor so that agsp runs stay fast in tests.
  c.agsp_layers = 1;
  c.agsp_d_model = 8;
  c.agsp_heads = 2;
  c.agsp_batch = 16;
  c.predictor_interval = 200;
  c.predictor_updates = 5;
  return c;
}

// The refinement tests' source: small() as a 600-step agsp run, trained into freshDir(name).
std::string trainedAgspRun(const std::string& name, TrainConfig* config) {
  *config = small();
  config->method = "agsp";
  config->steps = 600;
  const std::string d = freshDir(name);
  Trainer(*config, d, false, nullptr).run();
  return d;
}

std::vector<std::string> lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

std::string fileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The plain files of a run directory (not best/) copied into `to`, which must exist.
void copyRunFiles(const std::string& from, const std::string& to) {
  for (const auto& f : fs::directory_iterator(from))
    if (f.is_regular_file()) fs::copy_file(f.path(), to + "/" + f.path().filename().string());
}

// Drops the wall-clock columns (wall_s, updates_per_s / wall_s), which legitimately differ.
std::string withoutTimes(std::string line, int drop_from_end) {
  for (int i = 0; i < drop_from_end; ++i) line = line.substr(0, line.find_last_of(','));
  return line;
}

}  // namespace

// mirror: after each step's own rows come its mirror image's, and module p(i) of the mirror
// image sees what module i saw, reflected: body signs, the other legs in the opposite order
// (hips negated), the prediction (x, -y, z), the same reward and the mirrored action.
TEST(Trainer, MirrorStoresEveryStepsMirrorImage) {
  TrainConfig c = small();
  c.method = "agsp";
  c.critic = "joint";
  c.mirror = true;
  c.steps = 600;
  c.replay_capacity = 4000;  // 1000 steps of 4 legs: the mirror images get as much again
  const std::string d = freshDir("mirror_rows");
  Trainer t(c, d, false, nullptr);
  t.run();
  const auto& rb = t.replay();
  const int n = c.legs;
  ASSERT_EQ(rb.size(), 2 * n * c.steps);
  EXPECT_EQ(rb.capacity(), 2 * 4000);
  agsp::sim::AntEnvConfig env;
  const auto view = agsp::learner::makeModuleView(agsp::sim::AntEnv(env).legs());
  const agsp::learner::TokenMirror mirror(view, false, false);
  const float body_sign[11] = {1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1};
  const float joint_sign[4] = {-1, 1, -1, 1};
  bool saw_prediction = false;
  for (long step = 0; step < c.steps; step += 37) {
    for (int i = 0; i < n; ++i) {
      const std::int64_t own = 2 * n * step + i, image = 2 * n * step + n + mirror.mirrorLeg(i);
      const float* o = rb.obsRow(own);
      const float* m = rb.obsRow(image);
      EXPECT_EQ(rb.reward(own), rb.reward(image));
      EXPECT_EQ(rb.notDone(own), rb.notDone(image));
      EXPECT_EQ(rb.actRow(image)[0], -rb.actRow(own)[0]);
      EXPECT_EQ(rb.actRow(image)[1], rb.actRow(own)[1]);
      for (int k = 0; k < 11; ++k) EXPECT_NEAR(m[k], body_sign[k] * o[k], 1e-5) << step << " " << k;
      for (int k = 0; k < n; ++k) {
        // slot k of module p(i) is leg p(i) + k of the image, leg p(p(i) + k) of the original
        const int leg = mirror.mirrorLeg((mirror.mirrorLeg(i) + k) % n);
        const int slot = ((leg - i) % n + n) % n;
        for (int v = 0; v < 4; ++v)
          EXPECT_NEAR(m[11 + 4 * k + v], joint_sign[v] * o[11 + 4 * slot + v], 1e-5)
              << step << " leg " << i << " slot " << k;
      }
      const float* dv = o + 11 + 4 * n;
      EXPECT_EQ(m[11 + 4 * n], dv[0]);
      EXPECT_EQ(m[12 + 4 * n], -dv[1]);
      EXPECT_EQ(m[13 + 4 * n], dv[2]);
      saw_prediction = saw_prediction || dv[0] != 0.0f;
    }
  }
  EXPECT_TRUE(saw_prediction);  // the dV slots were compared after the predictor trained
  c.mirror = true;
  Trainer outside(c, freshDir("mirror_outside"), false, nullptr);
  agsp::sim::AntEnv e(env);
  const auto& s0 = e.reset(1);
  const double zero[3] = {0, 0, 0}, action[8] = {};
  const auto r = e.step(action, 8);
  EXPECT_THROW(outside.addStep(0, s0, zero, action, e.state(), zero, r), std::invalid_argument);
}

TEST(Trainer, ResumeReproducesTheUninterruptedRun) {
  // "@600": the checkpoint falls on a schedule point (training at 400, 600, ...), where the
  // observation the next action sees was predicted before that step's training or hand-over.
  for (const char* method : {"baseline", "centralized", "agsp", "kalman", "joint", "async",
                             "provisional", "mirror", "mirror_centralized", "provisional2",
                             "agsp@600", "async@600", "kalman@600", "mirror@600"}) {
    TrainConfig c = small();
    std::string m = method;
    const long stop = m.find("@600") != std::string::npos ? 600 : 500;
    m = m.substr(0, m.find('@'));
    c.mirror = m.rfind("mirror", 0) == 0;
    if (m == "mirror") m = "provisional";  // every token block mirrored, with the joint critic
    if (m == "mirror_centralized") m = "centralized";
    if (m == "provisional2") {  // the predictor predicts between the provisional action's passes
      m = "provisional";
      c.agsp_provisional_passes = 2;
    }
    if (c.mirror) c.critic = "joint";
    c.method = (m == "kalman" || m == "async" || m == "provisional") ? "agsp"
               : (m == "joint")                                      ? "baseline"
                                                                     : m;
    c.agsp_provisional_action = m == "provisional";
    if (m == "kalman") c.predictor = "kalman";
    // The checkpoint at 500 falls inside a training started at 400 (the first schedule point).
    if (m == "async") c.predictor_async = true;
    if (m == "joint") c.critic = "joint";
    const std::string a = freshDir(std::string("full_") + method), b = freshDir(std::string("resumed_") + method);
    Trainer full(c, a, false, nullptr);
    full.run();
    {
      Trainer first(c, b, false, nullptr);
      first.stopAfter(stop);  // stops mid-episode (episodes last <= 150 steps) after a checkpoint
      first.run();
      EXPECT_EQ(first.envSteps(), stop);
    }
    // A killed process may have written rows after its last checkpoint: resume drops them.
    std::ofstream(b + "/metrics.csv", std::ios::app) << "999,999,junk\n";
    Trainer resumed(c, b, true, nullptr);
    EXPECT_EQ(resumed.envSteps(), stop);
    resumed.run();
    EXPECT_EQ(resumed.envSteps(), 1200);
    for (auto net : {Td3::Net::kActor, Td3::Net::kCritic, Td3::Net::kActorTarget, Td3::Net::kCriticTarget}) {
      EXPECT_EQ(full.td3().parameters(net), resumed.td3().parameters(net)) << method;
    }
    const auto ma = lines(a + "/metrics.csv"), mb = lines(b + "/metrics.csv");
    ASSERT_EQ(ma.size(), mb.size()) << method;
    ASSERT_GT(ma.size(), 5u);
    for (std::size_t i = 1; i < ma.size(); ++i) EXPECT_EQ(withoutTimes(ma[i], 2), withoutTimes(mb[i], 2)) << i;
    if (c.method == "agsp") {
      const auto pa = lines(a + "/prediction.csv"), pb = lines(b + "/prediction.csv");
      ASSERT_EQ(pa.size(), 4u) << method;
      EXPECT_EQ(pa, pb) << method;
    }
    const auto ea = lines(a + "/eval.csv"), eb = lines(b + "/eval.csv");
    ASSERT_EQ(ea.size(), 4u);  // header + evaluations at 400, 800, 1200
    ASSERT_EQ(ea.size(), eb.size());
    for (std::size_t i = 1; i < ea.size(); ++i) EXPECT_EQ(withoutTimes(ea[i], 1), withoutTimes(eb[i], 1));
    // best/ holds the policy of the best evaluation, also across the resume.
    std::string best_steps;
    double best = -1e300;
    for (std::size_t i = 1; i < ea.size(); ++i) {
      std::stringstream row(ea[i]);
      std::string steps, episodes, ret;
      std::getline(row, steps, ',');
      std::getline(row, episodes, ',');
      std::getline(row, ret, ',');
      if (std::stod(ret) > best) {
        best = std::stod(ret);
        best_steps = steps;
      }
    }
    const auto ja = lines(a + "/best/policy.json"), jb = lines(b + "/best/policy.json");
    EXPECT_EQ(ja, jb) << method;
    bool found = false;
    for (const auto& l : ja) found = found || l.find("\"env_steps\": " + best_steps + ",") != std::string::npos;
    EXPECT_TRUE(found) << method << ": best/ is not the policy of the best evaluation (" << best_steps << ")";
    EXPECT_NO_THROW(agsp::leg_controller::PolicyRuntime(a + "/best")) << method;
  }
}

TEST(Trainer, RefusesAnExistingRunAndAMismatchedResume) {
  TrainConfig c = small();
  c.steps = 300;
  const std::string d = freshDir("refuse");
  Trainer(c, d, false, nullptr).run();
  EXPECT_THROW(Trainer(c, d, false, nullptr), std::runtime_error);
  TrainConfig other = c;
  other.batch = 16;
  EXPECT_THROW(Trainer(other, d, true, nullptr), std::runtime_error);
  c.steps = 400;  // only steps may change
  EXPECT_NO_THROW(Trainer(c, d, true, nullptr));
  // A corrupt checkpoint is reported, not silently ignored.
  std::ofstream(d + "/checkpoint.bin", std::ios::trunc) << "garbage";
  EXPECT_THROW(Trainer(c, d, true, nullptr), std::runtime_error);
  TrainConfig bad = small();
  bad.predictor = "oracle";
  EXPECT_THROW(Trainer(bad, freshDir("oracle"), false, nullptr), std::invalid_argument);
}

TEST(EvalSetup, ARunIsEvaluatedInItsOwnEnvironment) {
  // small(): 150-step episodes and another success threshold, where the defaults are 1000 / 1500.
  TrainConfig c = small();
  c.steps = 400;  // the evaluation at 400 exports policy.json
  c.success_threshold = 200.0;
  const std::string d = freshDir("eval_setup");
  Trainer(c, d, false, nullptr).run();
  for (const std::string& run : {d, d + "/policy.json"}) {
    const agsp::learner::EvalSetup e = agsp::learner::evalSetup(run, 0);
    EXPECT_EQ(e.env.max_steps, 150) << run;
    EXPECT_EQ(e.env.model.legs, c.legs) << run;
    EXPECT_EQ(e.success_threshold, 200.0) << run;
    EXPECT_EQ(e.dir, d) << run;
    ASSERT_TRUE(e.config.has_value()) << run;
    EXPECT_EQ(e.config->method, c.method) << run;
  }
  agsp::leg_controller::PolicyRuntime policy(d);
  const auto r = agsp::learner::evaluate(
      agsp::learner::evalSetup(d, 0).env, agsp::learner::agentKindOf(c.method),
      [&policy](const float* o, int rows, float* out) { policy.act(o, rows, out); }, 2, 7);
  EXPECT_LE(r.mean_length, 150.0);
  // Without a config.yaml (a bare exported policy): the defaults.
  const std::string bare = freshDir("eval_setup_bare");
  fs::create_directories(bare);
  fs::copy_file(d + "/policy.json", bare + "/policy.json");
  const agsp::learner::EvalSetup e = agsp::learner::evalSetup(bare, 4);
  EXPECT_EQ(e.env.max_steps, agsp::sim::AntEnvConfig{}.max_steps);
  EXPECT_EQ(e.success_threshold, 1500.0);
  EXPECT_EQ(e.env.model.legs, 4);
  EXPECT_FALSE(e.config.has_value());
}

TEST(Trainer, OneTrainerPerRunDirectory) {
  TrainConfig c = small();
  c.steps = 300;
  const std::string d = freshDir("locked");
  {
    Trainer first(c, d, false, nullptr);
    try {
      Trainer second(c, d, true, nullptr);
      FAIL() << "a second trainer took a run directory in use";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("in use by another trainer"), std::string::npos)
          << e.what();
    }
    first.run();
  }
  EXPECT_NO_THROW(Trainer(c, d, true, nullptr));  // released with the first trainer
}

namespace {

// Overwrites `bytes` at `at` in a checkpoint; with `reseal`, the checksum is made to match again.
void damageCheckpoint(const std::string& path, std::size_t at, const std::string& bytes,
                      bool reseal) {
  std::string file = fileBytes(path);
  ASSERT_LE(at + bytes.size(), file.size() - 8);
  file.replace(at, bytes.size(), bytes);
  if (reseal) {
    // The format's checksum (its last 8 bytes): FNV-1a 64 of every byte before them.
    const std::uint64_t h = agsp::leg_controller::bytesChecksum(file.substr(0, file.size() - 8));
    file.replace(file.size() - 8, 8, reinterpret_cast<const char*>(&h), 8);
  }
  std::ofstream(path, std::ios::binary | std::ios::trunc) << file;
}

std::string resumeRefusal(const TrainConfig& c, const std::string& d) {
  try {
    Trainer(c, d, true, nullptr);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// One byte changed anywhere (here in the middle of the file, inside the networks or the replay
// buffer, where no field check would notice) refuses the resume by its checksum.
TEST(Trainer, ACheckpointWithAChangedByteIsRefusedByItsChecksum) {
  TrainConfig c = small();
  c.steps = 300;
  const std::string d = freshDir("changed_byte"), path = d + "/checkpoint.bin";
  Trainer(c, d, false, nullptr).run();
  const std::string intact = fileBytes(path);
  EXPECT_EQ(resumeRefusal(c, d), "");
  const std::size_t middle = intact.size() / 2;
  damageCheckpoint(path, middle, std::string(1, static_cast<char>(intact[middle] ^ 0x10)), false);
  const std::string why = resumeRefusal(c, d);
  EXPECT_NE(why.find("checksum mismatch"), std::string::npos) << why;
  EXPECT_NE(why.find(path), std::string::npos) << why;
  // Cut short: the same refusal (the trailer moved).
  std::ofstream(path, std::ios::binary | std::ios::trunc) << intact.substr(0, intact.size() - 100);
  EXPECT_NE(resumeRefusal(c, d).find("checksum mismatch"), std::string::npos);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << intact;
  EXPECT_EQ(resumeRefusal(c, d), "") << "the intact file must resume";
}

// Fields are stored in the machine's byte order: a checkpoint from a machine of the other order
// (its magic reads byte-swapped) is refused by that name, not as an unknown file.
TEST(Trainer, ACheckpointOfTheOtherByteOrderIsRefusedByName) {
  TrainConfig c = small();
  c.steps = 300;
  const std::string d = freshDir("byte_order"), path = d + "/checkpoint.bin";
  Trainer(c, d, false, nullptr).run();
  const std::string intact = fileBytes(path);
  std::string swapped = intact;
  std::reverse(swapped.begin(), swapped.begin() + 4);  // the magic as the other order writes it
  std::ofstream(path, std::ios::binary | std::ios::trunc) << swapped;
  const std::string why = resumeRefusal(c, d);
  EXPECT_NE(why.find("other byte order"), std::string::npos) << why;
  std::ofstream(path, std::ios::binary | std::ios::trunc) << std::string(4, 'x') + intact.substr(4);
  EXPECT_NE(resumeRefusal(c, d).find("is not an agsp_train checkpoint"), std::string::npos);
}

// An export writes policy.pt, then the predictor, then policy.json: a process killed in between
// leaves weights that are not the ones policy.json (and the other file) were written with. Each
// file's checksum in policy.json refuses such a pair by name; exports without it still load.
TEST(Trainer, AnExportsFilesMustBeTheOnesItsPolicyJsonWasWrittenWith) {
  TrainConfig c = small();
  c.method = "agsp";
  c.steps = 400;
  const std::string d = freshDir("export_pair"), other = freshDir("export_other");
  Trainer(c, d, false, nullptr).run();
  c.seed = 4;
  Trainer(c, other, false, nullptr).run();
  const YAML::Node j = YAML::LoadFile(d + "/policy.json");
  ASSERT_TRUE(j["weights_fnv1a"]);
  ASSERT_TRUE(j["predictor"]["file_fnv1a"]);
  EXPECT_EQ(
      j["weights_fnv1a"].as<std::string>(),
      agsp::leg_controller::checksumHex(agsp::leg_controller::fileChecksum(d + "/policy.pt")));
  const TrainConfig back = agsp::learner::loadRunConfig(d);
  agsp::sim::AntEnvConfig env;
  const auto view = agsp::learner::makeModuleView(agsp::sim::AntEnv(env).legs());
  const int token_dim = agsp::learner::PredictorFeed(view, back).tokenDim();
  EXPECT_NO_THROW(agsp::leg_controller::PolicyRuntime{d});
  EXPECT_NO_THROW(agsp::learner::GlobalPredictor::fromRun(d, back, token_dim));
  const auto mixed = [&](const std::string& file) {
    const std::string m = freshDir("export_mixed");
    fs::create_directories(m);
    copyRunFiles(d, m);
    fs::copy_file(other + "/" + file, m + "/" + file, fs::copy_options::overwrite_existing);
    return m;
  };
  const std::string why = "is not the file its policy.json was written with";
  try {
    agsp::leg_controller::PolicyRuntime runtime(mixed("policy.pt"));
    ADD_FAILURE() << "ran another export's policy.pt";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("policy.pt"), std::string::npos) << e.what();
  }
  try {
    agsp::learner::GlobalPredictor::fromRun(mixed("predictor.pt"), back, token_dim);
    ADD_FAILURE() << "predicted with another export's predictor.pt";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
  }
  // An export from before the checksums (no such fields) loads as before.
  const std::string old = mixed("policy.pt");
  std::string text = fileBytes(old + "/policy.json");
  const std::string field = "\"weights_fnv1a\": \"" + j["weights_fnv1a"].as<std::string>() + "\",";
  ASSERT_NE(text.find(field), std::string::npos);
  text.erase(text.find(field), field.size());
  std::ofstream(old + "/policy.json", std::ios::trunc) << text;
  EXPECT_NO_THROW(agsp::leg_controller::PolicyRuntime{old});
  const std::string old_predictor = mixed("predictor.pt");
  text = fileBytes(old_predictor + "/policy.json");
  const std::string predictor_field =
      "\"file_fnv1a\": \"" + j["predictor"]["file_fnv1a"].as<std::string>() + "\", ";
  ASSERT_NE(text.find(predictor_field), std::string::npos);
  text.erase(text.find(predictor_field), predictor_field.size());
  std::ofstream(old_predictor + "/policy.json", std::ios::trunc) << text;
  EXPECT_NO_THROW(agsp::learner::GlobalPredictor::fromRun(old_predictor, back, token_dim));
}

TEST(Trainer, ACheckpointWithADamagedLengthIsRefusedBeforeAllocating) {
  TrainConfig c = small();
  c.steps = 300;
  const std::string d = freshDir("damaged_length");
  Trainer(c, d, false, nullptr).run();
  // The config string's length (after magic and version) claims 1 GiB in a file of a few MB;
  // resealed, so the checksum passes and the length check itself is what refuses it.
  const std::uint64_t huge = 1ULL << 30;
  damageCheckpoint(d + "/checkpoint.bin", 2 * sizeof(std::uint32_t),
                   std::string(reinterpret_cast<const char*>(&huge), sizeof(huge)), true);
  const std::string why = resumeRefusal(c, d);
  EXPECT_NE(why.find("bad string length"), std::string::npos) << why;
}

// A CSV shorter than at the checkpoint (a file restored from elsewhere) refuses the resume, and
// the refusal changes no file: rows after the checkpoint in the others are kept for a look.
TEST(Trainer, ARefusedResumeLeavesTheRunsFilesAsTheyWere) {
  TrainConfig c = small();
  c.steps = 600;  // evaluations at 400 and 600
  const std::string d = freshDir("refused_resume");
  Trainer(c, d, false, nullptr).run();
  std::ofstream(d + "/metrics.csv", std::ios::app) << "999,999,junk\n";  // after the checkpoint
  const auto eval = lines(d + "/eval.csv");
  ASSERT_GE(eval.size(), 2u);
  {
    std::ofstream cut(d + "/eval.csv", std::ios::trunc);
    for (std::size_t i = 0; i + 1 < eval.size(); ++i) cut << eval[i] << "\n";  // its last row lost
  }
  const std::string metrics = fileBytes(d + "/metrics.csv"), evals = fileBytes(d + "/eval.csv"),
                    checkpoint = fileBytes(d + "/checkpoint.bin");
  try {
    Trainer(c, d, true, nullptr);
    FAIL() << "resumed with an eval.csv shorter than at the checkpoint";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("eval.csv is shorter than at the checkpoint"),
              std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(fileBytes(d + "/metrics.csv") == metrics)
      << "metrics.csv was cut by a refused resume";
  EXPECT_TRUE(fileBytes(d + "/eval.csv") == evals);
  EXPECT_TRUE(fileBytes(d + "/checkpoint.bin") == checkpoint);
}

// The thesis's schedule: exactly predictor_updates updates after every predictor_interval
// policy learning steps (learning starts after the warm-up), none in between.
TEST(Trainer, PredictorTrainsOnSchedule) {
  TrainConfig c = small();
  c.method = "agsp";
  c.steps = 900;  // 700 learning steps after the 200-step warm-up
  c.predictor_interval = 200;
  c.predictor_updates = 7;
  Trainer t(c, freshDir("schedule"), false, nullptr);
  t.stopAfter(399);  // 199 learning steps: not trained yet
  t.run();
  ASSERT_NE(t.predictor(), nullptr);
  EXPECT_FALSE(t.predictor()->ready());
  EXPECT_EQ(t.predictor()->updates(), 0);
  t.stopAfter(1);  // the 200th learning step
  t.run();
  EXPECT_TRUE(t.predictor()->ready());
  EXPECT_EQ(t.predictor()->updates(), 7);
  t.stopAfter(1000);
  t.run();  // learning steps 201..700: trainings at 400 and 600
  EXPECT_EQ(t.predictor()->updates(), 21);
}

// predictor_async: the training started at one schedule point trains on the pairs and statistics
// of that point (not on what arrives while it runs) and predicts from the next point, with exactly
// the weights the synchronous predictor has right after the first point.
TEST(GlobalPredictor, AsyncTrainingEqualsSyncOneIntervalLater) {
  TrainConfig c = small();
  c.method = "agsp";
  c.predictor_interval = 50;
  c.predictor_updates = 40;
  const int token_dim = 6, window = token_dim * c.agsp_seq_len;
  std::mt19937 rng(5);
  std::normal_distribution<float> n(0.0f, 1.0f);
  auto feed = [&](agsp::learner::GlobalPredictor& g, std::mt19937 r, float scale) {
    std::vector<float> w(window), y(3);
    for (int i = 0; i < 300; ++i) {
      for (float& v : w) v = scale * n(r);
      for (int k = 0; k < 3; ++k) y[k] = 0.5f * w[k] - 0.2f * w[window - 1 - k];
      g.observeToken(w.data());
      g.addPair(w.data(), y.data());
    }
  };
  auto interval = [&](agsp::learner::GlobalPredictor& g) {
    bool trained = false;
    for (int i = 0; i < c.predictor_interval; ++i) trained = g.learningStep();
    return trained;
  };
  std::vector<float> probe(window);
  for (float& v : probe) v = n(rng);
  float sync_dv[3], async_dv[3];

  agsp::learner::GlobalPredictor sync(c, token_dim);
  feed(sync, std::mt19937(1), 1.0f);
  ASSERT_TRUE(interval(sync));
  sync.predict(probe.data(), sync_dv);

  c.predictor_async = true;
  agsp::learner::GlobalPredictor async(c, token_dim);
  feed(async, std::mt19937(1), 1.0f);
  ASSERT_TRUE(interval(async));  // starts the training in the background
  EXPECT_FALSE(async.ready());
  EXPECT_EQ(async.updates(), 0);
  feed(async, std::mt19937(2), 3.0f);  // other pairs and statistics while it trains
  ASSERT_TRUE(interval(async));        // hands it over, starts the next one
  ASSERT_TRUE(async.ready());
  EXPECT_EQ(async.updates(), c.predictor_updates);
  async.predict(probe.data(), async_dv);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(sync_dv[k], async_dv[k]) << k;

  // A checkpoint taken while a training runs holds its result: the copy hands over the same
  // weights at the next point as the original.
  std::stringstream state;
  async.save(state);
  agsp::learner::GlobalPredictor copy(c, token_dim);
  copy.load(state);
  ASSERT_TRUE(interval(async));
  ASSERT_TRUE(interval(copy));
  EXPECT_EQ(async.updates(), 2 * c.predictor_updates);
  EXPECT_EQ(copy.updates(), 2 * c.predictor_updates);
  float a[3], b[3];
  async.predict(probe.data(), a);
  copy.predict(probe.data(), b);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(a[k], b[k]) << k;
  EXPECT_NE(a[0], async_dv[0]);  // the second training changed the weights
}

// A prediction is made from the window ending at step t and scored against v_{t+1} - v_t:
// the window never contains the step it predicts.
TEST(PredictorFeed, IsCausal) {
  agsp::sim::AntEnvConfig cfg;
  cfg.reset_noise = false;  // start facing +x at rest: heading frame == world frame at step 0
  agsp::sim::AntEnv env(cfg);
  const auto view = agsp::learner::makeModuleView(env.legs());
  agsp::learner::PredictorFeed feed(view, 5);
  EXPECT_EQ(feed.tokenDim(), 27 + 8);
  env.reset(1);
  feed.start(env.state());
  const int td = feed.tokenDim(), last = 4 * td;
  EXPECT_FLOAT_EQ(feed.window()[last + 0], 0.75f);                     // token: torso z first
  for (int i = 0; i < 4 * td; ++i) EXPECT_EQ(feed.window()[i], 0.0f);  // zero-padded history
  const float act[8] = {0.5f, -0.5f, 0.1f, 0.2f, 0.3f, 0.4f, -0.1f, -0.2f};
  std::vector<double> env_action(8);
  view.legActionsToEnv(act, env_action.data());
  const auto before = feed.window();
  env.step(env_action);
  const std::array<double, 3> v1 = env.state().linear_velocity;
  feed.advance(act, env.state());
  EXPECT_EQ(feed.lastWindow(), before);  // the training input ends at step t, not t+1
  for (int k = 0; k < 3; ++k) {
    EXPECT_FLOAT_EQ(feed.lastTargetWorld()[k], static_cast<float>(v1[k]));  // v0 = 0
    EXPECT_FLOAT_EQ(feed.lastTarget()[k], feed.lastTargetWorld()[k]);      // yaw 0 at step t
  }
  // The next token is step t+1's state in its heading frame (a rotation: norms are kept) ...
  EXPECT_NEAR(std::hypot(feed.window()[last + 5], feed.window()[last + 6]), std::hypot(v1[0], v1[1]), 1e-5);
  EXPECT_FLOAT_EQ(feed.window()[last + 7], static_cast<float>(v1[2]));
  EXPECT_FLOAT_EQ(feed.window()[last + 27], 0.5f);    // ... with the actions of step t
  EXPECT_FLOAT_EQ(feed.window()[3 * td + 27], 0.0f);  // the first token had no previous action
  const float h[3] = {1.0f, 0.0f, 0.5f};
  float w[3];
  feed.toWorld(h, w);
  EXPECT_NEAR(std::hypot(w[0], w[1]), 1.0, 1e-6);
  EXPECT_FLOAT_EQ(w[2], 0.5f);
}

// Tokens do not depend on which way the ant faces: yawing the whole state leaves them unchanged.
TEST(PredictorFeed, TokensAreHeadingInvariant) {
  agsp::sim::AntEnvConfig cfg;
  agsp::sim::AntEnv env(cfg);
  const auto view = agsp::learner::makeModuleView(env.legs());
  agsp::learner::PredictorFeed a(view, 5), b(view, 5);
  agsp::sim::AntState s = env.reset(4);
  a.start(s);
  const double yaw = 1.1, c = std::cos(yaw / 2), sn = std::sin(yaw / 2);
  const auto q = s.quaternion;  // q_z(yaw) (x) q
  s.quaternion = {c * q[0] - sn * q[3], c * q[1] - sn * q[2], c * q[2] + sn * q[1], c * q[3] + sn * q[0]};
  const auto v = s.linear_velocity;
  s.linear_velocity = {std::cos(yaw) * v[0] - std::sin(yaw) * v[1], std::sin(yaw) * v[0] + std::cos(yaw) * v[1], v[2]};
  b.start(s);
  for (std::size_t i = 0; i < a.window().size(); ++i) EXPECT_NEAR(a.window()[i], b.window()[i], 1e-5) << i;
}

// agsp_foot_force: each token gains log(1 + |F|) of every leg's contact force, between the body
// values and the actions; a predictor refuses a feed whose tokens are not its own.
TEST(PredictorFeed, FootForceTokens) {
  agsp::sim::AntEnvConfig cfg;
  agsp::sim::AntEnv env(cfg);
  const auto view = agsp::learner::makeModuleView(env.legs());
  agsp::learner::PredictorFeed plain(view, 5), feet(view, 5, true);
  EXPECT_EQ(feet.tokenDim(), 27 + 4 + 8);
  env.reset(2);
  plain.start(env.state());
  feet.start(env.state());
  const float act[8] = {0.5f, -0.5f, 0.1f, 0.2f, 0.3f, 0.4f, -0.1f, -0.2f};
  std::vector<double> env_action(8);
  view.legActionsToEnv(act, env_action.data());
  double total = 0;
  for (int k = 0; k < 20; ++k) {  // the ant falls onto its feet: contact forces appear
    env.step(env_action);
    plain.advance(act, env.state());
    feet.advance(act, env.state());
    for (double f : env.state().foot_force) total += f;
  }
  ASSERT_GT(total, 0.0);
  const int last = 4 * feet.tokenDim(), plain_last = 4 * plain.tokenDim();
  for (int i = 0; i < 27; ++i)
    EXPECT_EQ(feet.window()[last + i], plain.window()[plain_last + i]) << i;
  for (int i = 0; i < 4; ++i) {
    EXPECT_FLOAT_EQ(feet.window()[last + 27 + i],
                    static_cast<float>(std::log1p(env.state().foot_force[i])))
        << i;
  }
  for (int i = 0; i < 8; ++i)
    EXPECT_FLOAT_EQ(feet.window()[last + 31 + i], act[i]) << i;  // actions stay last
  for (int k = 0; k < 3; ++k) EXPECT_EQ(feet.lastTarget()[k], plain.lastTarget()[k]);

  TrainConfig c;
  c.method = "agsp";
  c.agsp_foot_force = true;
  const agsp::learner::GlobalPredictor gp(c, feet.tokenDim());
  EXPECT_TRUE(gp.accepts(feet));
  EXPECT_FALSE(gp.accepts(plain));
  float dv[3];
  EXPECT_THROW(gp.predictWorld(plain, dv), std::invalid_argument);
  gp.predictWorld(feet, dv);  // not trained yet: zeros
  for (float x : dv) EXPECT_EQ(x, 0.0f);

  agsp::sim::AntState bad = env.state();
  bad.foot_force.pop_back();
  EXPECT_THROW(feet.start(bad), std::invalid_argument);
}

// A prediction that is not finite (here a linear model on a finite but huge window; in training
// only diverged weights) must stop the run, not enter every module's observation and the replay
// buffer as NaN.
TEST(GlobalPredictor, NonFinitePredictionIsAnError) {
  TrainConfig c = small();
  c.method = "agsp";
  c.predictor = "kalman";
  c.predictor_interval = 10;
  const int token_dim = 4, window = token_dim * c.agsp_seq_len;
  agsp::learner::GlobalPredictor g(c, token_dim);
  std::mt19937 rng(3);
  std::normal_distribution<float> n(0.0f, 1.0f);
  std::vector<float> w(window), y(3);
  for (int i = 0; i < 200; ++i) {
    for (float& v : w) v = n(rng);
    for (int k = 0; k < 3; ++k) y[k] = 2.0f * w[k] + 1.5f * w[window - 1 - k];
    g.observeToken(w.data());
    g.addPair(w.data(), y.data());
  }
  for (int i = 0; i < c.predictor_interval; ++i) g.learningStep();
  ASSERT_TRUE(g.ready());
  float dv[3];
  g.predict(w.data(), dv);  // an ordinary window predicts
  for (float v : dv) EXPECT_TRUE(std::isfinite(v));
  std::vector<float> huge(window, 3e38f);
  try {
    g.predict(huge.data(), dv);
    ADD_FAILURE() << "a non-finite prediction was returned: " << dv[0] << " " << dv[1] << " "
                  << dv[2];
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("non-finite dV"), std::string::npos) << e.what();
  }
}

// agsp_eval's path (loadRunConfig + fromRun + evaluate) on an exported agsp run: one short
// episode, scored.
static void expectItEvaluatesWithItsPredictor(const std::string& d, const TrainConfig& back,
                                              int token_dim) {
  agsp::sim::AntEnvConfig env;
  env.max_steps = 50;
  const auto p = agsp::learner::GlobalPredictor::fromRun(d, back, token_dim);
  ASSERT_TRUE(p->ready());
  agsp::leg_controller::PolicyRuntime policy(d);
  const auto r = agsp::learner::evaluate(
      env, agsp::learner::AgentKind::kModules,
      [&](const float* o, int n, float* out) { policy.act(o, n, out); }, 1, 5, 1500.0, p.get());
  ASSERT_TRUE(r.has_prediction);
  EXPECT_GT(r.prediction.steps(), 0);
  EXPECT_TRUE(std::isfinite(r.prediction.normalizedError()));
}

// agsp_provisional_action in a training: every token ends with the actor's noise-free action
// for its step (in [-1, 1], zeros only in the padding), the exported predictor has the wider
// tokens and evaluates; external steps (the ROS learner) cannot have them.
TEST(Trainer, ProvisionalActionRunExportsAndEvaluates) {
  TrainConfig c = small();
  c.method = "agsp";
  c.steps = 600;
  c.agsp_provisional_action = true;
  const std::string d = freshDir("provisional_train");
  {
    Trainer t(c, d, false, nullptr);
    t.run();
    ASSERT_TRUE(t.predictor()->ready());
    const agsp::sim::AntState s = agsp::sim::AntEnv(agsp::learner::envConfig(c)).state();
    const std::vector<double> action(2 * c.legs, 0.0);
    Trainer more(c, freshDir("provisional_external"), false, nullptr);
    EXPECT_THROW(more.addStep(0, s, nullptr, action.data(), s, nullptr, {}), std::invalid_argument);
  }
  const TrainConfig back = agsp::learner::loadRunConfig(d);
  EXPECT_TRUE(back.agsp_provisional_action);
  agsp::sim::AntEnvConfig env;
  env.max_steps = 50;
  const auto view = agsp::learner::makeModuleView(agsp::sim::AntEnv(env).legs());
  const agsp::learner::PredictorFeed wide(view, back), plain(view, back.agsp_seq_len);
  const int na = 2 * c.legs, td = wide.tokenDim();
  EXPECT_EQ(td, plain.tokenDim() + na);
  std::vector<float> windows, targets;
  long at = 0;
  const auto rows = Trainer::checkpointPairs(d, 400, &windows, &targets, &at);
  ASSERT_EQ(rows, 400);
  int nonzero = 0;
  for (std::int64_t r = 0; r < rows; ++r) {
    const float* newest = &windows[(static_cast<std::size_t>(r) * 5 + 4) * td];
    for (int i = 0; i < na; ++i) {
      EXPECT_LE(std::abs(newest[td - na + i]), 1.0f);
      nonzero += newest[td - na + i] != 0.0f;
    }
  }
  EXPECT_GT(nonzero, rows * na / 2) << "the newest tokens lack their provisional actions";
  EXPECT_THROW(agsp::learner::GlobalPredictor::fromRun(d, back, plain.tokenDim()),
               std::runtime_error);
  expectItEvaluatesWithItsPredictor(d, back, td);
}

// A foot-force run exports a predictor that agsp_eval's path reloads with the same tokens, and
// a plain feed's token size is refused.
TEST(Trainer, FootForceRunExportsAndReloads) {
  TrainConfig c = small();
  c.method = "agsp";
  c.steps = 600;
  c.agsp_foot_force = true;
  const std::string d = freshDir("foot_force");
  Trainer t(c, d, false, nullptr);
  t.run();
  ASSERT_TRUE(t.predictor()->ready());
  const TrainConfig back = agsp::learner::loadRunConfig(d);
  EXPECT_TRUE(back.agsp_foot_force);
  agsp::sim::AntEnvConfig env;
  env.max_steps = 50;
  const auto view = agsp::learner::makeModuleView(agsp::sim::AntEnv(env).legs());
  const agsp::learner::PredictorFeed feet(view, back), plain(view, back.agsp_seq_len);
  EXPECT_THROW(agsp::learner::GlobalPredictor::fromRun(d, back, plain.tokenDim()),
               std::runtime_error);
  // Another head count has the same weight shapes: the architecture in policy.json refuses it.
  TrainConfig heads = back;
  heads.agsp_heads = back.agsp_heads / 2;
  try {
    agsp::learner::GlobalPredictor::fromRun(d, heads, feet.tokenDim());
    ADD_FAILURE() << "a predictor exported with " << back.agsp_heads << " heads loaded as "
                  << heads.agsp_heads;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("predictor.heads"), std::string::npos) << e.what();
  }
  expectItEvaluatesWithItsPredictor(d, back, feet.tokenDim());
}

TEST(TrainConfig, YamlOverridesAndErrorsNameTheKey) {
  const std::string f = testing::TempDir() + "agsp_cfg.yaml";
  std::ofstream(f) << "batch: 64\nhidden: [128, 64]\nactor_lr: 3.0e-4\n";
  TrainConfig c;
  agsp::learner::applyYamlFile(f, &c);
  EXPECT_EQ(c.batch, 64);
  EXPECT_EQ(c.hidden, (std::vector<int>{128, 64}));
  EXPECT_DOUBLE_EQ(c.actor_lr, 3e-4);
  std::ofstream(f) << "bacth: 64\n";
  try {
    agsp::learner::applyYamlFile(f, &c);
    FAIL() << "unknown key accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bacth"), std::string::npos);
  }
  std::ofstream(f) << "batch: many\n";
  EXPECT_THROW(agsp::learner::applyYamlFile(f, &c), std::invalid_argument);
  // Integers are decimal (yaml-cpp alone reads 0300000 as octal 98304), keys appear once.
  for (const char* text :
       {"steps: 0300000\n", "steps: 0x10\n", "steps: 3.0e5\n", "batch: 64\nbatch: 32\n"}) {
    std::ofstream(f) << text;
    try {
      agsp::learner::applyYamlFile(f, &c);
      FAIL() << "accepted: " << text;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(std::string(text).substr(0, 5)), std::string::npos)
          << e.what();
    }
  }
  std::ofstream(f) << "steps: 300000\n";
  agsp::learner::applyYamlFile(f, &c);
  EXPECT_EQ(c.steps, 300000);
  c = TrainConfig();
  c.legs = 5;
  EXPECT_THROW(agsp::learner::validate(c), std::invalid_argument);
  c = TrainConfig();
  std::ofstream(f) << "agsp_loss: normalized\nagsp_foot_force: true\nagsp_ema: 0.995\n";
  agsp::learner::applyYamlFile(f, &c);
  EXPECT_EQ(c.agsp_loss, "normalized");
  EXPECT_TRUE(c.agsp_foot_force);
  EXPECT_DOUBLE_EQ(c.agsp_ema, 0.995);
  c.agsp_ema = 1.0;
  try {
    agsp::learner::validate(c);
    FAIL() << "agsp_ema 1 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("agsp_ema"), std::string::npos);
  }
  c.agsp_ema = 0.0;
  c.agsp_loss = "huber";
  try {
    agsp::learner::validate(c);
    FAIL() << "unknown agsp_loss accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("agsp_loss"), std::string::npos);
  }
  // The resolved YAML reads back to the same config.
  TrainConfig d = small();
  d.agsp_loss = "normalized";
  d.agsp_foot_force = true;
  d.agsp_ema = 0.99;
  std::ofstream(f) << agsp::learner::toYaml(d);
  TrainConfig e;
  agsp::learner::applyYamlFile(f, &e);
  EXPECT_EQ(agsp::learner::toYaml(e), agsp::learner::toYaml(d));
}

// Smoke test: a short seeded ant4 training must clearly beat the random policy, and the exported
// policy must run in the controller's runtime with the learner's own actions.
TEST(Trainer, Ant4SmokeTrainingBeatsRandomPolicy) {
  TrainConfig c;
  c.legs = 4;
  c.steps = 8000;
  c.warmup_steps = 1000;
  c.hidden = {64, 64};
  c.batch = 100;
  c.max_episode_steps = 200;
  c.eval_interval = 8000;
  c.eval_episodes = 3;
  c.checkpoint_interval = 8000;
  c.replay_capacity = 40000;
  c.seed = 0;
  const std::string d = freshDir("smoke");
  Trainer t(c, d, false, nullptr);
  t.run();

  agsp::sim::AntEnvConfig env;
  env.max_steps = c.max_episode_steps;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<float> u(-1, 1);
  const auto random = agsp::learner::evaluate(
      env, agsp::learner::AgentKind::kModules,
      [&](const float*, int rows, float* out) {
        for (int i = 0; i < 2 * rows; ++i) out[i] = u(rng);
      },
      5, 123);
  agsp::leg_controller::PolicyRuntime policy(d);
  EXPECT_EQ(policy.info().legs, 4);
  EXPECT_EQ(policy.info().obs_dim, 30);
  EXPECT_EQ(policy.info().method, "baseline");
  const auto trained = agsp::learner::evaluate(
      env, agsp::learner::AgentKind::kModules, [&](const float* o, int rows, float* out) { policy.act(o, rows, out); },
      5, 123);
  EXPECT_GT(trained.mean_return, random.mean_return + 100.0)
      << "trained " << trained.mean_return << " vs random " << random.mean_return;

  std::vector<float> obs(4 * 30);
  for (std::size_t i = 0; i < obs.size(); ++i) obs[i] = std::sin(0.37f * i);
  std::vector<float> a(8), b(8);
  t.td3().act(obs.data(), 4, a.data());
  policy.act(obs.data(), 4, b.data());
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(a[i], b[i], 1e-6);
  obs[3] = std::nanf("");
  EXPECT_THROW(policy.act(obs.data(), 4, b.data()), std::invalid_argument);

  EXPECT_TRUE(fs::exists(d + "/config.yaml"));
  EXPECT_GT(lines(d + "/metrics.csv").size(), 10u);
  EXPECT_EQ(lines(d + "/eval.csv").size(), 2u);
}

TEST(PolicyRuntime, RejectsMissingAndMismatchedFiles) {
  EXPECT_THROW(agsp::leg_controller::PolicyRuntime("/nonexistent/run"), std::runtime_error);
  const std::string d = freshDir("badpolicy");
  fs::create_directories(d);
  std::ofstream(d + "/policy.json") << "{\"format\": \"agsp_policy\", \"version\": 1, \"method\": \"baseline\"}";
  try {
    agsp::leg_controller::PolicyRuntime p(d);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("legs"), std::string::npos) << e.what();
  }
  // A sidecar whose dimensions disagree with the weights is refused.
  TrainConfig c = small();
  c.steps = 400;
  const std::string run = freshDir("mismatch");
  Trainer(c, run, false, nullptr).run();
  std::string json;
  {
    std::stringstream s;
    s << std::ifstream(run + "/policy.json").rdbuf();
    json = s.str();
  }
  const auto pos = json.find("\"obs_dim\": 30");
  ASSERT_NE(pos, std::string::npos);
  json.replace(pos, 13, "\"obs_dim\": 46");
  std::ofstream(run + "/policy.json", std::ios::trunc) << json;
  EXPECT_THROW(agsp::leg_controller::PolicyRuntime p(run), std::runtime_error);
}

// Steps simulated elsewhere (the ROS learner's path): storage, episodes, gaps and resume.
namespace {

struct ExternalRun {
  agsp::sim::AntEnv env;
  std::mt19937_64 rng{11};
  std::vector<double> a;
  explicit ExternalRun(const TrainConfig& c) : env([&] {
      agsp::sim::AntEnvConfig e;
      e.model.legs = c.legs;
      e.max_steps = c.max_episode_steps;
      return e;
    }()), a(env.actionDim()) {}
  // One random step fed to the trainer; returns the reward.
  double step(Trainer* t, int env_id = 0) {
    if (env.done() || env.state().step == 0) env.reset(rng());
    const agsp::sim::AntState before = env.state();
    std::uniform_real_distribution<double> u(-0.3, 0.3);  // gentle: episodes do not end by falling
    for (double& v : a) v = u(rng);
    const agsp::sim::StepResult r = env.step(a);
    const double dv[3] = {0.01, 0.0, -0.01};
    t->addStep(env_id, before, dv, a.data(), env.state(), dv, r);
    return r.reward;
  }
};

}  // namespace

TEST(TrainerExternal, LearnsFromFedStepsAndCountsEpisodes) {
  TrainConfig c = small();
  c.steps = 400;
  c.max_episode_steps = 100;
  const std::string dir = freshDir("external");
  Trainer t(c, dir, false, nullptr);
  ExternalRun run(c);
  run.env.reset(5);
  double first_return = 0;
  for (int k = 0; k < 400; ++k) {
    const bool in_first = k < 100;
    const double r = run.step(&t);
    if (in_first) first_return += r;
  }
  EXPECT_TRUE(t.finished());
  EXPECT_EQ(t.envSteps(), 400);
  EXPECT_GT(t.updates(), 0);
  EXPECT_TRUE(std::isfinite(t.lastCriticLoss()));
  const auto rows = lines(dir + "/metrics.csv");
  ASSERT_GE(rows.size(), 2u);
  // First episode: 100 steps unless it fell earlier; its return is the sum of the fed rewards.
  std::stringstream first(rows[1]);
  std::string ep, steps, ret;
  std::getline(first, ep, ',');
  std::getline(first, steps, ',');
  std::getline(first, ret, ',');
  if (std::stol(steps) == 100) {
    EXPECT_NEAR(std::stod(ret), first_return, 1e-4);
  }
  EXPECT_TRUE(fs::exists(dir + "/policy.json"));  // exported at the last step
  EXPECT_TRUE(fs::exists(dir + "/checkpoint.bin"));
  EXPECT_THROW(run.step(&t), std::logic_error);
}

TEST(TrainerExternal, ADivergedStepReachesNeitherTheCriticNorThePredictor) {
  TrainConfig c = small();
  c.method = "agsp";
  c.steps = 360;
  c.max_episode_steps = 1000;
  c.predictor_interval = 40;
  Trainer t(c, freshDir("external_diverged"), false, nullptr);
  ExternalRun run(c);
  run.env.reset(5);
  for (int k = 0; k < 30; ++k) run.step(&t);
  // MuJoCo diverged on this step: the env reports it and terminates, the next state holds NaN.
  const agsp::sim::AntState before = run.env.state();
  agsp::sim::StepResult r = run.env.step(std::vector<double>(run.env.actionDim(), 0.1));
  agsp::sim::AntState next = run.env.state();
  next.linear_velocity[0] = std::numeric_limits<double>::quiet_NaN();
  next.hip_velocity[1] = std::numeric_limits<double>::infinity();
  r.non_finite = r.terminated = true;
  r.truncated = false;
  r.forward = r.contact = 0;
  r.reward = r.healthy - r.ctrl;
  const std::vector<double> a(run.env.actionDim(), 0.1);
  const double dv[3] = {0.01, 0.0, -0.01};
  t.addStep(0, before, dv, a.data(), next, dv, r);
  EXPECT_EQ(t.episodes(), 1);
  // Every later minibatch may sample the terminal row, every predictor training the statistics.
  while (!t.finished()) run.step(&t);
  EXPECT_GT(t.updates(), 100);
  EXPECT_TRUE(std::isfinite(t.lastCriticLoss())) << t.lastCriticLoss();
  EXPECT_TRUE(std::isfinite(t.lastActorLoss())) << t.lastActorLoss();
  ASSERT_NE(t.predictor(), nullptr);
  EXPECT_GT(t.predictor()->updates(), 0);
  EXPECT_TRUE(std::isfinite(t.predictor()->lastLoss())) << t.predictor()->lastLoss();
}

TEST(TrainerExternal, AnEpisodeJoinedLateCountsOnlyItsFedSteps) {
  // A learner that joins a sim's episode late (after a gap or a resume) sums the rewards of the
  // steps it is fed: its metrics row must give that many steps, not the env step it ended at.
  TrainConfig c = small();
  c.steps = 400;
  c.max_episode_steps = 100;
  const std::string dir = freshDir("external_late");
  Trainer t(c, dir, false, nullptr);
  ExternalRun run(c);
  run.env.reset(5);
  const std::vector<double> zero(run.env.actionDim(), 0.0);
  for (int k = 0; k < 60; ++k) run.env.step(zero);
  ASSERT_FALSE(run.env.done());
  int fed = 0;
  while (!run.env.done()) {
    run.step(&t);
    ++fed;
  }
  const auto rows = lines(dir + "/metrics.csv");
  ASSERT_EQ(rows.size(), 2u);
  std::stringstream row(rows[1]);
  std::string field;
  for (int k = 0; k < 4; ++k) std::getline(row, field, ',');  // episode, env_steps, return, length
  EXPECT_EQ(std::stoi(field), fed) << rows[1];
  EXPECT_LE(fed, 40);
}

TEST(TrainerExternal, AGapStartsANewEpisodeAndResumeContinues) {
  TrainConfig c = small();
  c.method = "agsp";
  c.steps = 300;
  c.max_episode_steps = 1000;
  c.predictor_interval = 50;
  const std::string dir = freshDir("external_gap");
  {
    std::ostringstream log;
    Trainer t(c, dir, false, &log);
    ExternalRun run(c);
    run.env.reset(5);
    for (int k = 0; k < 50; ++k) run.step(&t);
    // Skip ten steps of the episode (lost messages): the trainer must not glue the windows.
    std::vector<double> zero(run.env.actionDim(), 0.0);
    for (int k = 0; k < 10; ++k) run.env.step(zero);
    for (int k = 0; k < 100; ++k) run.step(&t);
    EXPECT_EQ(t.envSteps(), 150);
    EXPECT_NE(log.str().find("expected step 50, got 60"), std::string::npos) << log.str();
    EXPECT_EQ(t.inputCursor(), 150);  // never set: the steps learned from
    t.setInputCursor(163);            // e.g. bag messages read, 13 of them rejected
    t.checkpointNow();
  }
  c.steps = 300;
  Trainer resumed(c, dir, true, nullptr);
  EXPECT_EQ(resumed.envSteps(), 150);
  EXPECT_EQ(resumed.inputCursor(), 163);
  ExternalRun run(c);
  run.env.reset(9);
  for (int k = 0; k < 150; ++k) run.step(&resumed);
  EXPECT_TRUE(resumed.finished());
  ASSERT_NE(resumed.predictor(), nullptr);
  EXPECT_GT(resumed.predictor()->updates(), 0);
}

// agsp_refine_predictor: a copy of the run's predictor trains on the final policy's own pairs
// and is written, with the unchanged policy, to a new run that evaluates; the run stays as it was.
TEST(PredictorRefine, TrainsACopyOnTheFinalGaitAndLeavesTheRunAlone) {
  TrainConfig c;
  const std::string d = trainedAgspRun("refine_run", &c), out = freshDir("refine_out");
  const std::string run_policy = fileBytes(d + "/policy.json"),
                    run_predictor = fileBytes(d + "/predictor.pt");
  agsp::learner::RefineOptions o;
  o.episodes = 2;
  o.updates = 300;
  const auto r = agsp::learner::refinePredictor(d, out, o);
  EXPECT_EQ(r.episodes, 2);
  EXPECT_GT(r.pairs, 0);
  EXPECT_LE(r.pairs, 2L * c.max_episode_steps);  // the run's own episode length
  EXPECT_GE(r.env_steps, r.pairs);
  EXPECT_EQ(r.run_updates, 10);  // trainings at learning steps 200 and 400, 5 updates each
  EXPECT_LT(r.loss_after, 0.9 * r.loss_before) << "the copy did not learn its pairs";
  // (EXPECT_TRUE on the comparisons: a failure must not print megabytes of weights)
  EXPECT_TRUE(fileBytes(d + "/policy.json") == run_policy) << "the run's policy.json changed";
  EXPECT_TRUE(fileBytes(d + "/predictor.pt") == run_predictor) << "the run's predictor changed";
  EXPECT_TRUE(fileBytes(out + "/policy.pt") == fileBytes(d + "/policy.pt")) << "policy not copied";
  EXPECT_TRUE(fileBytes(out + "/predictor.pt") != run_predictor) << "predictor not refined";
  EXPECT_FALSE(fs::exists(out + ".partial"));
  const YAML::Node j = YAML::LoadFile(out + "/policy.json");
  EXPECT_EQ(j["predictor"]["updates"].as<int>(), 300);
  EXPECT_EQ(j["refined"]["episodes"].as<int>(), 2);
  EXPECT_EQ(j["refined"]["pairs"].as<long>(), r.pairs);
  EXPECT_EQ(j["refined"]["from"].as<std::string>(), d);
  EXPECT_EQ(j["seed"].as<int>(), 3);  // the rest of the run's policy.json is kept
  // The new run evaluates with its refined predictor.
  const TrainConfig back = agsp::learner::loadRunConfig(out);
  agsp::sim::AntEnvConfig env;
  env.max_steps = 50;
  const auto view = agsp::learner::makeModuleView(agsp::sim::AntEnv(env).legs());
  const agsp::learner::PredictorFeed feed(view, back);
  const auto refined = agsp::learner::GlobalPredictor::fromRun(out, back, feed.tokenDim());
  const auto original = agsp::learner::GlobalPredictor::fromRun(d, back, feed.tokenDim());
  agsp::leg_controller::PolicyRuntime policy(out);
  const auto act = [&](const float* obs, int rows, float* a) { policy.act(obs, rows, a); };
  const auto after = agsp::learner::evaluate(env, agsp::learner::AgentKind::kModules, act, 1, 5,
                                             1500.0, refined.get());
  const auto before = agsp::learner::evaluate(env, agsp::learner::AgentKind::kModules, act, 1, 5,
                                              1500.0, original.get());
  ASSERT_TRUE(after.has_prediction);
  EXPECT_GT(after.prediction.steps(), 0);
  EXPECT_NE(after.prediction.normalizedError(), before.prediction.normalizedError());
  // Refining the refined run replaces its record (one "refined" key, the newer one); a step
  // cap ends the rollouts inside the first episode.
  o.updates = 20;
  o.max_env_steps = 10;
  const std::string again = freshDir("refine_again");
  const auto capped = agsp::learner::refinePredictor(out, again, o);
  EXPECT_EQ(capped.env_steps, 10);
  EXPECT_EQ(capped.episodes, 1);
  EXPECT_LE(capped.pairs, 10);
  const YAML::Node k = YAML::LoadFile(again + "/policy.json");
  EXPECT_EQ(k["refined"]["from"].as<std::string>(), out);
  EXPECT_EQ(k["refined"]["run_updates"].as<int>(), 300);
  EXPECT_EQ(k["refined"]["env_steps"].as<int>(), 10);
  EXPECT_EQ(k["refined"]["max_env_steps"].as<int>(), 10);
  const std::string text = fileBytes(again + "/policy.json");
  EXPECT_EQ(text.find("\"refined\"", text.find("\"refined\"") + 1), std::string::npos);
  EXPECT_DOUBLE_EQ(k["refined"]["lr"].as<double>(), c.agsp_lr);  // the run's unless set
  EXPECT_EQ(k["refined"]["batch"].as<int>(), c.agsp_batch);
  // The step size and batch reach the refined model: the run's given explicitly train the same
  // weights as the default, another step size or batch other ones (same rollouts and draws).
  const auto refineWith = [&](double lr, int batch, const std::string& name) {
    agsp::learner::RefineOptions q = o;
    q.lr = lr;
    q.batch = batch;
    const std::string dir = freshDir(name);
    agsp::learner::refinePredictor(d, dir, q);
    return dir;
  };
  const std::string by_default = refineWith(0, 0, "refine_lr_default"),
                    explicit_run = refineWith(c.agsp_lr, c.agsp_batch, "refine_lr_run"),
                    other_lr = refineWith(3 * c.agsp_lr, 0, "refine_lr_other"),
                    other_batch = refineWith(0, c.agsp_batch + 8, "refine_batch_other");
  EXPECT_TRUE(fileBytes(explicit_run + "/predictor.pt") == fileBytes(by_default + "/predictor.pt"));
  EXPECT_TRUE(fileBytes(other_lr + "/predictor.pt") != fileBytes(by_default + "/predictor.pt"));
  EXPECT_TRUE(fileBytes(other_batch + "/predictor.pt") != fileBytes(by_default + "/predictor.pt"));
  const YAML::Node lr_record = YAML::LoadFile(other_lr + "/policy.json")["refined"],
                   batch_record = YAML::LoadFile(other_batch + "/policy.json")["refined"];
  EXPECT_DOUBLE_EQ(lr_record["lr"].as<double>(), 3 * c.agsp_lr);
  EXPECT_EQ(lr_record["batch"].as<int>(), c.agsp_batch);
  EXPECT_EQ(batch_record["batch"].as<int>(), c.agsp_batch + 8);
  // Weight averaging (swa): one snapshot at the last update is the plain refinement; a tail
  // average of several is another predictor, recorded with its snapshots.
  const auto refineSwa = [&](int from, int every, const std::string& name) {
    agsp::learner::RefineOptions q = o;
    q.swa_from = from;
    q.swa_every = every;
    const std::string dir = freshDir(name);
    const auto report = agsp::learner::refinePredictor(d, dir, q);
    return std::make_pair(dir, report.swa_snapshots);
  };
  const auto [swa_last, last_snapshots] = refineSwa(o.updates, 1000, "refine_swa_last");
  const auto [swa_tail, tail_snapshots] = refineSwa(o.updates / 2, 2, "refine_swa_tail");
  EXPECT_EQ(last_snapshots, 1);
  EXPECT_EQ(tail_snapshots, 1 + (o.updates - o.updates / 2) / 2);
  EXPECT_TRUE(fileBytes(swa_last + "/predictor.pt") == fileBytes(by_default + "/predictor.pt"));
  EXPECT_TRUE(fileBytes(swa_tail + "/predictor.pt") != fileBytes(by_default + "/predictor.pt"));
  const YAML::Node swa_record = YAML::LoadFile(swa_tail + "/policy.json")["refined"];
  EXPECT_EQ(swa_record["swa_from"].as<int>(), o.updates / 2);
  EXPECT_EQ(swa_record["swa_every"].as<int>(), 2);
  EXPECT_EQ(swa_record["swa_snapshots"].as<int>(), tail_snapshots);
  EXPECT_EQ(YAML::LoadFile(by_default + "/policy.json")["refined"]["swa_snapshots"].as<int>(), 0);
  agsp::learner::RefineOptions late = o;
  late.swa_from = o.updates + 1;
  EXPECT_THROW(agsp::learner::refinePredictor(d, freshDir("refine_swa_late"), late),
               std::invalid_argument);
  // A policy.json whose weights name a path, not a file of the run, is refused before anything
  // is written (the policy itself loads from there).
  const std::string odd = freshDir("refine_odd"), odd_out = freshDir("refine_odd_out");
  fs::remove_all(odd_out + ".partial");  // an earlier failed attempt's
  fs::create_directories(odd + "/w");
  copyRunFiles(d, odd);
  fs::copy_file(d + "/policy.pt", odd + "/w/policy.pt");
  std::string pj = fileBytes(odd + "/policy.json");
  const std::string plain = "\"weights\": \"policy.pt\"";
  ASSERT_NE(pj.find(plain), std::string::npos);
  pj.replace(pj.find(plain), plain.size(), "\"weights\": \"w/policy.pt\"");
  std::ofstream(odd + "/policy.json", std::ios::trunc) << pj;
  try {
    agsp::learner::refinePredictor(odd, odd_out, o);
    ADD_FAILURE() << "refined a run whose weights are 'w/policy.pt'";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("weights must name a file in the run"), std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(odd_out + ".partial"));
  // The same for the predictor's file: every tool loads it through fromRun / fileInRun.
  pj = fileBytes(d + "/policy.json");
  const std::string file = "\"file\": \"predictor.pt\"";
  ASSERT_NE(pj.find(file), std::string::npos);
  pj.replace(pj.find(file), file.size(), "\"file\": \"../predictor.pt\"");
  std::ofstream(odd + "/policy.json", std::ios::trunc) << pj;
  for (int tool = 0; tool < 2; ++tool) {
    try {
      if (tool == 0)
        agsp::learner::GlobalPredictor::fromRun(odd, back, feed.tokenDim());
      else
        agsp::learner::GlobalPredictor::fileInRun(odd);
      ADD_FAILURE() << "loaded a predictor named '../predictor.pt' (tool " << tool << ")";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("predictor.file must name a file in the run"),
                std::string::npos)
          << e.what();
    }
  }
}

// agsp_refine_predictor --average: refinements of one run on the same rollouts (other updates
// or step sizes) average into one predictor of a new run, which takes no env step of its own;
// members that refined other pairs, another run or nothing are refused.
TEST(PredictorRefine, AveragesRefinementsMadeOnTheSameRollouts) {
  TrainConfig c;
  const std::string d = trainedAgspRun("average_run", &c);
  const auto refineWith = [&](int updates, double lr, std::uint64_t seed, const std::string& name) {
    agsp::learner::RefineOptions o;
    o.episodes = 1;
    o.max_env_steps = 40;
    o.updates = updates;
    o.lr = lr;
    o.seed = seed;
    const std::string dir = freshDir(name);
    agsp::learner::refinePredictor(d, dir, o);
    return dir;
  };
  const std::string m1 = refineWith(30, 0, 0, "average_m1"),
                    m2 = refineWith(30, 3e-3, 0, "average_m2"),
                    m3 = refineWith(60, 0, 0, "average_m3"),
                    elsewhere = refineWith(30, 0, 1, "average_m4");
  const std::string out = freshDir("average_out");
  const auto a = agsp::learner::averageRefinements({m1, m2, m3}, out);
  EXPECT_EQ(a.from, d);
  EXPECT_EQ(a.env_steps, 40);
  EXPECT_EQ(a.updates, 120);
  EXPECT_TRUE(fileBytes(out + "/policy.pt") == fileBytes(d + "/policy.pt"));
  for (const std::string& m : {m1, m2, m3})
    EXPECT_TRUE(fileBytes(out + "/predictor.pt") != fileBytes(m + "/predictor.pt")) << m;
  EXPECT_FALSE(fs::exists(out + ".partial"));
  const YAML::Node j = YAML::LoadFile(out + "/policy.json");
  EXPECT_EQ(j["refined"]["from"].as<std::string>(), d);
  EXPECT_EQ(j["refined"]["env_steps"].as<long>(), 40);
  EXPECT_EQ(j["refined"]["updates"].as<long>(), 120);
  ASSERT_EQ(j["refined"]["average_of"].size(), 3u);
  EXPECT_EQ(j["refined"]["average_of"][1].as<std::string>(), m2);
  const YAML::Node summary = YAML::Load(agsp::learner::averageSummaryJson(out, a));
  EXPECT_EQ(summary["run"].as<std::string>(), d);  // scripts count the source's env steps once
  EXPECT_EQ(summary["env_steps"].as<long>(), 40);
  // A member averaged with a copy of itself is that member: the written run predicts as it does.
  const std::string same = freshDir("average_same"), m1_copy = freshDir("average_m1_copy");
  fs::create_directories(m1_copy);
  copyRunFiles(m1, m1_copy);
  agsp::learner::averageRefinements({m1, m1_copy}, same);
  const TrainConfig back = agsp::learner::loadRunConfig(same);
  agsp::sim::AntEnvConfig env;
  const auto view = agsp::learner::makeModuleView(agsp::sim::AntEnv(env).legs());
  const agsp::learner::PredictorFeed feed(view, back);
  const auto p_same = agsp::learner::GlobalPredictor::fromRun(same, back, feed.tokenDim());
  const auto p_m1 = agsp::learner::GlobalPredictor::fromRun(m1, back, feed.tokenDim());
  const auto p_avg = agsp::learner::GlobalPredictor::fromRun(out, back, feed.tokenDim());
  EXPECT_TRUE(p_avg->ready());
  std::vector<float> window(feed.windowSize());
  for (std::size_t i = 0; i < window.size(); ++i) window[i] = 0.1f * std::sin(0.3f * i);
  float ps[3], pm[3], pa[3];
  p_same->predict(window.data(), ps);
  p_m1->predict(window.data(), pm);
  p_avg->predict(window.data(), pa);
  for (int k = 0; k < 3; ++k) EXPECT_FLOAT_EQ(ps[k], pm[k]) << k;
  EXPECT_TRUE(pa[0] != pm[0] || pa[1] != pm[1] || pa[2] != pm[2]);

  const auto refuses = [](const std::vector<std::string>& members, const std::string& why) {
    const std::string dest = freshDir("average_refused");
    try {
      agsp::learner::averageRefinements(members, dest);
      ADD_FAILURE() << "averaged, expected: " << why;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(dest));
    EXPECT_FALSE(fs::exists(dest + ".partial"));
  };
  refuses({m1}, "at least two");
  refuses({m1, m2, m1 + "/"}, "is listed twice");
  refuses({m1, elsewhere}, "differs from " + m1 + "'s in 'seed'");
  refuses({m1, d}, "is not a refined run");
  const std::string tampered = freshDir("average_tampered");
  fs::create_directories(tampered);
  copyRunFiles(m2, tampered);
  std::ofstream(tampered + "/policy.pt", std::ios::app) << "x";
  refuses({m1, tampered}, "another policy or config.yaml");
  try {
    agsp::learner::averageRefinements({m1, m2}, out);
    ADD_FAILURE() << "wrote into a run";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("is not an empty directory"), std::string::npos)
        << e.what();
  }
}

// Members that differ only in their batch draws (draw_seed) share the rollouts, so their output
// ensemble costs no env step more; it predicts the mean of the members' predictions, exported
// as one checksummed file per member, and only predicts.
TEST(PredictorRefine, EnsemblesRefinementsWithOtherDraws) {
  TrainConfig c;
  const std::string d = trainedAgspRun("ensemble_run", &c);
  const auto refineWith = [&](long draw_seed, const std::string& name) {
    agsp::learner::RefineOptions o;
    o.episodes = 1;
    o.max_env_steps = 40;
    o.updates = 30;
    o.draw_seed = draw_seed;
    const std::string dir = freshDir(name);
    const auto r = agsp::learner::refinePredictor(d, dir, o);
    return std::make_pair(dir, r);
  };
  const auto [m1, r1] = refineWith(-1, "ensemble_m1");
  const auto [m1_again, r1_again] = refineWith(1, "ensemble_m1_again");  // -1 is seed + 1
  const auto [m2, r2] = refineWith(7, "ensemble_m2");
  EXPECT_TRUE(fileBytes(m1 + "/predictor.pt") == fileBytes(m1_again + "/predictor.pt"));
  EXPECT_TRUE(fileBytes(m1 + "/predictor.pt") != fileBytes(m2 + "/predictor.pt"));
  EXPECT_EQ(r1.pairs, r2.pairs);
  EXPECT_DOUBLE_EQ(r1.loss_before, r2.loss_before);  // the same rollouts
  EXPECT_EQ(YAML::LoadFile(m2 + "/policy.json")["refined"]["draw_seed"].as<long>(), 7);
  EXPECT_EQ(YAML::LoadFile(m1 + "/policy.json")["refined"]["draw_seed"].as<long>(), 1);

  const std::string out = freshDir("ensemble_out");
  const auto a = agsp::learner::ensembleRefinements({m1, m2}, out);
  EXPECT_TRUE(a.ensemble);
  EXPECT_EQ(a.env_steps, 40);
  EXPECT_EQ(a.updates, 60);
  const YAML::Node j = YAML::LoadFile(out + "/policy.json");
  ASSERT_EQ(j["refined"]["ensemble_of"].size(), 2u);
  EXPECT_FALSE(j["refined"]["average_of"]);
  ASSERT_TRUE(j["predictor"]["ensemble"].IsSequence());
  ASSERT_EQ(j["predictor"]["ensemble"].size(), 1u);
  const std::string second = j["predictor"]["ensemble"][0]["file"].as<std::string>();
  EXPECT_TRUE(fs::exists(out + "/" + second)) << second;

  const TrainConfig back = agsp::learner::loadRunConfig(out);
  agsp::sim::AntEnvConfig env;
  const auto view = agsp::learner::makeModuleView(agsp::sim::AntEnv(env).legs());
  const agsp::learner::PredictorFeed feed(view, back);
  const auto p1 = agsp::learner::GlobalPredictor::fromRun(m1, back, feed.tokenDim());
  const auto p2 = agsp::learner::GlobalPredictor::fromRun(m2, back, feed.tokenDim());
  const auto pe = agsp::learner::GlobalPredictor::fromRun(out, back, feed.tokenDim());
  EXPECT_EQ(pe->ensembleSize(), 2);
  EXPECT_EQ(p1->ensembleSize(), 1);
  EXPECT_TRUE(pe->ready());
  std::vector<float> window(feed.windowSize());
  for (int trial = 0; trial < 3; ++trial) {
    for (std::size_t i = 0; i < window.size(); ++i)
      window[i] = 0.1f * std::sin(0.3f * i + trial) + 0.05f * trial;
    float a1[3], a2[3], ae[3];
    p1->predict(window.data(), a1);
    p2->predict(window.data(), a2);
    pe->predict(window.data(), ae);
    EXPECT_TRUE(a1[0] != a2[0] || a1[1] != a2[1] || a1[2] != a2[2]);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(ae[k], 0.5f * (a1[k] + a2[k]), 1e-6f) << k;
  }

  // An ensemble only predicts: no refinement, weight average, widening or checkpoint of it.
  agsp::learner::RefineOptions again;
  again.episodes = 1;
  again.max_env_steps = 20;
  again.updates = 5;
  EXPECT_THROW(agsp::learner::refinePredictor(out, freshDir("ensemble_refined"), again),
               std::invalid_argument);
  std::ostringstream state;
  EXPECT_THROW(pe->save(state), std::invalid_argument);
  auto target = agsp::learner::GlobalPredictor::fromRun(m1, back, feed.tokenDim());
  EXPECT_THROW(target->averageOf({pe.get(), p1.get()}), std::invalid_argument);
  EXPECT_THROW(target->ensembleOf({p1.get()}), std::invalid_argument);
  EXPECT_THROW(target->ensembleOf({pe.get(), p1.get()}), std::invalid_argument);
  // Different rollouts are not members of one ensemble (their env steps would add up).
  agsp::learner::RefineOptions other;
  other.episodes = 1;
  other.max_env_steps = 40;
  other.updates = 30;
  other.seed = 1;
  const std::string elsewhere = freshDir("ensemble_elsewhere");
  agsp::learner::refinePredictor(d, elsewhere, other);
  try {
    agsp::learner::ensembleRefinements({m1, elsewhere}, freshDir("ensemble_refused"));
    ADD_FAILURE() << "combined refinements of other rollouts";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ensemble: " + elsewhere + "'s refinement differs"),
              std::string::npos)
        << e.what();
  }
  // Members are compared by their configs' values, not their text (an older run lacks newer keys).
  const std::string m2_text = freshDir("ensemble_m2_text");
  fs::create_directories(m2_text);
  copyRunFiles(m2, m2_text);
  std::ofstream(m2_text + "/config.yaml", std::ios::app) << "\n# a comment, the same values\n";
  EXPECT_NO_THROW(agsp::learner::ensembleRefinements({m1, m2_text}, freshDir("ensemble_text")));
  // A member file that is not the exported one is refused by its checksum.
  std::ofstream(out + "/" + second, std::ios::app) << "x";
  EXPECT_THROW(agsp::learner::GlobalPredictor::fromRun(out, back, feed.tokenDim()),
               std::runtime_error);
}

TEST(PredictorRefine, RefusesWhatItCannotRefine) {
  TrainConfig c = small();
  c.steps = 300;
  const std::string base = freshDir("refine_baseline");
  Trainer(c, base, false, nullptr).run();
  const auto refuses = [](const std::string& run, const std::string& out, const std::string& why,
                          const agsp::learner::RefineOptions& o = {}) {
    try {
      agsp::learner::refinePredictor(run, out, o);
      ADD_FAILURE() << run << " was refined";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(out + ".partial"));
  };
  refuses(base, freshDir("refine_x"), "baseline run");
  c.method = "agsp";
  c.predictor = "kalman";
  c.steps = 600;
  const std::string kalman = freshDir("refine_kalman");
  Trainer(c, kalman, false, nullptr).run();
  refuses(kalman, freshDir("refine_y"), "'kalman'");
  // Never into a run (or anything else that is not an empty directory).
  const std::string before = fileBytes(kalman + "/policy.json");
  refuses(kalman, base, "not an empty directory");
  refuses(kalman, kalman, "not an empty directory");
  EXPECT_EQ(fileBytes(kalman + "/policy.json"), before);
  // Bad options are refused before the run is looked at (the message names them).
  agsp::learner::RefineOptions none;
  none.episodes = 0;
  refuses(kalman, freshDir("refine_z"), "no pairs to train on", none);
  agsp::learner::RefineOptions negative_buffer;
  negative_buffer.buffer_pairs = -1;
  refuses(kalman, freshDir("refine_z"), "buffer_pairs >= 0", negative_buffer);
  agsp::learner::RefineOptions negative;
  negative.max_env_steps = -1;
  refuses(kalman, freshDir("refine_z"), "max_env_steps >= 0", negative);
  for (const double lr : {-1e-3, std::nan(""), HUGE_VAL}) {
    agsp::learner::RefineOptions bad_lr;
    bad_lr.lr = lr;
    refuses(kalman, freshDir("refine_z"), "lr >= 0", bad_lr);
  }
  agsp::learner::RefineOptions bad_batch;
  bad_batch.batch = -2;
  refuses(kalman, freshDir("refine_z"), "batch >= 0", bad_batch);
}

// The provisional action is the deterministic policy's own choice: without exploration noise it
// is the applied action, so the tokens' provisional slots hold what the oracle window holds
// (a_t in every token) next to the causal token; with noise the two differ by the noise while
// the trajectory (and so every target) stays the same.
TEST(PredictorRefine, ProvisionalActionIsTheNoiseFreeAction) {
  TrainConfig c = small();
  c.steps = 300;
  const std::string run = freshDir("provisional_run");
  Trainer(c, run, false, nullptr).run();
  agsp::leg_controller::PolicyRuntime policy(run);
  agsp::learner::PairRollout r;
  r.env.max_steps = 30;
  r.episodes = 2;
  r.noise = 0.0;
  r.oracle_action = true;
  const auto oracle = agsp::learner::collectPairs(policy, r, nullptr);
  r.oracle_action = false;
  const auto causal = agsp::learner::collectPairs(policy, r, nullptr);
  r.provisional_action = true;
  const auto exact = agsp::learner::collectPairs(policy, r, nullptr);
  ASSERT_GT(exact.rows(), 0);
  ASSERT_EQ(exact.rows(), causal.rows());
  EXPECT_EQ(exact.provisional_gap, 0.0);
  const int na = 2 * c.legs, td = static_cast<int>(causal.windows.size() / causal.rows() / 5);
  ASSERT_EQ(exact.windows.size() / exact.rows(), static_cast<std::size_t>(5 * (td + na)));
  int differ_causal = 0, differ_oracle = 0;
  bool nonzero = false;
  for (int row = 0; row < exact.rows(); ++row)
    for (int j = 0; j < 5; ++j) {
      const float* w = &exact.windows[(static_cast<std::size_t>(row) * 5 + j) * (td + na)];
      const float* cw = &causal.windows[(static_cast<std::size_t>(row) * 5 + j) * td];
      const float* ow = &oracle.windows[(static_cast<std::size_t>(row) * 5 + j) * td];
      differ_causal += !std::equal(cw, cw + td, w);
      differ_oracle += !std::equal(ow + td - na, ow + td, w + td);
      for (int i = 0; i < na; ++i) nonzero = nonzero || w[td + i] != 0.0f;
    }
  EXPECT_EQ(differ_causal, 0) << "the causal part of the token changed";
  EXPECT_EQ(differ_oracle, 0) << "the provisional slots are not the noise-free a_t";
  EXPECT_TRUE(nonzero);
  EXPECT_TRUE(exact.targets == causal.targets);
  r.noise = 0.2;
  const auto noisy = agsp::learner::collectPairs(policy, r, nullptr);
  r.provisional_action = false;
  const auto noisy_causal = agsp::learner::collectPairs(policy, r, nullptr);
  EXPECT_GT(noisy.provisional_gap, 0.05);
  EXPECT_TRUE(noisy.targets == noisy_causal.targets) << "the provisional action moved the ant";
  r.provisional_action = true;
  r.oracle_action = true;
  EXPECT_THROW(agsp::learner::collectPairs(policy, r, nullptr), std::invalid_argument);
}

// agsp_refine_predictor --provisional-action: the widened predictor predicts as the run's did
// until it is trained; then its run (config agsp_provisional_action) evaluates with provisional
// tokens, and what cannot have them refuses them.
TEST(PredictorRefine, RefinesWithTheProvisionalAction) {
  TrainConfig c;
  const std::string d = trainedAgspRun("prov_refine_run", &c);
  agsp::learner::RefineOptions o;
  o.episodes = 2;
  o.updates = 0;
  o.provisional_action = true;
  const std::string silent = freshDir("prov_refine_silent"), out = freshDir("prov_refine_out");
  agsp::learner::refinePredictor(d, silent, o);
  o.updates = 300;
  const auto r = agsp::learner::refinePredictor(d, out, o);
  EXPECT_GT(r.pairs, 0);
  EXPECT_LT(r.loss_after, 0.9 * r.loss_before) << "the widened copy did not learn its pairs";
  const TrainConfig back = agsp::learner::loadRunConfig(out);
  EXPECT_TRUE(back.agsp_provisional_action);
  EXPECT_FALSE(agsp::learner::loadRunConfig(d).agsp_provisional_action);
  const YAML::Node j = YAML::LoadFile(out + "/policy.json");
  EXPECT_TRUE(j["predictor"]["provisional_action"].as<bool>());
  EXPECT_TRUE(j["refined"]["provisional_action"].as<bool>());

  agsp::sim::AntEnvConfig env;
  env.max_steps = 50;
  const auto view = agsp::learner::makeModuleView(agsp::sim::AntEnv(env).legs());
  const agsp::learner::PredictorFeed narrow(view, c), wide(view, back);
  EXPECT_EQ(wide.tokenDim(), narrow.tokenDim() + 2 * c.legs);
  EXPECT_EQ(j["predictor"]["token_dim"].as<int>(), wide.tokenDim());
  const auto original = agsp::learner::GlobalPredictor::fromRun(d, c, narrow.tokenDim());
  const auto widened = agsp::learner::GlobalPredictor::fromRun(silent, back, wide.tokenDim());
  const auto refined = agsp::learner::GlobalPredictor::fromRun(out, back, wide.tokenDim());
  agsp::leg_controller::PolicyRuntime policy(d);
  const auto act = [&](const float* obs, int rows, float* a) { policy.act(obs, rows, a); };
  const auto eval = [&](const agsp::learner::GlobalPredictor* p) {
    return agsp::learner::evaluate(env, agsp::learner::AgentKind::kModules, act, 1, 5, 1500.0, p);
  };
  const auto e0 = eval(original.get()), e1 = eval(widened.get()), e2 = eval(refined.get());
  ASSERT_TRUE(e2.has_prediction);
  ASSERT_GT(e0.prediction.steps(), 0);
  EXPECT_EQ(e1.prediction.steps(), e0.prediction.steps());
  EXPECT_NEAR(e1.prediction.normalizedError(), e0.prediction.normalizedError(), 1e-6)
      << "zero weights on the new inputs: the same predictions";
  EXPECT_NE(e2.prediction.normalizedError(), e0.prediction.normalizedError());
  // A narrow feed is not the widened predictor's.
  float dv[3];
  EXPECT_THROW(refined->predictWorld(narrow, dv), std::invalid_argument);

  // Refused: widening twice, the training's pairs (no provisional slots), and the Kalman
  // baseline with it.
  EXPECT_THROW(agsp::learner::refinePredictor(out, freshDir("prov_twice"), o),
               std::invalid_argument);
  agsp::learner::RefineOptions from_buffer = o;
  from_buffer.buffer_pairs = 100;
  EXPECT_THROW(agsp::learner::refinePredictor(d, freshDir("prov_buffer"), from_buffer),
               std::invalid_argument);
  TrainConfig t = c;
  t.agsp_provisional_action = true;
  t.predictor = "kalman";
  EXPECT_THROW(agsp::learner::validate(t), std::invalid_argument);
  // Refining the widened run again (without the flag) keeps its tokens.
  o.provisional_action = false;
  o.updates = 10;
  const std::string again = freshDir("prov_again");
  agsp::learner::refinePredictor(out, again, o);
  EXPECT_TRUE(agsp::learner::loadRunConfig(again).agsp_provisional_action);
}

// agsp_provisional_passes: with the run's own predictor in the dV slots the first pass (the
// previous step's prediction) differs from the action taken; the second pass (the prediction of
// the window with the first pass's action, which a predictor without provisional slots makes
// regardless) is exactly the noise-free action taken. The refined run keeps its passes, and
// agsp_eval runs them.
TEST(PredictorRefine, ProvisionalPassesReachTheActionTaken) {
  TrainConfig c;
  const std::string d = trainedAgspRun("passes_run", &c);
  agsp::leg_controller::PolicyRuntime policy(d);
  agsp::sim::AntEnvConfig env;
  env.max_steps = 30;
  const auto view = agsp::learner::makeModuleView(agsp::sim::AntEnv(env).legs());
  const auto run_pred = agsp::learner::GlobalPredictor::fromRun(
      d, c, agsp::learner::PredictorFeed(view, c).tokenDim());
  ASSERT_TRUE(run_pred->ready());
  agsp::learner::PairRollout r;
  r.env.max_steps = 30;
  r.episodes = 2;
  r.noise = 0.0;
  r.provisional_action = true;
  const auto one = agsp::learner::collectPairs(policy, r, run_pred.get());
  r.provisional_passes = 2;
  const auto two = agsp::learner::collectPairs(policy, r, run_pred.get());
  ASSERT_GT(one.rows(), 0);
  EXPECT_GT(one.provisional_gap, 0.0);
  EXPECT_EQ(two.provisional_gap, 0.0);
  EXPECT_TRUE(two.targets == one.targets) << "the passes moved the ant";
  EXPECT_FALSE(two.windows == one.windows);
  EXPECT_THROW(agsp::learner::collectPairs(policy, r, nullptr), std::invalid_argument);
  r.provisional_passes = 0;
  EXPECT_THROW(agsp::learner::collectPairs(policy, r, run_pred.get()), std::invalid_argument);

  agsp::learner::RefineOptions o;
  o.episodes = 1;
  o.max_env_steps = 40;
  o.updates = 30;
  o.provisional_passes = 2;
  EXPECT_THROW(agsp::learner::refinePredictor(d, freshDir("passes_without"), o),
               std::invalid_argument)
      << "passes without the provisional action";
  o.provisional_action = true;
  const std::string out = freshDir("passes_out");
  const auto rep = agsp::learner::refinePredictor(d, out, o);
  EXPECT_EQ(rep.provisional_passes, 2);
  const TrainConfig back = agsp::learner::loadRunConfig(out);
  EXPECT_EQ(back.agsp_provisional_passes, 2);
  EXPECT_EQ(YAML::LoadFile(out + "/policy.json")["refined"]["provisional_passes"].as<int>(), 2);
  // Closed loop: the run's passes, or one, give other tokens, predictions and gaps.
  TrainConfig single = back;
  single.agsp_provisional_passes = 1;
  const int wide = agsp::learner::PredictorFeed(view, back).tokenDim();
  const auto p2 = agsp::learner::GlobalPredictor::fromRun(out, back, wide);
  const auto p1 = agsp::learner::GlobalPredictor::fromRun(out, single, wide);
  const auto act = [&](const float* obs, int rows, float* a) { policy.act(obs, rows, a); };
  const auto e2 =
      agsp::learner::evaluate(env, agsp::learner::AgentKind::kModules, act, 1, 5, 1500.0, p2.get());
  const auto e1 =
      agsp::learner::evaluate(env, agsp::learner::AgentKind::kModules, act, 1, 5, 1500.0, p1.get());
  EXPECT_GE(e2.provisional_gap, 0.0);
  EXPECT_GT(e1.provisional_gap, 0.0);
  EXPECT_NE(e2.provisional_gap, e1.provisional_gap);
  EXPECT_NE(e2.prediction.normalizedError(), e1.prediction.normalizedError());
  EXPECT_EQ(agsp::learner::evaluate(env, agsp::learner::AgentKind::kModules, act, 1, 5, 1500.0,
                                    run_pred.get())
                .provisional_gap,
            -1.0)
      << "no provisional action, no gap";

  TrainConfig t = c;
  t.agsp_provisional_passes = 2;
  try {
    agsp::learner::validate(t);
    ADD_FAILURE() << "passes without agsp_provisional_action validated";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("agsp_provisional_passes"), std::string::npos) << e.what();
  }
  t.agsp_provisional_action = true;
  EXPECT_NO_THROW(agsp::learner::validate(t));
  t.agsp_provisional_passes = 11;
  EXPECT_THROW(agsp::learner::validate(t), std::invalid_argument);
  agsp::learner::AgentInterface agent(agsp::sim::AntEnv(env).legs(),
                                      agsp::learner::AgentKind::kModules);
  agsp::learner::ProvisionalAction pa(agent);
  agsp::sim::AntEnv probe(env);
  EXPECT_THROW(pa.compute(probe.reset(0), nullptr, act, 2, {}), std::invalid_argument);
  EXPECT_THROW(pa.compute(probe.reset(0), nullptr, act, 0, {}), std::invalid_argument);
}

// --mirror: the same rollouts plus their mirror images (no env step more); the report's errors
// stay those of the rollouts' own pairs, and a mirrored refinement averages only with its kind.
TEST(PredictorRefine, TrainsOnTheMirrorImagesToo) {
  TrainConfig c;
  const std::string d = trainedAgspRun("mirror_run", &c);
  agsp::learner::RefineOptions o;
  o.episodes = 1;
  o.max_env_steps = 40;
  o.updates = 30;
  const std::string plain = freshDir("mirror_plain"), mirrored = freshDir("mirror_out");
  const auto p = agsp::learner::refinePredictor(d, plain, o);
  o.mirror = true;
  const auto m = agsp::learner::refinePredictor(d, mirrored, o);
  EXPECT_EQ(p.mirrored_pairs, 0);
  EXPECT_EQ(m.pairs, p.pairs);
  EXPECT_EQ(m.mirrored_pairs, m.pairs);
  EXPECT_EQ(m.env_steps, 40);
  EXPECT_DOUBLE_EQ(m.loss_before, p.loss_before);  // the same rollouts, scored unmirrored
  EXPECT_TRUE(fileBytes(plain + "/predictor.pt") != fileBytes(mirrored + "/predictor.pt"));
  const YAML::Node j = YAML::LoadFile(mirrored + "/policy.json");
  EXPECT_TRUE(j["refined"]["mirror"].as<bool>());
  EXPECT_EQ(j["refined"]["mirrored_pairs"].as<long>(), m.pairs);
  EXPECT_FALSE(YAML::LoadFile(plain + "/policy.json")["refined"]["mirror"].as<bool>());
  try {
    agsp::learner::averageRefinements({plain, mirrored}, freshDir("mirror_average"));
    ADD_FAILURE() << "a mirrored and an unmirrored refinement were averaged";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'mirror'"), std::string::npos) << e.what();
  }
  // With the provisional action the tokens are wider: their mirror is too.
  o.provisional_action = true;
  const auto w = agsp::learner::refinePredictor(d, freshDir("mirror_provisional"), o);
  EXPECT_EQ(w.mirrored_pairs, w.pairs);
}

// The tools' number options: the whole value must parse, finite, at least the minimum.
TEST(CliArgs, NumbersAreCheckedWhole) {
  const char* argv[] = {"tool", "--lr", "3e-4", "--noise", "0.1x",  "--ema", "-0.5",
                        "--n",  "12",   "--m",  "1.5",     "--big", "1e999"};
  const agsp::learner::cli::Args a(13, const_cast<char**>(argv),
                                   {"lr", "noise", "ema", "n", "m", "big"}, {});
  EXPECT_DOUBLE_EQ(a.real("lr", 0), 3e-4);
  EXPECT_EQ(a.integer("n", 0), 12);
  const auto refused = [&](const std::function<void()>& f, const std::string& why) {
    try {
      f();
      ADD_FAILURE() << "accepted: " << why;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
  };
  refused([&] { a.real("noise", 0); }, "--noise expects a number >= 0, got '0.1x'");
  refused([&] { a.real("ema", 0); }, "--ema expects a number >= 0");
  refused([&] { a.real("big", 0); }, "--big expects a number");
  refused([&] { a.integer("m", 0); }, "--m expects an integer >= 0, got '1.5'");
  refused([&] { a.integer("n", 13); }, "--n expects an integer >= 13");
}

TEST(PredictorRefine, TrainsOnTheTrainingsOwnNewestPairs) {
  TrainConfig c = small();
  c.method = "agsp";
  c.steps = 600;
  c.predictor_buffer = 300;  // the ring wraps: its newest pairs are not its first rows
  const std::string d = freshDir("refine_buffer_run");
  std::vector<float> live_w, live_t, all_w, all_t;
  {
    Trainer t(c, d, false, nullptr);
    t.run();
    EXPECT_EQ(t.predictor()->newestPairs(100, &live_w, &live_t), 100);
    EXPECT_EQ(t.predictor()->newestPairs(100000, &all_w, &all_t), 300);  // all it holds
  }
  const std::size_t window = live_w.size() / 100;
  ASSERT_EQ(all_w.size(), 300 * window);
  // The newest 100 are the last 100 of all 300, in the same order.
  EXPECT_TRUE(std::equal(live_t.begin(), live_t.end(), all_t.end() - 300));
  EXPECT_TRUE(std::equal(live_w.begin(), live_w.end(), all_w.end() - 100 * window));
  // Read back from checkpoint.bin: the same pairs, and the run is left as it was.
  const std::string ckpt = fileBytes(d + "/checkpoint.bin"),
                    metrics = fileBytes(d + "/metrics.csv"), config = fileBytes(d + "/config.yaml");
  std::vector<float> w, t;
  long at = 0;
  EXPECT_EQ(Trainer::checkpointPairs(d, 100, &w, &t, &at), 100);
  EXPECT_EQ(at, 600);
  EXPECT_TRUE(w == live_w) << "windows differ from the training's";
  EXPECT_TRUE(t == live_t) << "targets differ from the training's";
  EXPECT_TRUE(fileBytes(d + "/checkpoint.bin") == ckpt);
  EXPECT_EQ(fileBytes(d + "/metrics.csv"), metrics);
  EXPECT_EQ(fileBytes(d + "/config.yaml"), config);
  // Refined on those pairs alone: no env step.
  agsp::learner::RefineOptions o;
  o.episodes = 0;
  o.buffer_pairs = 100;
  o.updates = 200;
  const std::string out = freshDir("refine_buffer_out");
  const auto r = agsp::learner::refinePredictor(d, out, o);
  EXPECT_EQ(r.env_steps, 0);
  EXPECT_EQ(r.episodes, 0);
  EXPECT_EQ(r.pairs, 100);
  EXPECT_EQ(r.buffer_pairs, 100);
  EXPECT_LT(r.loss_after, 0.9 * r.loss_before) << "the copy did not learn the buffer's pairs";
  const YAML::Node j = YAML::LoadFile(out + "/policy.json");
  EXPECT_EQ(j["refined"]["buffer_pairs"].as<long>(), 100);
  EXPECT_EQ(j["refined"]["env_steps"].as<long>(), 0);
  // What the tool prints (refine.json): the same record with the run and output, escaped.
  const YAML::Node printed = YAML::Load(agsp::learner::refineSummaryJson("odd\"dir", out, r, o));
  EXPECT_EQ(printed["run"].as<std::string>(), "odd\"dir");
  EXPECT_EQ(printed["out"].as<std::string>(), out);
  EXPECT_EQ(printed["buffer_pairs"].as<long>(), 100);
  EXPECT_EQ(printed["pairs"].as<long>(), 100);
  EXPECT_TRUE(fileBytes(out + "/predictor.pt") != fileBytes(d + "/predictor.pt"));
  // With rollouts as well: both sets, the buffer's counted apart.
  o.episodes = 1;
  const auto both = agsp::learner::refinePredictor(d, freshDir("refine_buffer_both"), o);
  EXPECT_EQ(both.buffer_pairs, 100);
  EXPECT_GT(both.pairs, 100);
  EXPECT_EQ(both.pairs - 100, both.env_steps);  // one pair per rollout step
  // A refined run has no checkpoint; a checkpoint at another point than the export is refused.
  const auto fails = [&](const std::string& run, const std::string& why) {
    const std::string dest = freshDir("refine_buffer_refused");
    try {
      agsp::learner::refinePredictor(run, dest, o);
      ADD_FAILURE() << run << " was refined from its buffer";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(dest + ".partial"));
    EXPECT_FALSE(fs::exists(dest) && !fs::is_empty(dest));
  };
  fails(out, "checkpoint.bin does not exist");
  const std::string moved = freshDir("refine_buffer_moved");
  fs::create_directories(moved);
  copyRunFiles(d, moved);
  std::string pj = fileBytes(moved + "/policy.json");
  const std::string at600 = "\"env_steps\": 600";
  ASSERT_NE(pj.find(at600), std::string::npos);
  pj.replace(pj.find(at600), at600.size(), "\"env_steps\": 400");
  std::ofstream(moved + "/policy.json", std::ios::trunc) << pj;
  fails(moved, "checkpoint.bin is at 600 env steps but the exported policy at 400");
}
