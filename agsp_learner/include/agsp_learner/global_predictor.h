#pragma once

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "agsp_learner/train_config.h"
#include "agsp_predictor/agsp_model.h"  // TailAverage (no LibTorch in it)

namespace agsp::learner {

/// \brief The run's dV predictor (method agsp): the AGSP transformer or the Kalman
/// (linear) baseline, fed with (window, true dV) pairs and trained on the thesis's schedule.
///
/// Until its first training (after predictor_interval policy learning steps) it is not ready
/// and predicts zeros, so modules see zeros early in training. The transformer then gets
/// predictor_updates updates every predictor_interval learning steps, with input and target
/// statistics refreshed before each training (a learning step is one env step after the
/// warm-up, whatever updates_per_step); the Kalman baseline adds every pair to its
/// statistics and re-solves its weights on the same schedule.
///
/// With predictor_async (transformer only) each schedule point hands the weights trained since
/// the previous point to the predicting model and starts the next training in a second thread,
/// on a copy of the pairs and statistics taken at that point (so it overlaps the policy updates
/// on a second core and the run stays deterministic; the pair buffer's memory doubles). The
/// predictions therefore lag by one interval: ready from the second point, and the weights
/// trained at point k predict from point k + 1 on. save() waits for the training in flight and
/// stores its result, which a resumed run hands over at the next point.
class PredictorFeed;

class GlobalPredictor {
 public:
  GlobalPredictor(const TrainConfig& config, int token_dim);
  ~GlobalPredictor();

  bool ready() const { return ready_; }
  const std::string& kind() const { return kind_; }
  /// \brief The run's configuration (agsp_seq_len, agsp_foot_force and agsp_provisional_action
  /// define its tokens).
  const TrainConfig& config() const { return config_; }
  /// \brief dV for the window ending at the current step; zeros while not ready.
  void predict(const float* window, float* dv) const;
  /// \brief The world-frame dV for the feed's current window (predicts in the heading frame
  /// and rotates by the current yaw).
  /// Throws std::invalid_argument if the feed's tokens are not this predictor's (see accepts()).
  void predictWorld(const PredictorFeed& feed, float* dv) const;
  /// \brief True if the feed builds the windows this predictor was made for.
  bool accepts(const PredictorFeed& feed) const;
  /// \brief Each new token once (running input statistics).
  void observeToken(const float* token);
  /// \brief A finished training pair.
  void addPair(const float* window, const float* target);
  /// \brief Counts one policy learning step; trains (or, async, hands over and starts a training)
  /// when the schedule says so. Returns true then.
  bool learningStep();
  /// \brief Further supervised training of a ready transformer on `rows` given pairs (windows
  /// of this predictor's tokens, heading-frame targets): `updates` updates of agsp_batch pairs
  /// drawn uniformly (seeded), normalization unchanged (agsp_refine_predictor). Returns the last
  /// update's loss. With `tail` on, the weights after its snapshots are averaged and predict at
  /// the end (predictor::TailAverage). Throws std::invalid_argument for the Kalman baseline, a
  /// predictor not ready or a bad tail average.
  double refine(const float* windows, const float* targets, int rows, int updates,
                std::uint64_t seed, const predictor::TailAverage& tail = {});
  /// \brief Widens a ready transformer to tokens with the provisional action
  /// (agsp_provisional_action, PredictorFeed): `action_dim` (2N) more inputs per token,
  /// normalized as the previous-action inputs, with zero embedding weights, so it predicts
  /// exactly as before until refine() trains it; config().agsp_provisional_action is true
  /// afterwards (agsp_refine_predictor --provisional-action). Throws std::invalid_argument for
  /// the Kalman baseline, a predictor not ready, an asynchronous one, one that already has the
  /// provisional action, or the rl objective.
  void widenToProvisionalAction(int action_dim);
  /// \brief Predicts with the weight average of `members` from now on (fine-tunes of one
  /// transformer on the same normalization, e.g. refinements of one run: see
  /// predictor::AgspModel::averageOf); ready if all of them are. Throws std::invalid_argument
  /// for the Kalman baseline, an empty list, or members of another kind or architecture.
  void averageOf(const std::vector<const GlobalPredictor*>& members);
  /// \brief Predicts with the mean of the predictions of `members` from now on (an output
  /// ensemble, e.g. refinements of one run on the same pairs with other batch draws: unlike a
  /// weight average it needs no shared basin). Copies their predicting weights and
  /// normalizations; ready if all of them are. An ensemble only predicts: refine(), training,
  /// widening, averaging and save() refuse it; exportTo() writes one file per member.
  /// Throws std::invalid_argument for the Kalman baseline, fewer than two members, members of
  /// another kind or token size, ensembles among them, or an asynchronous predictor.
  void ensembleOf(const std::vector<const GlobalPredictor*>& members);
  /// \brief Transformers whose predictions are averaged: 1 unless ensembleOf made an ensemble.
  int ensembleSize() const;
  /// \brief Copies the newest `max_pairs` (or all, if fewer) training pairs of the transformer's
  /// pair buffer, oldest first: windows (rows x window size) and heading-frame targets (rows x 3),
  /// as the training draws them. Returns the rows copied. Throws std::invalid_argument for the
  /// Kalman baseline (it keeps statistics, not pairs) or max_pairs < 1.
  std::int64_t newestPairs(std::int64_t max_pairs, std::vector<float>* windows,
                           std::vector<float>* targets) const;
  /// \brief True if the predictor trains in a second thread (predictor_async, transformer).
  bool asynchronous() const;
  /// \brief Updates behind the weights that predict (async: not the training in flight).
  std::int64_t updates() const;
  double lastLoss() const { return last_loss_; }

  void save(std::ostream& out) const;
  void load(std::istream& in);
  /// \brief Writes the predictor next to the policy (predictor.pt or kalman.bin) and returns
  /// the JSON object the policy sidecar stores under "predictor".
  std::string exportTo(const std::string& dir) const;
  /// \brief The file name exportTo writes in its directory (predictor.pt or kalman.bin).
  std::string exportFile() const;
  /// \brief The path of a run's exported predictor (policy.json's predictor.file inside
  /// run_dir). Throws std::runtime_error if policy.json is unreadable or names no file, or a
  /// file that is not a plain name inside the run (a path such as "../x").
  static std::string fileInRun(const std::string& run_dir);
  /// \brief Loads an exported predictor described by a run's policy.json (for evaluation).
  static std::unique_ptr<GlobalPredictor> fromRun(const std::string& run_dir, const TrainConfig& run_config,
                                                  int token_dim);

 private:
  struct Impl;
  TrainConfig config_;
  std::string kind_;
  bool ready_ = false;
  std::int64_t learning_steps_ = 0;
  double last_loss_ = 0.0;
  std::unique_ptr<Impl> impl_;
};

/// \brief The prediction between two passes of the provisional action
/// (ProvisionalAction::Predict, agsp_provisional_passes): puts the pass's N x 2 leg actions into
/// the feed's newest token (if its tokens have provisional slots; a predictor without them
/// predicts regardless) and writes `predictor`'s world-frame dV for that window. Both must
/// outlive the returned function.
std::function<void(const float* leg_actions, double* dv_world)> predictThrough(
    PredictorFeed& feed, const GlobalPredictor& predictor);

}  // namespace agsp::learner
