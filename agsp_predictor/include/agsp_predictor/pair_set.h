#pragma once

#include <string>
#include <vector>

namespace agsp::predictor {

/// \brief Causal (window, dV) pairs recorded from rollouts (agsp_rollouts), one per env step:
/// the data agsp_predictor_study trains and scores predictors on.
struct PairSet {
  int legs = 0;
  int seq_len = 0;
  int token_dim = 0;
  std::vector<float> windows;      ///< rows x (seq_len x token_dim)
  std::vector<float> targets;      ///< rows x 3, in the heading frame of the window's last step
  std::vector<float> world;        ///< the same dV in the world frame
  std::vector<float> yaw_cs;       ///< rows x 2: cos, sin of the step's yaw (heading -> world)
  std::vector<float> run_pred;     ///< rows x 3 (or empty): the run predictor's world-frame dV
  std::vector<int> episode_start;  ///< row of each episode's first pair
  long env_steps = 0;              ///< steps simulated (a diverged step makes no pair)

  int rows() const { return static_cast<int>(targets.size() / 3); }
  int windowSize() const { return seq_len * token_dim; }
  /// \brief Heading-frame dV of row i -> world frame (in place allowed).
  void toWorld(int row, const float* heading, float* world_out) const;
  /// \brief Throws std::runtime_error naming the field if the arrays do not fit together.
  void check(const std::string& what) const;
};

/// \brief Writes a pair set atomically (temporary file, rename) with a trailing checksum.
/// Throws std::runtime_error naming the file (e.g. disk full); a failed write leaves no file.
void savePairSet(const PairSet& set, const std::string& path);

/// \brief Reads a file written by savePairSet. Throws std::runtime_error naming the file for a
/// missing, truncated, damaged (checksum) or inconsistent one, before allocating more than the
/// file holds.
PairSet loadPairSet(const std::string& path);

}  // namespace agsp::predictor
