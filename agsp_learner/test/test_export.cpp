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

#include "agsp_learner/evaluator.h"
#include "agsp_learner/replay_buffer.h"
#include "agsp_learner/td3.h"
#include "agsp_learner/trainer.h"
#include "agsp_leg_controller/file_checksum.h"
#include "agsp_leg_controller/leg_controller.h"
#include "agsp_leg_controller/policy_runtime.h"
#include "agsp_sim/ant_env.h"
#include "test_util.h"

using agsp::learner::Td3;
using namespace agsp_test;

#include "agsp_predictor/dv_predictor.h"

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
  EXPECT_NO_THROW(agsp::leg_controller::PolicyRuntime{d});
  EXPECT_NO_THROW(agsp::learner::loadRunPredictor(d, back));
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
    agsp::learner::loadRunPredictor(mixed("predictor.pt"), back);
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
  testing::internal::CaptureStderr();  // loads, and says loudly that nothing checked it
  EXPECT_NO_THROW(agsp::learner::loadRunPredictor(old_predictor, back));
  EXPECT_NE(testing::internal::GetCapturedStderr().find("no checksum"), std::string::npos);
}

TEST(PolicyRuntime, RejectsMissingAndMismatchedFiles) {
  EXPECT_THROW(agsp::leg_controller::PolicyRuntime("/nonexistent/run"), std::runtime_error);
  const std::string d = freshDir("badpolicy");
  fs::create_directories(d);
  std::ofstream(d + "/policy.json")
      << "{\"format\": \"agsp_policy\", \"version\": 1, \"method\": \"baseline\"}";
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

// agsp_eval's path (loadRunConfig + loadRunPredictor + evaluate) on an exported agsp run: its
// predictor fills the dV slots and is scored; a config that does not match the export (another
// architecture, another leg count) is refused by the key's name.
TEST(Export, AnAgspRunEvaluatesWithItsPredictor) {
  TrainConfig c = small();
  c.method = "agsp";
  c.steps = 400;
  const std::string d = freshDir("agsp_export");
  Trainer(c, d, false, nullptr).run();
  const TrainConfig back = agsp::learner::loadRunConfig(d);
  const auto p = agsp::learner::loadRunPredictor(d, back);
  ASSERT_TRUE(p->ready());
  agsp::sim::AntEnvConfig env;
  env.max_steps = 50;
  agsp::leg_controller::PolicyRuntime policy(d);
  agsp::learner::EvalOptions options;
  options.predictor = p.get();
  const auto r = agsp::learner::evaluate(
      env, agsp::learner::AgentKind::kModules,
      [&](const float* o, int n, float* out) { policy.act(o, n, out); }, 1, 5, options);
  ASSERT_TRUE(r.has_prediction);
  EXPECT_GT(r.prediction.steps(), 0);
  EXPECT_TRUE(std::isfinite(r.prediction.normalizedError()));
  for (const auto& [key, change] :
       std::vector<std::pair<std::string, std::function<void(TrainConfig&)>>>{
           {"heads", [](TrainConfig& t) { t.agsp_heads = 4; }},
           {"seq_len", [](TrainConfig& t) { t.agsp_seq_len = 4; }},
           {"legs", [](TrainConfig& t) { t.legs = 6; }},
           {"kind", [](TrainConfig& t) { t.predictor = "kalman"; }}}) {
    TrainConfig other = back;
    change(other);
    try {
      agsp::learner::loadRunPredictor(d, other);
      ADD_FAILURE() << "a config with another " << key << " was accepted";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(key == "legs" ? "legs" : key), std::string::npos)
          << e.what();
    }
  }
}

// Failures by cause wherever a user looks: every eval.csv row splits its failures into torso
// below / above the healthy range, non-finite state and low return, and the trainer's log names
// how each early episode ended (never "fell" for a bound above the range).
TEST(Export, FailuresAreCountedByCause) {
  TrainConfig c = small();
  c.steps = 800;
  c.eval_episodes = 3;
  const std::string d = freshDir("causes");
  std::ostringstream log;
  Trainer(c, d, false, &log).run();
  const auto rows = lines(d + "/eval.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_NE(rows[0].find("torso_below_range,torso_above_range,non_finite,low_return"),
            std::string::npos);
  for (std::size_t i = 1; i < rows.size(); ++i) {
    std::vector<double> f;
    std::stringstream in(rows[i]);
    for (std::string v; std::getline(in, v, ',');) f.push_back(std::stod(v));
    ASSERT_EQ(f.size(), 19u) << rows[i];
    const double failures = f[7] * f[1];  // failure_rate x episodes
    EXPECT_NEAR(f[15] + f[16] + f[17] + f[18], failures, 1e-9) << rows[i];
  }
  EXPECT_EQ(log.str().find("(fell)"), std::string::npos);
  const auto metrics = lines(d + "/metrics.csv");
  int terminated = 0;
  for (std::size_t i = 1; i < metrics.size(); ++i)
    terminated += metrics[i].substr(metrics[i].rfind(',', metrics[i].rfind(',') - 1) - 1, 1) == "1";
  const std::string text = log.str();
  int named = 0;
  for (const char* cause : {"torso_below_range", "torso_above_range", "non_finite"})
    for (auto at = text.find(cause); at != std::string::npos; at = text.find(cause, at + 1))
      ++named;
  EXPECT_EQ(named, terminated) << text;
}

// A run started before the causes were counted keeps its eval.csv layout when resumed.
TEST(Export, AnOlderRunsEvalCsvKeepsItsLayoutOnResume) {
  TrainConfig c = small();
  c.steps = 900;
  c.eval_interval = 300;
  const std::string d = freshDir("old_eval_layout");
  {
    Trainer t(c, d, false, nullptr);
    t.stopAfter(300);
    t.run();
  }
  // Rewrite eval.csv as an older trainer wrote it (no cause columns); the checkpoint's size
  // record follows the file, so resume the same byte count.
  auto rows = lines(d + "/eval.csv");
  ASSERT_EQ(rows.size(), 2u);
  const std::string old_header =
      "env_steps,episodes,mean_return,std_return,min_return,max_return,mean_length,failure_rate,"
      "early_termination_rate,mean_forward_velocity,mean_forward,mean_healthy,mean_ctrl,"
      "mean_contact,wall_s";
  std::string row = rows[1];
  for (int k = 0; k < 4; ++k) row = row.substr(0, row.rfind(','));
  // Pad to the recorded size so that resume accepts the file and cuts nothing of it.
  const std::size_t size = fs::file_size(d + "/eval.csv");
  std::string text = old_header + "\n" + row;
  text += std::string(size - text.size() - 1, ' ') + "\n";
  std::ofstream(d + "/eval.csv", std::ios::trunc) << text;
  Trainer resumed(c, d, true, nullptr);
  resumed.run();
  rows = lines(d + "/eval.csv");
  ASSERT_EQ(rows.size(), 4u);
  for (std::size_t i = 2; i < rows.size(); ++i)
    EXPECT_EQ(std::count(rows[i].begin(), rows[i].end(), ','), 14) << rows[i];
}

// module_view local end to end: the trainer learns with the local view (its joint critic sees
// the observed legs' actions), the export says which view it needs, a leg module loads it, and
// the same policy runs on a body it never saw (zero-shot, 4 -> 8 legs). A full-view export
// keeps its old format (no module_view field) and reads as full; a bad field is refused by name.
TEST(Export, ALocalViewPolicyRunsOnAnyLegCount) {
  TrainConfig c = small();
  c.steps = 400;
  c.module_view = "local";
  c.module_neighbours = 1;
  const std::string d = freshDir("local_view");
  Trainer t(c, d, false, nullptr);
  t.run();
  EXPECT_EQ(t.td3().config().obs_dim, 11 + 12 + 3);
  EXPECT_EQ(t.td3().config().joint_offsets, (std::vector<int>{0, 1, -1}));
  const auto info = agsp::leg_controller::readPolicyInfo(d);
  EXPECT_EQ(info.module_view, "local");
  EXPECT_EQ(info.neighbours, 1);
  EXPECT_EQ(info.obs_dim, 26);
  EXPECT_NO_THROW(agsp::leg_controller::LoadedPolicy::load(d, 3));
  agsp::leg_controller::PolicyRuntime policy(d);
  for (int legs : {4, 8}) {
    agsp::sim::AntEnvConfig env = agsp::learner::evalSetup(d, legs).env;
    env.max_steps = 30;
    agsp::learner::EvalOptions o;
    o.neighbours = info.neighbours;
    const auto r = agsp::learner::evaluate(
        env, agsp::learner::AgentKind::kModules,
        [&](const float* obs, int rows, float* out) {
          EXPECT_EQ(rows, legs);
          policy.act(obs, rows, out);
        },
        1, 3, o);
    EXPECT_GT(r.mean_length, 0.0) << legs;
  }
  // A leg controller given the robot's geometry runs it on that body (here the 8-leg ant's):
  // the module view is the robot's, leg 7 exists, the observation is still 26 values.
  const auto geometry = [](int legs) {
    agsp::sim::AntEnvConfig e;
    e.model.legs = legs;
    return agsp::learner::makeModuleView(agsp::sim::AntEnv(e).legs()).geometry();
  };
  const auto on8 = agsp::leg_controller::LoadedPolicy::load(d, 7, geometry(8));
  EXPECT_EQ(on8->view->legs(), 8);
  EXPECT_EQ(on8->view->obsDim(), 26);
  EXPECT_THROW(agsp::leg_controller::LoadedPolicy::load(d, 8, geometry(8)), std::runtime_error);
  // The full view's export is unchanged and reads as full; it runs only on its own body.
  TrainConfig f = small();
  f.steps = 400;
  const std::string full = freshDir("full_view");
  Trainer(f, full, false, nullptr).run();
  EXPECT_EQ(agsp::leg_controller::LoadedPolicy::load(full, 3, geometry(4))->view->legs(), 4);
  try {
    agsp::leg_controller::LoadedPolicy::load(full, 0, geometry(8));
    ADD_FAILURE() << "a full-view 4-leg policy was accepted on 8 legs";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("runs only on the body it was trained on"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(lines(full + "/policy.json").size(), lines(d + "/policy.json").size() - 2);
  EXPECT_EQ(agsp::leg_controller::readPolicyInfo(full).module_view, "full");
  std::string json = fileBytes(d + "/policy.json");
  json.replace(json.find("\"local\""), 7, "\"ring\"");
  std::ofstream(d + "/policy.json", std::ios::trunc) << json;
  try {
    agsp::leg_controller::readPolicyInfo(d);
    ADD_FAILURE() << "module_view ring was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'module_view'"), std::string::npos) << e.what();
  }
}
