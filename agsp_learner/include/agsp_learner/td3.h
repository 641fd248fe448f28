#pragma once

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "agsp_predictor/agsp_model.h"

namespace agsp::learner {

class ReplayBuffer;

/// \brief See agsp::predictor::useSingleThread (defined with the other LibTorch code there).
using predictor::useSingleThread;

/// \brief TD3 hyper-parameters (Fujimoto et al. 2018; the thesis's learning rates and batch).
struct Td3Config {
  int obs_dim = 30;
  int act_dim = 2;
  std::vector<int> hidden{256, 256};
  double actor_lr = 1e-3;
  double critic_lr = 2e-3;
  int batch = 200;
  double gamma = 0.99;
  double tau = 0.005;
  double policy_noise = 0.2;  ///< target policy smoothing noise std
  double noise_clip = 0.5;
  int policy_delay = 2;       ///< actor and target updates every policy_delay critic updates
  std::uint64_t seed = 0;     ///< network initialization
  /// 1: the critic sees the module's own action (Q(o_i, a_i)). N > 1: the critic sees the
  /// actions of all N legs of the step, own first then clockwise (Q(o_i, a_i, a_i+1, ...)), the
  /// target uses the target actor on every leg's next observation, and the actor step varies
  /// only the own action (a centralized critic for decentralized actors; needs sampleJoint).
  int joint_legs = 1;
  /// With joint_legs > 1: rows per env step in the buffer (0: joint_legs) and the legs the critic
  /// sees as offsets from the module's own leg (empty: 0, 1, ..., joint_legs - 1); a local
  /// module view's critic sees its observed legs (ModuleView::observedOffsets).
  int step_rows = 0;
  std::vector<int> joint_offsets;
  /// With joint_legs > 1: the buffer holds steps of different leg counts (a mix of bodies;
  /// ReplayBuffer::sampleJointMixed), step_rows is unused.
  bool mixed_steps = false;
};

/// \brief Losses of one update.
struct Td3Losses {
  double critic = 0.0;
  /// Last actor loss (-Q1 plus the pre-activation term), valid when actor_updated.
  double actor = 0.0;
  bool actor_updated = false;
};

/// \brief TD3 with a fused twin critic, all on flat parameter buffers (LibTorch inside, not in
/// this header). Actor: obs -> hidden (ReLU) ... -> act (tanh). Critics: (obs, act) -> 1.
///
/// Speed: both critics run as one batched network; each network's parameters, gradients and
/// Adam moments live in one flat buffer, so Adam and the soft update are a handful of vector
/// ops; the actor step computes no critic weight gradients; batches are sampled into
/// preallocated tensors. Single-threaded use only.
class Td3 {
 public:
  explicit Td3(const Td3Config& config);
  ~Td3();
  Td3(const Td3&) = delete;
  Td3& operator=(const Td3&) = delete;

  const Td3Config& config() const;
  /// \brief Deterministic actions for `rows` observations (rows x obs_dim -> rows x act_dim).
  void act(const float* obs, int rows, float* out) const;
  /// \brief Samples a batch from the buffer and performs one TD3 update.
  Td3Losses update(const ReplayBuffer& buffer, std::mt19937_64& rng);
  /// \brief One TD3 update on a given batch (noise: batch x act_dim standard normals for the
  /// target policy smoothing, or null for none).
  Td3Losses updateOnBatch(const float* obs, const float* act, const float* reward,
                          const float* next_obs, const float* not_done, const float* noise);
  /// \brief The TD3 target y = r + gamma * not_done * min(Q1', Q2')(s', clip(pi'(s') + eps)),
  /// computed by the same code as update(); rows must equal the batch size.
  std::vector<float> targetQ(const float* reward, const float* next_obs, const float* not_done,
                             const float* noise, int rows) const;
  /// \brief Both critics' values (rows x 2) for given observations and actions.
  std::vector<float> criticValues(const float* obs, const float* act, int rows) const;

  /// \brief Parameter sets as flat float vectors (layout documented in td3.cpp).
  enum class Net { kActor, kCritic, kActorTarget, kCriticTarget };
  std::vector<float> parameters(Net net) const;
  /// \brief Overwrites one parameter set; throws std::invalid_argument on a size mismatch.
  void setParameters(Net net, const std::vector<float>& values);
  std::int64_t criticUpdates() const;
  std::int64_t actorUpdates() const;
  /// \brief Subtracted from the target of every terminal transition (not_done 0) from the next
  /// update on: the cost of leaving the healthy range, applied when a batch is used, so the
  /// buffer keeps the env's rewards and the penalty may change during a run.
  void setTerminationPenalty(double penalty);
  double terminationPenalty() const;

  /// \brief Full learning state (networks, targets, Adam moments, counters), binary.
  void save(std::ostream& out) const;
  /// \brief Loads a state saved by a Td3 of the same config; throws std::runtime_error otherwise.
  void load(std::istream& in);
  /// \brief Writes the actor as a LibTorch archive (layers.K.weight [out, in], layers.K.bias)
  /// that agsp_leg_controller::PolicyRuntime loads.
  /// \brief True if every weight of the actor, the critics and their targets is finite.
  bool finite() const;
  void exportActor(const std::string& path) const;

  /// \brief One matrix product shape of an update, (m x k) * (k x n), and how often it runs per
  /// update on average over the policy delay (agsp_bench counts FLOPs and times sgemm on these).
  struct MatmulShape {
    std::int64_t m, k, n;
    double count;
  };
  static std::vector<MatmulShape> matmulShapes(const Td3Config& c);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace agsp::learner
