#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "agsp_learner/td3.h"

namespace agsp::learner {

/// \brief Everything a training run depends on; written resolved to <run>/config.yaml.
struct TrainConfig {
  // Run
  int legs = 4;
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
  double actor_preact_l2 = Td3Config().actor_preact_l2;  ///< see Td3Config
  double exploration_noise = 0.1;
  long warmup_steps = 10000;        ///< uniform random actions, no updates
  int updates_per_step = 1;
  long replay_capacity = 1000000;   ///< transitions (N per env step with A-CTDE)
  /// Module critics (baseline, agsp): "local" = Q(o_i, a_i) as in the thesis; "joint" = the
  /// critic also sees the other legs' actions of the step (centralized critic, decentralized
  /// actor). Ignored by the centralized method.
  std::string critic = "local";
  /// Every env step is also stored as its left-right mirror image (TokenMirror::state): the
  /// mirrored transition of every module in the replay buffer (the same reward: forward
  /// progress, costs and health are mirror-symmetric) and, with method agsp, the mirrored
  /// (window, dV) pair in the predictor's buffer. replay_capacity and predictor_buffer count the
  /// env's own steps: each buffer gets as much room again for the mirror images. In-process
  /// env only (agsp_train; the ROS learner's addStep refuses it).
  bool mirror = false;
  // Schedule
  long eval_interval = 10000;       ///< env steps between deterministic evaluations
  int eval_episodes = 5;
  long checkpoint_interval = 50000; ///< env steps between checkpoints (and at the end)
  double success_threshold = 1500.0;
  // Global state predictor (method agsp)
  std::string predictor = "agsp";        ///< agsp (transformer) | kalman (linear baseline, KalmanPredictor)
  std::string agsp_objective = "supervised";  ///< supervised | rl (the thesis's)
  std::string agsp_loss = "mse";              ///< supervised: mse | normalized (AgspConfig::loss)
  int agsp_seq_len = 5;
  bool agsp_foot_force = false;  ///< tokens also carry the legs' contact forces (PredictorFeed)
  /// tokens also carry their step's provisional action (PredictorFeed); set by
  /// agsp_refine_predictor --provisional-action, which widens a trained predictor to them
  bool agsp_provisional_action = false;
  /// passes of the provisional action (ProvisionalAction::compute): 1 is the action with the
  /// previous step's prediction; each further pass recomputes it with the prediction made from
  /// the window that holds the last pass's action (agsp_refine_predictor --provisional-passes)
  int agsp_provisional_passes = 1;
  int agsp_d_model = 32;
  int agsp_layers = 8;
  int agsp_heads = 8;
  int agsp_expansion = 4;
  double agsp_lr = 1e-3;
  int agsp_batch = 64;
  double agsp_ema = 0.0;  ///< predictor weight averaging (AgspConfig::ema; 0 = off)
  bool agsp_autograd = false;            ///< supervised: LibTorch autograd (reference) instead of the hand-written backward
  long predictor_interval = 5000;        ///< policy learning steps between predictor trainings
  int predictor_updates = 500;           ///< predictor updates per training
  long predictor_buffer = 200000;        ///< (window, dV) pairs kept for predictor training
  /// Transformer only: train the predictor in a second thread, overlapping the policy updates;
  /// the weights trained at one schedule point are used from the next (GlobalPredictor).
  bool predictor_async = false;
  double kalman_forgetting = 1.0;        ///< forgetting factor of the statistics (1: all data alike)
  double kalman_ridge = 1e-3;            ///< prior precision on standardized features, per sample
};

/// \brief Throws std::invalid_argument naming the field and the expected form.
void validate(const TrainConfig& c);

/// \brief Overrides fields from a YAML file; unknown keys and malformed values are errors
/// that name the key and the expected form.
void applyYamlFile(const std::string& path, TrainConfig* c);

/// \brief Same as applyYamlFile for YAML text (`what` names the source in errors).
void applyYamlString(const std::string& text, const std::string& what, TrainConfig* c);

/// \brief The resolved config as YAML (what <run>/config.yaml holds).
std::string toYaml(const TrainConfig& c);

}  // namespace agsp::learner
