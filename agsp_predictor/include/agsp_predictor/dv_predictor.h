#pragma once

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>

namespace agsp::predictor {

class TokenFeed;

/// \brief What a dV predictor is and how it trains (the `agsp_*`, `predictor*` and `kalman_*`
/// keys of a training config; see agsp_train --config-keys).
struct PredictorConfig {
  std::string kind = "agsp";  ///< agsp (transformer) | kalman (linear baseline) | zero | last
  int seq_len = 5;            ///< steps per window
  // Transformer (kind agsp): the thesis's architecture, our width.
  int d_model = 32;
  int layers = 8;
  int heads = 8;
  int expansion = 4;
  double lr = 1e-3;
  int batch = 64;
  double ema = 0.0;                      ///< Polyak averaging of the weights (0 = off)
  std::string objective = "supervised";  ///< supervised | rl (the thesis's)
  // The schedule (agsp and kalman): every `interval` learning steps, `updates` updates.
  long interval = 5000;
  int updates = 500;
  long buffer = 200000;  ///< (window, dV) pairs kept for training (agsp)
  bool async = false;    ///< agsp: train in a second thread, weights used from the next point
  // Kalman baseline.
  double kalman_forgetting = 1.0;
  double kalman_ridge = 1e-3;
  std::uint64_t seed = 0;
  /// The tokens it reads (TokenFeed): body (the whole body, 11 + 6N values, tied to the leg
  /// count) | pooled (the body and the legs pooled by mount direction: 29 values on any body).
  std::string tokens = "body";
};

/// \brief Throws std::invalid_argument naming the field and the expected form.
void validate(const PredictorConfig& c);

/// \brief A predictor of dV, the change of the torso's linear velocity over the next control
/// step, from the causal window of TokenFeed tokens (heading frame of the window's last step).
///
/// Behind it: the AGSP transformer, the Kalman (ridge/RLS) baseline and the naive "zero" and
/// "last" predictors. The trainer feeds every new token (observeToken), every finished pair
/// (addPair) and every policy learning step (learningStep, which trains on the thesis's
/// schedule); the evaluator and the predictor nodelet only predict. Until its first training a
/// learned predictor is not ready and predicts zeros.
class DvPredictor {
 public:
  virtual ~DvPredictor() = default;
  /// \brief agsp | kalman | zero | last.
  virtual const std::string& kind() const = 0;
  virtual bool ready() const = 0;
  /// \brief Token size and window size (tokens x token size) it reads.
  virtual int tokenDim() const = 0;
  virtual int windowSize() const = 0;
  /// \brief The token layout it reads: body | pooled (PredictorConfig::tokens).
  virtual const std::string& tokens() const = 0;
  /// \brief Heading-frame dV for `window`; zeros while not ready. Throws std::runtime_error if
  /// the result is not finite (diverged weights: never feed NaN to the modules).
  virtual void predict(const float* window, float* dv) const = 0;
  /// \brief Each new token once (running input statistics).
  virtual void observeToken(const float* token) = 0;
  /// \brief A finished training pair (window, heading-frame dV).
  virtual void addPair(const float* window, const float* target) = 0;
  /// \brief Counts one policy learning step; trains (or, async, hands over and starts a
  /// training) when the schedule says so, and returns true then.
  virtual bool learningStep() = 0;
  /// \brief True if it trains in a second thread.
  virtual bool asynchronous() const { return false; }
  /// \brief Updates behind the weights that predict.
  virtual std::int64_t updates() const { return 0; }
  virtual double lastLoss() const { return 0.0; }
  /// \brief Exact state for checkpoints.
  virtual void save(std::ostream& out) const = 0;
  virtual void load(std::istream& in) = 0;
  /// \brief The file exportTo writes in its directory (predictor.pt, kalman.bin; empty: none).
  virtual std::string exportFile() const = 0;
  /// \brief Writes the predictor into `dir` and returns the JSON object a policy.json stores
  /// under "predictor" (kind, file, its checksum, architecture, token size).
  virtual std::string exportTo(const std::string& dir) const = 0;
};

/// \brief A new predictor of `c.kind` for tokens of `token_dim` values. Throws
/// std::invalid_argument for a bad config.
std::unique_ptr<DvPredictor> makePredictor(const PredictorConfig& c, int token_dim);

/// \brief True if the feed builds the windows the predictor reads.
bool accepts(const DvPredictor& p, const TokenFeed& feed);

/// \brief The world-frame dV for the feed's current window (the predictor works in the heading
/// frame; the feed rotates by the current yaw). Throws std::invalid_argument if the feed's
/// windows are not the predictor's.
void predictWorld(const DvPredictor& p, const TokenFeed& feed, float* dv_world);

/// \brief An exported predictor and what its policy.json says of it.
struct ExportedPredictor {
  std::unique_ptr<DvPredictor> predictor;  ///< predicts only (no pair buffer, no training)
  PredictorConfig config;                  ///< architecture and kind as exported
  int token_dim = 0;
};

/// \brief Loads the predictor a run's policy.json (in `run_dir`) describes, checking its file's
/// checksum; a file without one loads with a warning on stderr. Throws std::runtime_error
/// naming the file and the field for a missing, malformed or mismatched export.
ExportedPredictor loadExportedPredictor(const std::string& run_dir);

/// \brief The path of a run's exported predictor (policy.json's predictor.file in run_dir).
std::string exportedPredictorPath(const std::string& run_dir);

/// \brief Whether `name` (from a policy.json) is a plain file name: not empty, not "." or "..",
/// no '/' (so a hand-edited policy.json cannot point outside the run directory).
bool isFileNameInRun(const std::string& name);

}  // namespace agsp::predictor
