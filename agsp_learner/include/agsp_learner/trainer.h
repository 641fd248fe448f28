#pragma once

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "agsp_learner/train_config.h"
#include "agsp_sim/ant_env.h"

namespace agsp::learner {

class Td3;
class ReplayBuffer;
struct EpisodeStats;

}  // namespace agsp::learner
namespace agsp::predictor {
class DvPredictor;
}  // namespace agsp::predictor
namespace agsp::sim {
struct AntState;
struct StepResult;
}  // namespace agsp::sim
namespace agsp::learner {

/// \brief In-process TD3 training (A-CTDE modules or centralized) of the N-leg ant, no ROS.
///
/// Writes into the run directory: config.yaml (resolved), metrics.csv (one row per episode),
/// eval.csv (one row per evaluation), policy.pt + policy.json (exported actor, refreshed at
/// every evaluation and at the end), best/ (the same files and config.yaml for the policy of
/// the best evaluation so far) and checkpoint.bin (the whole learning state: networks,
/// Adam moments, replay buffer, RNGs and the simulation mid-episode), replaced atomically
/// (write to a temporary file, fsync, rename), so a kill at any moment leaves the last good
/// one and a resumed run reproduces the uninterrupted run exactly.
class Trainer {
 public:
  /// \brief Prepares the run directory. With resume, loads the checkpoint (if one exists) and
  /// requires the config to equal the saved one except `steps` (the error names the keys that
  /// differ). Throws std::runtime_error on a directory that already holds a run when not
  /// resuming, on resume over a run that has no checkpoint but was exported past its first
  /// checkpoint interval (it would be overwritten), or a corrupt checkpoint.
  Trainer(const TrainConfig& config, const std::string& run_dir, bool resume, std::ostream* log);
  ~Trainer();

  /// \brief Trains until config.steps env steps; returns normally when done.
  void run();
  /// \brief Stops after this many further env steps (tests: simulate a kill after a checkpoint).
  void stopAfter(long env_steps) { stop_after_ = env_steps; }

  /// \brief Learns from one step simulated elsewhere (the ROS learner node) instead of run().
  ///
  /// `state` is where `env_action` (2N normalized env actions) was taken, `dv` / `next_dv` the
  /// world-frame predictions the modules saw at state / next (null: zeros), `r` the step's
  /// reward and flags. Each env_id (one per sim) has its own episode and token window; a
  /// transition that does not continue its env's last one (state.step differs) starts a new
  /// episode in the accounting. Storage, TD3 updates, the predictor schedule, metrics.csv,
  /// evaluations, exports and checkpoints follow exactly the in-process loop. Resuming keeps
  /// the learning state; the sims' current episodes are counted afresh. Throws once finished().
  void addStep(int env_id, const sim::AntState& state, const double* dv, const double* env_action,
               const sim::AntState& next, const double* next_dv, const sim::StepResult& r);
  /// \brief True once config().steps env steps have been learned from.
  bool finished() const;
  /// \brief Writes policy.pt + policy.json (+ predictor) now (atomically, file by file).
  void exportNow();
  /// \brief Writes checkpoint.bin now (atomically).
  void checkpointNow();
  /// \brief A position in the caller's input (e.g. messages read from a bag, rejected ones
  /// included) that checkpoints store, so a resumed caller knows where to continue.
  void setInputCursor(std::int64_t position);
  /// \brief The last setInputCursor() value (also from the checkpoint); envSteps() if never set.
  std::int64_t inputCursor() const;

  long episodes() const;
  double lastReturn() const;      ///< NaN before the first finished episode
  double lastEvalReturn() const;  ///< NaN before the first evaluation
  double lastCriticLoss() const;  ///< NaN before the first update
  /// Moving average of the critic loss (weight 0.01 per update); NaN before the first update.
  double criticLossAverage() const;
  double lastActorLoss() const;  ///< NaN before the first actor update
  std::int64_t updates() const;  ///< TD3 critic updates so far

  long envSteps() const;
  const Td3& td3() const;
  /// \brief The pooled transitions (rows() per env step).
  const ReplayBuffer& replay() const;
  /// \brief The dV predictor of an agsp run, null otherwise.
  const predictor::DvPredictor* predictor() const;
  const TrainConfig& config() const { return config_; }

 private:
  struct State;
  /// File sizes a checkpoint records (its CSVs' lengths when it was written).
  struct CheckpointSizes {
    std::uint64_t metrics = 0, eval = 0, prediction = 0;
  };
  /// Reads checkpoint `path` into `s` (written with `config`, `steps` aside); touches no file.
  static CheckpointSizes readState(const std::string& path, const TrainConfig& config, State& s);
  void checkpoint();
  void finishStep(const sim::AntState& next, const sim::StepResult& r, EpisodeStats& ep,
                  std::ostream& metrics);
  void refuseResumeOverRun() const;
  void requireFiniteWeights(const char* what) const;
  void loadCheckpoint(const std::string& path);
  void evaluateAndExport();
  void exportPolicy(const std::string& dir);

  TrainConfig config_;
  std::string dir_;
  std::ostream* log_;
  long stop_after_ = -1;
  struct RunLock {  // flock on <run_dir>/.lock while this trainer owns the run
    int fd = -1;
    ~RunLock();
  } lock_;
  std::unique_ptr<State> s_;
};

using predictor::isFileNameInRun;

/// \brief Reads <run_dir>/config.yaml (the resolved config of a run).
TrainConfig loadRunConfig(const std::string& run_dir);

/// \brief The environment a run trains and is evaluated in: legs, max_episode_steps,
/// ctrl_cost_mode of its config.
sim::AntEnvConfig envConfig(const TrainConfig& c);

/// \brief What an evaluation of an exported policy runs in.
struct EvalSetup {
  sim::AntEnvConfig env;
  double success_threshold = 1500.0;
  /// The run directory (`run` itself, or the directory of the policy.json it names).
  std::string dir;
  /// The run's config.yaml, parsed once (empty when the run has none).
  std::optional<TrainConfig> config;
};
/// \brief The run's own environment and success threshold when `run` (a run directory, or the
/// policy.json in one) has a config.yaml; else the defaults. `legs` > 0 overrides the legs.
EvalSetup evalSetup(const std::string& run, int legs);

/// \brief The exported predictor of an agsp run (policy.json in `run_dir`), checked against the
/// run's config: kind, token size (legs) and architecture must be the config's, or
/// std::runtime_error names the key that differs.
std::unique_ptr<predictor::DvPredictor> loadRunPredictor(const std::string& run_dir,
                                                         const TrainConfig& run_config);

}  // namespace agsp::learner
