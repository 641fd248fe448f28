#pragma once

#include <iosfwd>
#include <memory>
#include <string>

#include "agsp_learner/train_config.h"

namespace agsp::learner {

class Td3;
class GlobalPredictor;

/// \brief In-process TD3 training (A-CTDE modules or centralized) of the N-leg ant, no ROS.
///
/// Writes into the run directory: config.yaml (resolved), metrics.csv (one row per episode),
/// eval.csv (one row per evaluation), policy.pt + policy.json (exported actor, refreshed at
/// every evaluation and at the end) and checkpoint.bin (the whole learning state: networks,
/// Adam moments, replay buffer, RNGs and the simulation mid-episode), replaced atomically
/// (write to a temporary file, fsync, rename), so a kill at any moment leaves the last good
/// one and a resumed run reproduces the uninterrupted run exactly.
class Trainer {
 public:
  /// \brief Prepares the run directory. With resume, loads the checkpoint (if one exists) and
  /// requires the config to equal the saved one except `steps`. Throws std::runtime_error on a
  /// directory that already holds a run when not resuming, or a corrupt checkpoint.
  Trainer(const TrainConfig& config, const std::string& run_dir, bool resume, std::ostream* log);
  ~Trainer();

  /// \brief Trains until config.steps env steps; returns normally when done.
  void run();
  /// \brief Stops after this many further env steps (tests: simulate a kill after a checkpoint).
  void stopAfter(long env_steps) { stop_after_ = env_steps; }

  long envSteps() const;
  const Td3& td3() const;
  /// \brief The dV predictor of an agsp run, null otherwise.
  const GlobalPredictor* predictor() const;
  const TrainConfig& config() const { return config_; }

 private:
  struct State;
  void checkpoint();
  void loadCheckpoint(const std::string& path);
  void evaluateAndExport();
  void exportPolicy();

  TrainConfig config_;
  std::string dir_;
  std::ostream* log_;
  long stop_after_ = -1;
  std::unique_ptr<State> s_;
};

/// \brief Reads <run_dir>/config.yaml (the resolved config of a run).
TrainConfig loadRunConfig(const std::string& run_dir);

}  // namespace agsp::learner
