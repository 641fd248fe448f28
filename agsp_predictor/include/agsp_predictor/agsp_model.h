#pragma once

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace agsp::predictor {

class RunningStats;

/// \brief AGSP settings (the thesis's architecture; width is ours to choose).
struct AgspConfig {
  int token_dim = 0;  ///< body + all joints + previous collective actions
  int seq_len = 5;
  int d_model = 64;  ///< model width (divisible by heads)
  int layers = 8;
  int heads = 8;
  int expansion = 4;   ///< feed-forward width = expansion * d_model
  double bound = 3.0;  ///< outputs are bounded to [-bound, bound] (normalized and raw)
  double lr = 1e-3;
  int batch = 256;
  std::string objective = "supervised";  ///< supervised | rl
  /// supervised only: mse (mean squared error on normalized targets) | normalized (the thesis's
  /// metric as the loss: sum of absolute component errors over the L1 norm of the true dV, in
  /// m/s, the norm floored at normalized_loss_floor so near-zero changes cannot dominate).
  std::string loss = "mse";
  double normalized_loss_floor = 0.05;  ///< m/s
  double rl_noise = 0.1;  ///< rl: Gaussian exploration on the (normalized) prediction
  /// Polyak averaging of the weights: 0 = off (predictions use the trained weights); in (0, 1)
  /// predictions and exports use w_avg <- d * w_avg + (1 - d) * w after every update, with
  /// d = min(ema, (1 + n) / (10 + n)) after n updates so the average forgets its start early.
  double ema = 0.0;
  std::uint64_t seed = 0;
  /// supervised only: true = LibTorch autograd for the gradients (the slower reference);
  /// false = the hand-written pass, equal to it to float rounding.
  bool autograd_update = false;
};

/// \brief Losses of one predictor update.
struct AgspLosses {
  double loss = 0.0;         ///< supervised: AgspConfig::loss; rl: actor loss (-Q)
  double critic_loss = 0.0;  ///< rl only
  double mean_reward = 0.0;  ///< rl only: mean of -normalized error of the explored predictions
};

/// \brief Tail averaging for AgspModel::fitUniform (stochastic weight averaging): with from > 0
/// the predicting weights after update `from` of the call and after every `every` updates from
/// there to the last one are summed, and their mean predicts (and is exported) at the end.
struct TailAverage {
  int from = 0;  ///< 0: off
  int every = 1000;
  /// \brief Snapshots a call of `updates` updates averages (0 when off).
  int snapshots(int updates) const {
    return from > 0 && every > 0 && from <= updates ? 1 + (updates - from) / every : 0;
  }
  /// \brief Throws std::invalid_argument unless off (from 0) or from in [1, updates] with
  /// every >= 1, for a call of `updates` updates.
  void check(int updates) const {
    if (from < 0 || (from > 0 && (every < 1 || from > updates)))
      throw std::invalid_argument(
          "a tail average (swa) needs from in [1, updates] and every >= 1 (from 0: off), got "
          "from " +
          std::to_string(from) + ", every " + std::to_string(every) + " for " +
          std::to_string(updates) + " updates");
  }
};

/// \brief The attention-based global state predictor: a transformer encoder over the last
/// seq_len step tokens that predicts the change of the torso's linear velocity over the next
/// step (dvx, dvy, dvz, world frame). LibTorch stays inside agsp_model.cpp.
///
/// Architecture: linear token embedding + learned positional embedding -> `layers` encoder
/// layers (`heads` heads, feed-forward expansion x d_model, ReLU, no dropout) -> linear head on
/// the last token -> bound * tanh. Inputs and targets are normalized with running statistics
/// that are frozen into the model by setNormalization() (and saved with it).
/// Objectives: `supervised` regresses the normalized true dV (MSE); `rl` treats the predictor
/// as a deterministic actor whose reward is the negative normalized error, with a learned
/// critic Q(window, prediction) (DDPG-style, one-step).
/// With AgspConfig::ema > 0 the model keeps an averaged copy of the weights next to the trained
/// ones: predict() and exportTo() use the average, update() trains the other copy.
class AgspModel {
 public:
  explicit AgspModel(const AgspConfig& config);
  ~AgspModel();
  AgspModel(const AgspModel&) = delete;
  AgspModel& operator=(const AgspModel&) = delete;

  const AgspConfig& config() const;
  /// \brief Freezes the current input/target statistics into the normalization.
  void setNormalization(const RunningStats& tokens, const RunningStats& targets);
  /// \brief windows: rows x seq_len x token_dim -> rows x 3 predicted dV [m/s], in [-bound, bound].
  ///
  /// rows == 1 (a control step) runs a plain C++ copy of the weights, refreshed after every
  /// change (update, normalization, load); it equals the LibTorch forward used for rows > 1 to
  /// float rounding (tested) at a fraction of its cost. Thread-safe.
  void predict(const float* windows, int rows, float* out) const;
  /// \brief One update on a batch (rows x seq_len x token_dim windows, rows x 3 true dV).
  AgspLosses update(const float* windows, const float* targets, int rows);
  /// \brief `updates` updates on batches of config().batch rows drawn uniformly (std::mt19937_64
  /// seeded with `seed`, with replacement) from `rows` given pairs (windows as in update(),
  /// rows x 3 targets); normalization unchanged. Returns the last update's losses.
  /// With `tail` on, the predicting weights end as the mean of its snapshots (the draws are those
  /// of the same call without it; under averaging, ema > 0, the mean replaces the averaged copy
  /// and training goes on from the trained one, without it the mean is the trained weights). Throws
  /// std::invalid_argument if rows < 1, updates < 0, or tail is on with every < 1 or from >
  /// updates.
  AgspLosses fitUniform(const float* windows, const float* targets, int rows, int updates,
                        std::uint64_t seed, const TailAverage& tail = {});
  std::int64_t updates() const;
  /// \brief Makes the weights that predict (and are exported) the element-wise mean of the
  /// predicting weights of `models` (a weight average, "model soup"; this model may be one of
  /// them) and copies their normalization. For fine-tunes of one predictor: every model must
  /// have this model's architecture and exactly the same normalization, or the mean is not one
  /// predictor's. Training state (the trained copy under averaging, optimizer, update count) is
  /// left as it was. Throws std::invalid_argument for an empty list or a model that differs.
  void averageOf(const std::vector<const AgspModel*>& models);

  /// \brief Appends `extra` inputs to every token (the new last token_dim values), normalized
  /// as the existing inputs like_first .. like_first + extra - 1 are (inputs of the same kind).
  /// Their embedding weights start at zero, so the predictions stay exactly what they were
  /// until training moves them. The trained and the averaged weights are widened alike; the
  /// optimizer restarts (fresh moments), the update count stays. Supervised objective only (the
  /// rl critic's input would change). Throws std::invalid_argument for extra < 1, inputs out of
  /// range or the rl objective.
  void appendTokenInputs(int like_first, int extra);

  /// \brief Full state (weights, normalization, optimizer moments) for checkpoints.
  void save(std::ostream& out) const;
  void load(std::istream& in);
  /// \brief Weights and normalization as a LibTorch archive (predictor.pt).
  void exportTo(const std::string& path) const;
  /// \brief Loads an archive written by exportTo (for evaluation and the predictor node).
  void importFrom(const std::string& path);
  /// \brief The same from the archive's bytes (`name` for messages): a caller that checked the
  /// bytes loads exactly those.
  void importFromBytes(const std::string& bytes, const std::string& name);

 private:
  // fitUniform's tail average (in agsp_model.cpp: fitUniform itself needs no LibTorch).
  void addWeightSnapshot();
  void predictWithSnapshotMean();
  void discardWeightSnapshots();  // what a call that threw left behind

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace agsp::predictor
