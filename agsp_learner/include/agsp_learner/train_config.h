#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "agsp_learner/td3.h"
#include "agsp_predictor/dv_predictor.h"

namespace agsp::learner {

/// \brief Everything a training run depends on; written resolved to <run>/config.yaml.
///
/// The values each key takes and what it means are in one table (train_config.cpp), which
/// reading, validation, writing and `agsp_train --config-keys` (the README's table) share.
struct TrainConfig {
  // Run
  int legs = 4;
  /// Bodies training episodes draw from (each episode one, uniformly; `legs` among them, the
  /// body evaluations run on and the policy is exported for); empty: `legs` only.
  std::vector<int> train_legs;
  std::string method = "baseline";  ///< baseline | agsp | centralized
  long steps = 300000;              ///< env steps in total
  std::uint64_t seed = 0;
  // Env
  std::string ctrl_cost_mode = "thesis";  ///< thesis | sum | per_leg
  int max_episode_steps = 1000;
  // TD3 (thesis / Fujimoto et al. 2018): defaults are Td3Config's, defined once there
  std::vector<int> hidden = Td3Config().hidden;
  double actor_lr = Td3Config().actor_lr;
  double critic_lr = Td3Config().critic_lr;
  int batch = Td3Config().batch;
  double gamma = Td3Config().gamma;
  double tau = Td3Config().tau;
  double policy_noise = Td3Config().policy_noise;
  double noise_clip = Td3Config().noise_clip;
  int policy_delay = Td3Config().policy_delay;
  double exploration_noise = 0.1;
  long warmup_steps = 10000;        ///< uniform random actions, no updates
  int updates_per_step = 1;
  double termination_penalty = 0;   ///< off a terminal transition's target (start if adaptive)
  double termination_rate_target = 0;  ///< > 0: the penalty adapts (a Lagrange multiplier)
  double termination_penalty_lr = 1;   ///< its step per training episode
  long replay_capacity = 1000000;   ///< transitions (N per env step with A-CTDE)
  /// Module critics (baseline, agsp): "joint" = the critic also sees the other legs' actions of
  /// the step (centralized critic, decentralized actors); "local" = Q(o_i, a_i) as in the
  /// thesis. Ignored by the centralized method.
  std::string critic = "joint";
  std::string module_view = "full";  ///< full | local (ModuleView)
  int module_neighbours = 1;         ///< local view: legs observed on each side
  // Schedule
  long eval_interval = 10000;       ///< env steps between deterministic evaluations
  int eval_episodes = 5;
  long checkpoint_interval = 50000; ///< env steps between checkpoints (and at the end)
  double success_threshold = 1500.0;
  // Global state predictor (method agsp): see predictor::PredictorConfig
  std::string predictor = "agsp";             ///< agsp (transformer) | kalman (linear baseline)
  std::string agsp_objective = "supervised";  ///< supervised | rl (the thesis's)
  int agsp_seq_len = 5;
  std::string agsp_tokens = "body";  ///< body | pooled (predictor::TokenFeed)
  int agsp_d_model = 32;
  int agsp_layers = 8;
  int agsp_heads = 8;
  int agsp_expansion = 4;
  double agsp_lr = 1e-3;
  int agsp_batch = 64;
  double agsp_ema = 0.0;            ///< predictor weight averaging (0 = off)
  long predictor_interval = 5000;   ///< policy learning steps between predictor trainings
  int predictor_updates = 500;      ///< predictor updates per training
  long predictor_buffer = 200000;   ///< (window, dV) pairs kept for predictor training
  bool predictor_async = false;     ///< transformer: train in a second thread
  double kalman_forgetting = 1.0;   ///< forgetting factor of the statistics (1: all data alike)
  double kalman_ridge = 1e-3;       ///< prior precision on standardized features, per sample
};

/// \brief Throws std::invalid_argument naming the key and the values it takes (every numeric
/// key is checked finite and in its documented range before anything is allocated).
void validate(const TrainConfig& c);

/// \brief The modules' view as ModuleView takes it: 0 full, K local.
inline int neighboursOf(const TrainConfig& c) {
  return c.module_view == "local" ? c.module_neighbours : 0;
}

/// \brief The bodies training episodes draw from: train_legs, or {legs}.
inline std::vector<int> trainingBodies(const TrainConfig& c) {
  return c.train_legs.empty() ? std::vector<int>{c.legs} : c.train_legs;
}

/// \brief Overrides fields from a YAML file; unknown keys and malformed values are errors
/// that name the key and the expected form.
void applyYamlFile(const std::string& path, TrainConfig* c);

/// \brief Same as applyYamlFile for YAML text (`what` names the source in errors).
void applyYamlString(const std::string& text, const std::string& what, TrainConfig* c);

/// \brief The resolved config as YAML (what <run>/config.yaml holds).
std::string toYaml(const TrainConfig& c);
/// \brief The keys whose values differ, each as "key (a vs b)".
std::vector<std::string> differingKeys(const TrainConfig& a, const TrainConfig& b);
/// \brief Every key with its default, values and meaning, as a Markdown table.
std::string configKeysMarkdown();
/// \brief The predictor part of a config.
predictor::PredictorConfig predictorConfig(const TrainConfig& c);

}  // namespace agsp::learner
