#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "agsp_learner/replay_buffer.h"
#include "agsp_learner/td3.h"
#include "agsp_learner/trainer.h"
#include "agsp_leg_controller/file_checksum.h"
#include "agsp_leg_controller/policy_runtime.h"
#include "agsp_sim/ant_env.h"
#include "test_util.h"

using agsp::learner::Td3;
using namespace agsp_test;

TEST(Trainer, ResumeReproducesTheUninterruptedRun) {
  // "@600": the checkpoint falls on a schedule point (training at 400, 600, ...), where the
  // observation the next action sees was predicted before that step's training or hand-over.
  // "lagrange": the adaptive termination penalty (its value at the checkpoint goes on).
  for (const char* method : {"baseline", "centralized", "agsp", "kalman", "local", "async",
                             "agsp@600", "async@600", "kalman@600", "lagrange", "mixed"}) {
    TrainConfig c = small();
    std::string m = method;
    const long stop = m.find("@600") != std::string::npos ? 600 : 500;
    m = m.substr(0, m.find('@'));
    c.method = (m == "kalman" || m == "async")                     ? "agsp"
               : (m == "local" || m == "lagrange" || m == "mixed") ? "baseline"
                                                                   : m;
    if (m == "mixed") {  // a mix of bodies: the episode's body goes on at the resume
      c.module_view = "local";
      c.train_legs = {4, 6};
    }
    if (m == "lagrange") {
      c.termination_penalty = 5;
      c.termination_rate_target = 0.1;
      c.termination_penalty_lr = 3;
    }
    if (m == "kalman") c.predictor = "kalman";
    // The checkpoint at 500 falls inside a training started at 400 (the first schedule point).
    if (m == "async") c.predictor_async = true;
    if (m == "local") c.critic = "local";
    const std::string a = freshDir(std::string("full_") + method),
                      b = freshDir(std::string("resumed_") + method);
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
    for (auto net :
         {Td3::Net::kActor, Td3::Net::kCritic, Td3::Net::kActorTarget, Td3::Net::kCriticTarget}) {
      EXPECT_EQ(full.td3().parameters(net), resumed.td3().parameters(net)) << method;
    }
    EXPECT_EQ(full.td3().terminationPenalty(), resumed.td3().terminationPenalty()) << method;
    if (m == "lagrange") {
      EXPECT_NE(resumed.td3().terminationPenalty(), 5.0);
    }
    const auto ma = lines(a + "/metrics.csv"), mb = lines(b + "/metrics.csv");
    ASSERT_EQ(ma.size(), mb.size()) << method;
    ASSERT_GT(ma.size(), 5u);
    for (std::size_t i = 1; i < ma.size(); ++i)
      EXPECT_EQ(withoutTimes(ma[i], 2), withoutTimes(mb[i], 2)) << i;
    if (c.method == "agsp") {
      const auto pa = lines(a + "/prediction.csv"), pb = lines(b + "/prediction.csv");
      ASSERT_EQ(pa.size(), 4u) << method;
      EXPECT_EQ(pa, pb) << method;
    }
    const auto ea = lines(a + "/eval.csv"), eb = lines(b + "/eval.csv");
    ASSERT_EQ(ea.size(), 4u);  // header + evaluations at 400, 800, 1200
    ASSERT_EQ(ea.size(), eb.size());
    for (std::size_t i = 1; i < ea.size(); ++i)
      EXPECT_EQ(evalWithoutTime(ea[i]), evalWithoutTime(eb[i]));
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
    for (const auto& l : ja)
      found = found || l.find("\"env_steps\": " + best_steps + ",") != std::string::npos;
    EXPECT_TRUE(found) << method << ": best/ is not the policy of the best evaluation ("
                       << best_steps << ")";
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

// A checkpoint of the format before n_step left (version 7: an n-step queue section for run()'s
// steps and a count of external ones before the penalty) still resumes when the queue is empty,
// the only state n_step 1 leaves between steps; a queue with a pending step is refused by name.
TEST(Trainer, AVersion7CheckpointWithEmptyNStepQueuesResumes) {
  TrainConfig c = small();
  c.steps = 300;
  c.termination_rate_target = 0.1;
  c.termination_penalty_lr = 2;
  const std::string d = freshDir("version7"), path = d + "/checkpoint.bin";
  double penalty = 0;
  int obs_dim = 0;
  {
    Trainer t(c, d, false, nullptr);
    t.run();
    penalty = t.td3().terminationPenalty();
    obs_dim = t.td3().config().obs_dim;
  }
  const std::string v11 = fileBytes(path);
  const auto v7 = [&](std::int32_t pending) {
    // v11 ends with penalty (8 bytes), trailer magic (4), checksum (8): the queues go before the
    // penalty; version 7 has no episode body (4 bytes after the running flag, at byte
    // 8 + 4 + config + 8 + 8 + 1).
    std::string f = v11.substr(0, v11.size() - 20);
    const std::uint32_t queue_magic = 0x4147534e, externals = 0, version = 7;
    const int rows = 4;  // ant4's modules
    const std::int32_t head[5] = {1, rows, obs_dim, 2, pending};
    f.append(reinterpret_cast<const char*>(&queue_magic), 4);
    f.append(reinterpret_cast<const char*>(head), sizeof(head));
    f.append(static_cast<std::size_t>(rows * obs_dim) * sizeof(float), '\0');
    f.append(reinterpret_cast<const char*>(&externals), 4);
    f.append(v11, v11.size() - 20, 12);  // penalty, trailer magic
    f.replace(4, 4, reinterpret_cast<const char*>(&version), 4);
    std::uint64_t config_size = 0;  // putString: an 8-byte length, then the text
    std::memcpy(&config_size, f.data() + 8, 8);
    f.erase(8 + 8 + config_size + 8 + 8 + 1, 4);
    const std::uint64_t h = agsp::leg_controller::bytesChecksum(f);
    f.append(reinterpret_cast<const char*>(&h), 8);
    std::ofstream(path, std::ios::binary | std::ios::trunc) << f;
  };
  v7(0);
  c.steps = 400;
  {
    Trainer resumed(c, d, true, nullptr);
    EXPECT_EQ(resumed.envSteps(), 300);
    EXPECT_EQ(resumed.td3().terminationPenalty(), penalty);
    resumed.run();
    EXPECT_EQ(resumed.envSteps(), 400);
  }
  v7(1);
  const std::string why = resumeRefusal(c, d);
  EXPECT_NE(why.find("n-step queue section is corrupt or not empty"), std::string::npos) << why;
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

// --resume on a directory that holds a finished run but no checkpoint.bin (every committed
// result) must not start afresh over it: refused, every file as it was. A run killed before its
// first checkpoint restarts.
TEST(Trainer, ResumeNeverOverwritesARunWithoutCheckpoint) {
  TrainConfig c = small();
  c.steps = 400;
  const std::string d = freshDir("no_checkpoint");
  Trainer(c, d, false, nullptr).run();
  fs::remove(d + "/checkpoint.bin");
  const std::string metrics = fileBytes(d + "/metrics.csv"), policy = fileBytes(d + "/policy.pt");
  try {
    Trainer(c, d, true, nullptr);
    ADD_FAILURE() << "a finished run without checkpoint was started afresh";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no checkpoint.bin"), std::string::npos) << e.what();
  }
  EXPECT_EQ(fileBytes(d + "/metrics.csv"), metrics);
  EXPECT_EQ(fileBytes(d + "/policy.pt"), policy);
  // Killed before its first checkpoint (exported at 200 < checkpoint_interval 300): restarts.
  TrainConfig early = small();
  early.eval_interval = 200;
  const std::string e = freshDir("killed_early");
  {
    Trainer t(early, e, false, nullptr);
    t.stopAfter(250);
    t.run();
  }
  fs::remove(e + "/checkpoint.bin");
  EXPECT_NO_THROW(Trainer(early, e, true, nullptr));
}

// What an interrupted write left (a partial checkpoint.bin.tmp can be hundreds of MB) is
// removed when a trainer takes the directory; a resume then works from the last checkpoint.
TEST(Trainer, LeftoverTemporaryFilesAreRemovedAtStart) {
  TrainConfig c = small();
  c.steps = 600;
  const std::string d = freshDir("leftover_tmp");
  {
    Trainer t(c, d, false, nullptr);
    t.stopAfter(300);
    t.run();
  }
  std::ofstream(d + "/checkpoint.bin.tmp") << std::string(4096, 'x');
  std::ofstream(d + "/best/policy.pt.tmp") << "partial";
  Trainer resumed(c, d, true, nullptr);
  EXPECT_FALSE(fs::exists(d + "/checkpoint.bin.tmp"));
  EXPECT_FALSE(fs::exists(d + "/best/policy.pt.tmp"));
  EXPECT_EQ(resumed.envSteps(), 300);
}

// A damaged eval.csv row is named (file and line) before anything is cut, not reported as a
// corrupt checkpoint; a refused resume names the keys that differ.
TEST(Trainer, ResumeErrorsNameWhatIsWrong) {
  TrainConfig c = small();
  c.steps = 900;
  c.eval_interval = 200;  // rows at 200, 400, 600 before the checkpoint at 600
  const std::string d = freshDir("named_errors");
  {
    Trainer t(c, d, false, nullptr);
    t.stopAfter(600);
    t.run();
  }
  const std::string eval = fileBytes(d + "/eval.csv");
  std::string damaged = eval;
  const auto second = damaged.find('\n', damaged.find('\n') + 1) + 1;  // row 2 (line 3)
  damaged.replace(second, 12, "400,1,xyz,,,");
  std::ofstream(d + "/eval.csv", std::ios::trunc) << damaged;
  const std::string metrics = fileBytes(d + "/metrics.csv");
  std::ofstream(d + "/metrics.csv", std::ios::app) << "999,999,junk\n";
  const std::string grown = fileBytes(d + "/metrics.csv");
  try {
    Trainer(c, d, true, nullptr);
    ADD_FAILURE() << "a damaged eval.csv was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("eval.csv line 3"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find("checkpoint.bin is corrupt"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(fileBytes(d + "/metrics.csv"), grown);  // nothing was cut
  std::ofstream(d + "/eval.csv", std::ios::trunc) << eval;
  TrainConfig other = c;
  other.batch = 16;
  other.tau = 0.01;
  try {
    Trainer(other, d, true, nullptr);
    ADD_FAILURE() << "a changed config was resumed";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("batch (32 vs 16)"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("tau"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find("legs"), std::string::npos) << e.what();
  }
}
