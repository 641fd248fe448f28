#pragma once

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace agsp::predictor {

class RunningStats;

/// \brief One intra-op thread for LibTorch in the calling thread and one OpenBLAS thread (if
/// OpenBLAS is loaded): fastest for these network sizes (docs/benchmarks.md), and a run's
/// numbers do not depend on OMP_NUM_THREADS / OPENBLAS_NUM_THREADS.
void useSingleThread();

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
  std::string objective = "supervised";  ///< supervised (MSE on normalized targets) | rl
  double rl_noise = 0.1;  ///< rl: Gaussian exploration on the (normalized) prediction
  /// Polyak averaging of the weights: 0 = off (predictions use the trained weights); in (0, 1)
  /// predictions and exports use w_avg <- d * w_avg + (1 - d) * w after every update, with
  /// d = min(ema, (1 + n) / (10 + n)) after n updates so the average forgets its start early.
  double ema = 0.0;
  std::uint64_t seed = 0;
};

/// \brief Losses of one predictor update.
struct AgspLosses {
  double loss = 0.0;         ///< supervised: MSE on normalized targets; rl: actor loss (-Q)
  double critic_loss = 0.0;  ///< rl only
  double mean_reward = 0.0;  ///< rl only: mean of -normalized error of the explored predictions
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
  /// Runs the suite's one inference forward: a plain C++ copy of the weights, refreshed after
  /// every change (update, normalization, load), row by row (a control step is one row). It
  /// equals the LibTorch module's forward (referencePredict) to float rounding (tested) at a
  /// fraction of its cost. Thread-safe.
  void predict(const float* windows, int rows, float* out) const;
  /// \brief The same through the LibTorch module (the network the rl objective differentiates):
  /// the test oracle of predict(), not used to predict.
  void referencePredict(const float* windows, int rows, float* out) const;
  /// \brief One update on a batch (rows x seq_len x token_dim windows, rows x 3 true dV).
  AgspLosses update(const float* windows, const float* targets, int rows);
  /// \brief `updates` updates on batches of config().batch rows drawn uniformly (std::mt19937_64
  /// seeded with `seed`, with replacement) from `rows` given pairs (windows as in update(),
  /// rows x 3 targets); normalization unchanged. Returns the last update's losses. Throws
  /// std::invalid_argument if rows < 1 or updates < 0.
  AgspLosses fitUniform(const float* windows, const float* targets, int rows, int updates,
                        std::uint64_t seed);
  std::int64_t updates() const;

  /// \brief Full state (weights, normalization, optimizer moments) for checkpoints.
  void save(std::ostream& out) const;
  void load(std::istream& in);
  /// \brief Weights and normalization as a LibTorch archive (predictor.pt).
  void exportTo(const std::string& path) const;
  /// \brief The same archive in memory (the caller writes it: a full disk is an error it
  /// reports, not an abort inside the torch writer).
  std::string exportToBytes() const;
  /// \brief Loads an archive written by exportTo (for evaluation and the predictor node).
  void importFrom(const std::string& path);
  /// \brief The same from the archive's bytes (`name` for messages): a caller that checked the
  /// bytes loads exactly those.
  void importFromBytes(const std::string& bytes, const std::string& name);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace agsp::predictor
