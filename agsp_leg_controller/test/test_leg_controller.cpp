// One leg's control law without ROS, and the background loader.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <mutex>
#include <regex>
#include <thread>
#include <vector>

#include "agsp_leg_controller/background_loader.h"
#include "agsp_leg_controller/file_checksum.h"
#include "agsp_leg_controller/leg_controller.h"

namespace fs = std::filesystem;
using agsp::leg_controller::LegController;
using agsp::leg_controller::LoadedPolicy;
using agsp::leg_controller::RobotState;

namespace {

// A committed 4-leg module policy (results/ant4/baseline/seed2).
const std::string kPolicy = std::string(AGSP_REPO_DIR) + "/results/ant4/baseline/seed2";
// A committed 4-leg agsp policy (its modules expect the AGSP prediction).
const std::string kAgspPolicy =
    std::string(AGSP_REPO_DIR) + "/results/ant4/agsp/seed1";

RobotState standing() {
  RobotState s;
  s.z = 0.55;
  s.quaternion = {0.99, 0.0, 0.05, 0.1};
  s.linear_velocity = {0.3, -0.1, 0.02};
  s.angular_velocity = {0.1, 0.2, -0.3};
  s.hip_angle = {0.1, -0.2, 0.3, -0.4};
  s.knee_angle = {0.7, -0.6, -0.8, 0.9};
  s.hip_velocity = {1.0, -1.0, 0.5, 0.0};
  s.knee_velocity = {0.0, 0.2, -0.3, 0.4};
  return s;
}

TEST(LegController, BeforeAPolicyExploresWhenTrainingAndIsStillOtherwise) {
  LegController::Options o;
  o.leg = 2;
  o.training = true;
  LegController train(o);
  double sum = 0;
  for (int k = 0; k < 50; ++k) {
    const auto c = train.compute(standing(), nullptr);
    EXPECT_TRUE(c.accepted);
    EXPECT_FALSE(c.from_policy);
    EXPECT_LE(std::abs(c.hip), 1.0);
    EXPECT_LE(std::abs(c.knee), 1.0);
    sum += std::abs(c.hip) + std::abs(c.knee);
  }
  EXPECT_GT(sum, 10.0);  // uniform in [-1, 1]: mean |a| = 0.5
  o.training = false;
  LegController deploy(o);
  const auto c = deploy.compute(standing(), nullptr);
  EXPECT_EQ(c.hip, 0.0);
  EXPECT_EQ(c.knee, 0.0);
}

TEST(LegController, RunsTheSharedActorOnItsOwnObservation) {
  const auto p = LoadedPolicy::load(kPolicy, 1);
  LegController::Options o;
  o.leg = 1;
  LegController leg(o);
  leg.setPolicy(p);
  const RobotState s = standing();
  const auto c = leg.compute(s, nullptr);
  ASSERT_TRUE(c.accepted) << c.error;
  EXPECT_TRUE(c.from_policy);
  std::vector<float> obs(p->view->obsDim());
  p->view->legObservation(s, 1, nullptr, obs.data());
  float a[2];
  p->runtime->act(obs.data(), 1, a);
  EXPECT_FLOAT_EQ(static_cast<float>(c.hip), a[0]);
  EXPECT_FLOAT_EQ(static_cast<float>(c.knee), static_cast<float>(p->view->geometry()[1].knee_sign) * a[1]);
  // Training adds bounded noise around the same action.
  o.training = true;
  o.exploration_noise = 0.1;
  LegController noisy(o);
  noisy.setPolicy(p);
  const auto n = noisy.compute(s, nullptr);
  EXPECT_NE(n.hip, c.hip);
  EXPECT_LT(std::abs(n.hip - c.hip), 0.6);
  EXPECT_LE(std::abs(n.hip), 1.0);
  // The learner's noise (a PolicyUpdate's) replaces the start-up value: 0 is the policy's action.
  noisy.setExplorationNoise(0.0);
  EXPECT_EQ(noisy.explorationNoise(), 0.0);
  const auto quiet = noisy.compute(s, nullptr);
  EXPECT_EQ(quiet.hip, c.hip);
  EXPECT_EQ(quiet.knee, c.knee);
  for (const double bad : {-0.1, std::nan(""), static_cast<double>(INFINITY)})
    EXPECT_THROW(noisy.setExplorationNoise(bad), std::invalid_argument) << bad;
  EXPECT_EQ(noisy.explorationNoise(), 0.0);  // a refused value changes nothing
  o.exploration_noise = std::nan("");
  EXPECT_THROW(LegController{o}, std::invalid_argument);
}

TEST(LegController, RejectsNonFiniteInputWithZeroTorque) {
  LegController::Options o;
  o.leg = 0;
  LegController leg(o);
  leg.setPolicy(LoadedPolicy::load(kPolicy, 0));
  RobotState s = standing();
  s.knee_velocity[3] = std::nan("");
  auto c = leg.compute(s, nullptr);
  EXPECT_FALSE(c.accepted);
  EXPECT_EQ(c.hip, 0.0);
  EXPECT_EQ(c.knee, 0.0);
  EXPECT_FALSE(c.error.empty());
  const double dv[3] = {0.0, INFINITY, 0.0};
  c = leg.compute(standing(), dv);
  EXPECT_FALSE(c.accepted);
  s = standing();
  s.hip_angle.pop_back();  // wrong size
  c = leg.compute(s, nullptr);
  EXPECT_FALSE(c.accepted);
}

TEST(LegController, AnOverflowingPolicyOutputIsRejectedWithZeroTorque) {
  // Finite but huge readings (a broken encoder) overflow the hidden layers: inf - inf is NaN, and
  // tanh and clamp pass NaN on. The controller must not command it. (The plausibility limits
  // are opened up here so the state reaches the actor.)
  LegController::Options o;
  o.leg = 0;
  o.limits.max_linear_velocity = o.limits.max_joint_velocity = 1e39;
  LegController leg(o);
  leg.setPolicy(LoadedPolicy::load(kPolicy, 0));
  RobotState s = standing();
  for (auto* v : {&s.hip_velocity, &s.knee_velocity}) {
    for (double& x : *v) x = 3e38;
  }
  s.linear_velocity = {3e38, -3e38, 3e38};
  const auto c = leg.compute(s, nullptr);
  EXPECT_FALSE(c.accepted);
  EXPECT_EQ(c.hip, 0.0);
  EXPECT_EQ(c.knee, 0.0);
  EXPECT_NE(c.error.find("output is not finite"), std::string::npos)
      << c.error;  // not the input check
}

TEST(LegController, RejectsFiniteButImplausibleInputWithZeroTorque) {
  struct Case {
    const char* field;
    void (*spoil)(RobotState*);
  };
  const Case cases[] = {
      {"linear_velocity", [](RobotState* s) { s->linear_velocity[0] = 1e30; }},
      {"angular_velocity", [](RobotState* s) { s->angular_velocity[2] = -60.0; }},
      {"quaternion", [](RobotState* s) { s->quaternion = {0, 0, 0, 0}; }},
      {"quaternion", [](RobotState* s) { s->quaternion = {10, 0, 0, 0}; }},
      {"knee_velocity", [](RobotState* s) { s->knee_velocity[2] = 500.0; }},
      {"hip_angle", [](RobotState* s) { s->hip_angle[1] = 7.0; }},
      {"z", [](RobotState* s) { s->z = 50.0; }},
  };
  LegController::Options o;
  o.leg = 0;
  LegController deployed(o);
  deployed.setPolicy(LoadedPolicy::load(kPolicy, 0));
  o.training = true;  // the uniform warm-up explores, but not on a broken sensor
  LegController warm_up(o);
  for (LegController* leg : {&deployed, &warm_up}) {
    for (const Case& k : cases) {
      RobotState s = standing();
      k.spoil(&s);
      const auto c = leg->compute(s, nullptr);
      EXPECT_FALSE(c.accepted) << k.field;
      EXPECT_EQ(c.hip, 0.0);
      EXPECT_EQ(c.knee, 0.0);
      ASSERT_TRUE(c.implausible) << k.field;
      EXPECT_STREQ(c.implausible.field, k.field);
      EXPECT_NE(c.error.find(k.field), std::string::npos) << c.error;
    }
    // The same controller still acts on a good state.
    EXPECT_TRUE(leg->compute(standing(), nullptr).accepted);
  }
  // A wider limit lets the same reading through.
  o.training = false;
  o.limits.max_angular_velocity = 100.0;
  LegController wide(o);
  RobotState s = standing();
  s.angular_velocity[2] = -60.0;
  EXPECT_TRUE(wide.compute(s, nullptr).accepted);
  o.limits.max_torso_height = o.limits.min_torso_height;
  EXPECT_THROW(LegController bad(o), std::invalid_argument);
}

TEST(LoadedPolicy, RefusesNonFiniteBiases) {
  // The committed policy with one NaN bias in its output layer.
  const std::string d = testing::TempDir() + "agsp_nan_bias";
  fs::remove_all(d);
  fs::create_directories(d);
  fs::copy_file(kPolicy + "/policy.json", d + "/policy.json");
  torch::serialize::InputArchive in;
  in.load_from(kPolicy + "/policy.pt");
  std::vector<torch::Tensor> weights, biases;
  for (int k = 0;; ++k) {
    torch::Tensor w, b;  // fresh each time: try_read fills the tensor it is given in place
    if (!in.try_read("layers." + std::to_string(k) + ".weight", w) ||
        !in.try_read("layers." + std::to_string(k) + ".bias", b))
      break;
    weights.push_back(w);
    biases.push_back(b.clone());
  }
  ASSERT_GE(weights.size(), 2u);
  biases.back()[1] = std::nanf("");
  torch::serialize::OutputArchive out;
  for (std::size_t k = 0; k < weights.size(); ++k) {
    out.write("layers." + std::to_string(k) + ".weight", weights[k]);
    out.write("layers." + std::to_string(k) + ".bias", biases[k]);
  }
  out.save_to(d + "/policy.pt");
  // The sidecar records the new file's checksum: the NaN itself must be what is refused.
  {
    std::ifstream in_json(d + "/policy.json");
    std::string json((std::istreambuf_iterator<char>(in_json)), std::istreambuf_iterator<char>());
    const auto at = json.find("\"weights_fnv1a\": \"");
    ASSERT_NE(at, std::string::npos);
    json.replace(at + 18, 16,
                 agsp::leg_controller::checksumHex(agsp::leg_controller::fileChecksum(d + "/policy.pt")));
    std::ofstream(d + "/policy.json", std::ios::trunc) << json;
  }
  try {
    LoadedPolicy::load(d, 0);
    FAIL() << "a policy with a NaN bias was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not finite"), std::string::npos) << e.what();
  }
}

TEST(LoadedPolicy, RefusesWrongLegsAndDimensions) {
  EXPECT_THROW(LoadedPolicy::load(kPolicy, 4), std::runtime_error);   // a 4-leg policy has no leg 4
  EXPECT_THROW(LoadedPolicy::load("/nonexistent", 0), std::runtime_error);
  // The same weights described as an 8-leg policy (obs_dim still the 4-leg module's, so the
  // weights fit their own sidecar): the 8-leg module's observation size does not fit them.
  const std::string d = testing::TempDir() + "agsp_wrong_dims";
  fs::remove_all(d);
  fs::create_directories(d);
  fs::copy_file(kPolicy + "/policy.pt", d + "/policy.pt");
  std::ifstream in(kPolicy + "/policy.json");
  std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string before = json;
  json = std::regex_replace(json, std::regex("\"legs\": 4"), "\"legs\": 8");
  json = std::regex_replace(
      json, std::regex("\"leg_angles_deg\": \\[[^\\]]*\\]"),
      "\"leg_angles_deg\": [22.5, -22.5, -67.5, -112.5, -157.5, 157.5, 112.5, 67.5]");
  json = std::regex_replace(json, std::regex("\"knee_sign\": \\[[^\\]]*\\]"),
                            "\"knee_sign\": [1, 1, 1, 1, -1, -1, -1, -1]");
  ASSERT_NE(json, before);
  std::ofstream(d + "/policy.json") << json;
  ASSERT_EQ(agsp::leg_controller::readPolicyInfo(d).legs, 8);
  try {
    LoadedPolicy::load(d, 0);
    FAIL() << "a policy with the wrong dimensions was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("do not fit a 8-leg module"), std::string::npos)
        << e.what();
  }
  // A method the controllers do not know is refused by name, not run as a baseline.
  json = std::regex_replace(before, std::regex("\"method\": \"[a-z]+\""), "\"method\": \"agps\"");
  std::ofstream(d + "/policy.json", std::ios::trunc) << json;
  try {
    agsp::leg_controller::readPolicyInfo(d);
    FAIL() << "a policy with method 'agps' was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'method' is 'agps'"), std::string::npos) << e.what();
  }
}

TEST(LoadedPolicy, RequiresThePredictionInputItsMethodWasTrainedOn) {
  const auto baseline = LoadedPolicy::load(kPolicy, 0);
  EXPECT_NO_THROW(LoadedPolicy::requirePredictionInput(baseline->runtime->info(), false, kPolicy));
  EXPECT_THROW(LoadedPolicy::requirePredictionInput(baseline->runtime->info(), true, kPolicy),
               std::runtime_error);
  const auto agsp = LoadedPolicy::load(kAgspPolicy, 0);
  ASSERT_EQ(agsp->runtime->info().method, "agsp");
  EXPECT_NO_THROW(LoadedPolicy::requirePredictionInput(agsp->runtime->info(), true, kAgspPolicy));
  try {
    LoadedPolicy::requirePredictionInput(agsp->runtime->info(), false, kAgspPolicy);
    FAIL() << "an agsp policy was accepted without its prediction";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("use_prediction"), std::string::npos) << e.what();
  }
}

TEST(BackgroundLoader, LoadsOffThreadAndTheNewestRequestWins) {
  // The first load is held until four more requests have arrived: they collapse into one load,
  // of the newest, so the loads are exactly v0 then v4, on the loader's own thread.
  std::mutex m;
  std::condition_variable cv;
  std::vector<std::string> loaded;
  bool started = false, release = false;
  const auto caller = std::this_thread::get_id();
  std::atomic<bool> other_thread{true};
  {
    agsp::leg_controller::BackgroundLoader loader([&](const std::string& p) {
      if (std::this_thread::get_id() == caller) other_thread = false;
      std::unique_lock<std::mutex> lock(m);
      started = true;
      cv.notify_all();
      cv.wait_for(lock, std::chrono::seconds(10), [&] { return release; });
      loaded.push_back(p);
      cv.notify_all();
    });
    loader.request("v0");
    {
      std::unique_lock<std::mutex> lock(m);
      ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(10), [&] { return started; }));
    }
    for (int k = 1; k < 5; ++k) loader.request("v" + std::to_string(k));
    {
      std::unique_lock<std::mutex> lock(m);
      release = true;
      cv.notify_all();
      cv.wait_for(lock, std::chrono::seconds(10), [&] { return loaded.size() >= 2; });
    }
  }  // the destructor joins: no load may follow
  EXPECT_EQ(loaded, (std::vector<std::string>{"v0", "v4"}));
  EXPECT_TRUE(other_thread.load());
}

}  // namespace

// The exploration stream is the episode's: the same episode explores alike (reproducible), the
// next one differently (a resumed training does not repeat its first episodes' noise).
TEST(LegController, EachEpisodeHasItsOwnExplorationStream) {
  LegController::Options o;
  o.leg = 1;
  o.training = true;
  o.seed = 3001;
  LegController a(o), b(o);
  RobotState s;
  s.z = 0.55;
  s.hip_angle = s.knee_angle = s.hip_velocity = s.knee_velocity = std::vector<double>(4, 0.0);
  const auto draws = [&s](LegController& c, std::uint32_t episode) {
    c.startEpisode(episode);
    std::vector<double> out;
    for (int k = 0; k < 5; ++k) {
      const auto cmd = c.compute(s, nullptr);
      out.push_back(cmd.hip);
      out.push_back(cmd.knee);
    }
    return out;
  };
  const auto a16 = draws(a, 16);
  EXPECT_EQ(draws(b, 16), a16);
  EXPECT_NE(draws(b, 17), a16);
  EXPECT_NE(draws(a, 0), a16);
}
