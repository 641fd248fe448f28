#include <dlfcn.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "agsp_learner/replay_buffer.h"
#include "agsp_learner/td3.h"

using agsp::learner::ReplayBuffer;
using agsp::learner::Td3;
using agsp::learner::Td3Config;

namespace {

Td3Config tiny() {
  Td3Config c;
  c.obs_dim = 1;
  c.act_dim = 1;
  c.hidden = {1};
  c.batch = 4;
  return c;
}

ReplayBuffer randomBuffer(const Td3Config& c, int rows, std::uint64_t seed) {
  ReplayBuffer b(rows, c.obs_dim, c.act_dim);
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> g;
  std::vector<float> o(c.obs_dim), a(c.act_dim), n(c.obs_dim);
  for (int i = 0; i < rows; ++i) {
    for (auto& v : o) v = g(rng);
    for (auto& v : a) v = std::tanh(g(rng));
    for (auto& v : n) v = g(rng);
    b.addRows(1, o.data(), a.data(), g(rng), n.data(), i % 7 == 0);
  }
  return b;
}

}  // namespace

// Hand-built target networks: pi'(s) = 0.3 (tanh of a bias), Q1'(s, a) = relu(a),
// Q2'(s, a) = 3 relu(a). y = r + gamma * not_done * relu(clip(0.3 + clip(0.2 eps, +-0.5), +-1)).
// OpenBLAS's own pool is not LibTorch's: useSingleThread must bring it to one thread too, or a
// run's numbers depend on OPENBLAS_NUM_THREADS (its threaded kernels round differently).
TEST(Threads, UseSingleThreadAlsoLimitsOpenBlas) {
  using Set = void (*)(int);
  using Get = int (*)();
  const auto set = reinterpret_cast<Set>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  const auto get = reinterpret_cast<Get>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  if (!set || !get) GTEST_SKIP() << "the BLAS loaded is not OpenBLAS";
  set(2);
  ASSERT_EQ(get(), 2);
  agsp::learner::useSingleThread();
  EXPECT_EQ(get(), 1);
}

TEST(Td3, TargetMatchesHandComputation) {
  Td3 td3(tiny());
  td3.setParameters(Td3::Net::kActorTarget, {0, 0, 0, std::atanh(0.3f)});
  // critic layout: W0 [2 critics][2 inputs: obs, act][1], b0 [2], W1 [2], b1 [2]
  td3.setParameters(Td3::Net::kCriticTarget, {0, 1, 0, 1, 0, 0, 1, 3, 0, 0});
  const float r[4] = {0.5f, 0.5f, -1.0f, 2.0f};
  const float next[4] = {0.1f, -3.0f, 7.0f, 0.0f};
  const float nd[4] = {1, 1, 1, 0};
  const float eps[4] = {2.0f, 5.0f, -10.0f, 1.0f};  // noise 0.4, 1.0 -> 0.5, -2 -> -0.5, 0.2
  const auto y = td3.targetQ(r, next, nd, eps, 4);
  EXPECT_NEAR(y[0], 0.5 + 0.99 * 0.7, 1e-6);
  EXPECT_NEAR(y[1], 0.5 + 0.99 * 0.8, 1e-6);
  EXPECT_NEAR(y[2], -1.0 + 0.99 * 0.0, 1e-6);  // 0.3 - 0.5 < 0: relu
  EXPECT_NEAR(y[3], 2.0, 1e-6);                // terminal: no bootstrap
  // The action is clamped to [-1, 1] after the noise.
  td3.setParameters(Td3::Net::kActorTarget, {0, 0, 0, std::atanh(0.9f)});
  const float big[4] = {2.0f, 2.0f, 2.0f, 2.0f};
  EXPECT_NEAR(td3.targetQ(r, next, nd, big, 4)[0], 0.5 + 0.99 * 1.0, 1e-6);
  // Without noise: plain r + gamma * min(Q1', Q2').
  EXPECT_NEAR(td3.targetQ(r, next, nd, nullptr, 4)[0], 0.5 + 0.99 * 0.9, 1e-6);
  // The termination penalty comes off the terminal row's target only, and can change between
  // updates (the adaptive penalty).
  const auto plain = td3.targetQ(r, next, nd, nullptr, 4);
  td3.setTerminationPenalty(40.0);
  EXPECT_EQ(td3.terminationPenalty(), 40.0);
  const auto penalized = td3.targetQ(r, next, nd, nullptr, 4);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(penalized[i], plain[i]) << i;
  EXPECT_NEAR(penalized[3], plain[3] - 40.0, 1e-5);
  td3.setTerminationPenalty(0.0);
  EXPECT_EQ(td3.targetQ(r, next, nd, nullptr, 4), plain);
  EXPECT_THROW(td3.setTerminationPenalty(-1.0), std::invalid_argument);
  EXPECT_THROW(td3.setTerminationPenalty(std::nan("")), std::invalid_argument);
}


TEST(Td3, PolicyDelayAndSoftUpdate) {
  Td3Config c;
  c.obs_dim = 5;
  c.act_dim = 2;
  c.hidden = {16, 16};
  c.batch = 8;
  c.policy_delay = 2;
  c.tau = 0.05;
  Td3 td3(c);
  auto buffer = randomBuffer(c, 100, 1);
  std::mt19937_64 rng(2);
  const auto actor0 = td3.parameters(Td3::Net::kActor);
  const auto actor_t0 = td3.parameters(Td3::Net::kActorTarget);
  const auto critic0 = td3.parameters(Td3::Net::kCritic);
  const auto critic_t0 = td3.parameters(Td3::Net::kCriticTarget);
  EXPECT_EQ(actor0, actor_t0);  // targets start as copies

  auto l1 = td3.update(buffer, rng);
  EXPECT_FALSE(l1.actor_updated);
  EXPECT_EQ(td3.parameters(Td3::Net::kActor), actor0);
  EXPECT_EQ(td3.parameters(Td3::Net::kActorTarget), actor_t0);
  EXPECT_EQ(td3.parameters(Td3::Net::kCriticTarget), critic_t0);
  EXPECT_NE(td3.parameters(Td3::Net::kCritic), critic0);

  auto l2 = td3.update(buffer, rng);
  EXPECT_TRUE(l2.actor_updated);
  EXPECT_EQ(td3.criticUpdates(), 2);
  EXPECT_EQ(td3.actorUpdates(), 1);
  const auto actor1 = td3.parameters(Td3::Net::kActor);
  const auto critic2 = td3.parameters(Td3::Net::kCritic);
  EXPECT_NE(actor1, actor0);
  // target <- (1 - tau) target + tau * online, for actor and critic, only on delayed steps
  const auto at = td3.parameters(Td3::Net::kActorTarget);
  const auto ct = td3.parameters(Td3::Net::kCriticTarget);
  for (std::size_t i = 0; i < at.size(); ++i) EXPECT_NEAR(at[i], actor_t0[i] + 0.05f * (actor1[i] - actor_t0[i]), 1e-6);
  for (std::size_t i = 0; i < ct.size(); ++i) EXPECT_NEAR(ct[i], critic_t0[i] + 0.05f * (critic2[i] - critic_t0[i]), 1e-6);
  td3.update(buffer, rng);
  EXPECT_EQ(td3.actorUpdates(), 1);
  EXPECT_EQ(td3.parameters(Td3::Net::kActor), actor1);
}

namespace {
// One-step episodes (terminal) with reward r = a0, 1500 updates; returns both critics' values
// at two (obs, action) points, a0 = 0.8 and -0.6, and the actor's actions there.
struct Bandit {
  std::vector<float> q;
  float act[2];
};
Bandit learnBandit() {
  Td3Config c;
  c.obs_dim = 2;
  c.act_dim = 1;
  c.hidden = {32, 32};
  c.batch = 64;
  Td3 td3(c);
  ReplayBuffer b(2000, 2, 1);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<float> u(-1, 1);
  for (int i = 0; i < 2000; ++i) {
    float o[2] = {u(rng), u(rng)}, a[1] = {u(rng)};
    b.addRows(1, o, a, a[0], o, true);
  }
  for (int i = 0; i < 1500; ++i) td3.update(b, rng);
  const float o[4] = {0.1f, 0.2f, -0.3f, 0.4f}, a[2] = {0.8f, -0.6f};
  Bandit out;
  out.q = td3.criticValues(o, a, 2);
  td3.act(o, 2, out.act);
  return out;
}
}  // namespace

TEST(Td3, CriticLearnsABanditReward) {
  // Q must regress on the reward r = a0 (actor irrelevant).
  const Bandit r = learnBandit();
  EXPECT_NEAR(r.q[0], 0.8f, 0.1f);
  EXPECT_NEAR(r.q[1], 0.8f, 0.1f);
  EXPECT_NEAR(r.q[2], -0.6f, 0.1f);
  // The actor climbs Q: it should now push its action up.
  EXPECT_GT(r.act[0], 0.5f);
  EXPECT_GT(r.act[1], 0.5f);
}

TEST(Td3, SaveLoadIsBitIdentical) {
  Td3Config c;
  c.obs_dim = 4;
  c.act_dim = 2;
  c.hidden = {8, 8};
  c.batch = 8;
  Td3 a(c);
  auto buffer = randomBuffer(c, 50, 4);
  std::mt19937_64 rng(5);
  for (int i = 0; i < 7; ++i) a.update(buffer, rng);
  std::stringstream s;
  a.save(s);
  c.seed = 99;  // different initialization, overwritten by load
  Td3 b(c);
  b.load(s);
  for (auto net : {Td3::Net::kActor, Td3::Net::kCritic, Td3::Net::kActorTarget, Td3::Net::kCriticTarget}) {
    EXPECT_EQ(a.parameters(net), b.parameters(net));
  }
  EXPECT_EQ(a.criticUpdates(), b.criticUpdates());
  std::mt19937_64 ra(6), rb(6);
  for (int i = 0; i < 3; ++i) {  // Adam moments and counters restored too: same next updates
    a.update(buffer, ra);
    b.update(buffer, rb);
  }
  EXPECT_EQ(a.parameters(Td3::Net::kActor), b.parameters(Td3::Net::kActor));
  EXPECT_EQ(a.parameters(Td3::Net::kCritic), b.parameters(Td3::Net::kCritic));
  c.obs_dim = 5;
  Td3 other(c);
  std::stringstream t;
  a.save(t);
  EXPECT_THROW(other.load(t), std::runtime_error);
}

// A 1-D point must learn to move to a target: obs (x, goal), x' = x + 0.2 a, r = -|x' - goal|.
TEST(Td3, LearnsToReachATarget) {
  Td3Config c;
  c.obs_dim = 2;
  c.act_dim = 1;
  c.hidden = {64, 64};
  c.batch = 64;
  c.seed = 1;
  Td3 td3(c);
  ReplayBuffer b(20000, 2, 1);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<float> u(-1, 1);
  std::normal_distribution<float> g(0, 0.1f);
  auto episode = [&](bool learn, bool random) {
    float x = u(rng), goal = u(rng), final_dist = 0;
    for (int t = 0; t < 20; ++t) {
      float o[2] = {x, goal}, a[1];
      if (random) {
        a[0] = u(rng);
      } else {
        td3.act(o, 1, a);
        if (learn) a[0] = std::clamp(a[0] + g(rng), -1.0f, 1.0f);
      }
      x = std::clamp(x + 0.2f * a[0], -2.0f, 2.0f);
      final_dist = std::fabs(x - goal);
      float n[2] = {x, goal};
      if (learn) {
        b.addRows(1, o, a, -final_dist, n, false);
        if (b.size() > 500) td3.update(b, rng);
      }
    }
    return final_dist;
  };
  double random_dist = 0;
  for (int e = 0; e < 50; ++e) random_dist += episode(false, true) / 50;
  for (int e = 0; e < 25; ++e) episode(true, true);  // warm-up
  for (int e = 0; e < 150; ++e) episode(true, false);
  double learned = 0;
  for (int e = 0; e < 50; ++e) learned += episode(false, false) / 50;
  EXPECT_GT(random_dist, 0.4);
  EXPECT_LT(learned, 0.1) << "random policy: " << random_dist;
}

// The actor step follows critic 1: actor pi(s) = tanh(z0) (its last bias), critic 1
// Q1(s, a) = a + 2 on [-1, 1] (critic step size ~0, so the actor step sees this critic): the
// actor loss is -Q1 and its first Adam step raises z0.
TEST(Td3, ActorStepFollowsTheCritic) {
  Td3Config c = tiny();
  c.policy_delay = 1;
  c.critic_lr = 1e-12;
  const float z0 = 2.0f;
  const double a0 = std::tanh(static_cast<double>(z0));
  const float obs[4] = {0.3f, -1.0f, 2.0f, 0.0f}, act[4] = {0, 0, 0, 0}, r[4] = {0, 0, 0, 0};
  const float nd[4] = {1, 1, 1, 1};
  Td3 td3(c);
  td3.setParameters(Td3::Net::kActor, {0, 0, 0, z0});
  td3.setParameters(Td3::Net::kCritic, {0, 1, 0, 1, 2, 2, 1, 1, 0, 0});
  const auto losses = td3.updateOnBatch(obs, act, r, obs, nd, nullptr);
  EXPECT_TRUE(losses.actor_updated);
  EXPECT_NEAR(losses.actor, -(a0 + 2.0), 1e-5);
  EXPECT_GT(td3.parameters(Td3::Net::kActor)[3], z0);
}
