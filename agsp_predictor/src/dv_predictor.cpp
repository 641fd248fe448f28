#include "agsp_predictor/dv_predictor.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iostream>
#include <istream>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "agsp_leg_controller/file_checksum.h"
#include "agsp_msgs/atomic_file.h"
#include "agsp_predictor/agsp_model.h"
#include "agsp_predictor/kalman_predictor.h"
#include "agsp_predictor/sequence.h"
#include "agsp_predictor/token_feed.h"
#include "agsp_msgs/binary_io.h"

namespace agsp::predictor {

void validate(const PredictorConfig& c) {
  const auto fail = [](const std::string& key, const std::string& form, const std::string& got) {
    throw std::invalid_argument("predictor config: " + key + " must be " + form + ", got " + got);
  };
  if (c.kind != "agsp" && c.kind != "kalman" && c.kind != "zero" && c.kind != "last")
    fail("predictor", "agsp|kalman|zero|last", "'" + c.kind + "'");
  if (c.seq_len < 1 || c.seq_len > 64)
    fail("agsp_seq_len", "in [1, 64]", std::to_string(c.seq_len));
  if (c.tokens != "body" && c.tokens != "pooled")
    fail("agsp_tokens", "body|pooled", "'" + c.tokens + "'");
  if (c.objective != "supervised" && c.objective != "rl")
    fail("agsp_objective", "supervised|rl", "'" + c.objective + "'");
  if (c.interval < 1) fail("predictor_interval", ">= 1", std::to_string(c.interval));
  if (c.updates < 0) fail("predictor_updates", ">= 0", std::to_string(c.updates));
  if (c.buffer < 1) fail("predictor_buffer", ">= 1", std::to_string(c.buffer));
  if (!(c.kalman_forgetting > 0.0 && c.kalman_forgetting <= 1.0))
    fail("kalman_forgetting", "in (0, 1]", std::to_string(c.kalman_forgetting));
  if (!(c.kalman_ridge > 0.0 && std::isfinite(c.kalman_ridge)))
    fail("kalman_ridge", "a finite number > 0", std::to_string(c.kalman_ridge));
  if (c.async && c.kind != "agsp")
    fail("predictor_async", "false unless predictor is agsp", "true");
}

bool isFileNameInRun(const std::string& name) {
  return !name.empty() && name != "." && name != ".." && name.find('/') == std::string::npos;
}

namespace {

constexpr float kZeros[3] = {0.0f, 0.0f, 0.0f};

// Inputs are validated before they reach a window, so only diverged weights get here: stop
// rather than write NaN into every module's observation (and the replay buffer).
void checkFinite(const float* dv, const std::string& kind) {
  if (!std::isfinite(dv[0]) || !std::isfinite(dv[1]) || !std::isfinite(dv[2]))
    throw std::runtime_error("predictor (" + kind +
                             ") produced a non-finite dV: its weights diverged");
}

// The schedule, the running statistics and the checkpoint header that the learned predictors
// share (the checkpoint layout: ready, learning steps, last loss, sampler state, statistics).
class Scheduled : public DvPredictor {
 public:
  Scheduled(const PredictorConfig& c, int token_dim)
      : cfg_(c),
        token_dim_(token_dim),
        window_(token_dim * c.seq_len),
        tokens_(token_dim),
        targets_(3),
        sample_state_(c.seed * 7919ULL + 1) {}

  const std::string& kind() const override { return cfg_.kind; }
  bool ready() const override { return ready_; }
  int tokenDim() const override { return token_dim_; }
  int windowSize() const override { return window_; }
  const std::string& tokens() const override { return cfg_.tokens; }
  double lastLoss() const override { return last_loss_; }
  void observeToken(const float* token) override { tokens_.add(token); }

  void setReady(bool ready) { ready_ = ready; }
  /// The predicting state from an export's file bytes (`name` for messages).
  virtual void loadWeights(const std::string& bytes, const std::string& name) = 0;

 protected:
  bool schedulePoint() { return ++learning_steps_ % cfg_.interval == 0; }
  void saveHeader(std::ostream& out) const {
    const std::uint8_t ready = ready_ ? 1 : 0;
    binary::put(out, ready);
    binary::put(out, learning_steps_);
    binary::put(out, last_loss_);
    binary::put(out, sample_state_);
    tokens_.save(out);
    targets_.save(out);
  }
  void loadHeader(std::istream& in) {
    std::uint8_t ready = 0;
    binary::get(in, ready);
    binary::get(in, learning_steps_);
    binary::get(in, last_loss_);
    binary::get(in, sample_state_);
    if (!in) throw std::runtime_error("predictor state is truncated");
    ready_ = ready != 0;
    tokens_.load(in);
    targets_.load(in);
  }
  // The JSON fields every export has, after kind and file.
  std::string exportFields(const std::string& dir, const std::string& file) const {
    std::ostringstream j;
    j << "{\"kind\": \"" << cfg_.kind << "\", \"file\": \"" << file << "\", \"file_fnv1a\": \""
      << leg_controller::checksumHex(leg_controller::fileChecksum(dir + "/" + file))
      << "\", \"ready\": " << (ready_ ? "true" : "false") << ", \"token_dim\": " << token_dim_
      << ", \"seq_len\": " << cfg_.seq_len;
    if (cfg_.tokens != "body") j << ", \"tokens\": \"" << cfg_.tokens << "\"";  // absent: body
    return j.str();
  }
  static std::string exportTail() {
    return ", \"token\": \"whole-body observation (11 + 4N) in the torso heading frame + previous "
           "module actions (2N)\", \"output\": \"dV of the torso linear velocity over the next "
           "step in the heading frame of the last token, m/s, in [-3, 3]; rotate by that step "
           "yaw for the world frame\"}";
  }

  PredictorConfig cfg_;
  int token_dim_, window_;
  bool ready_ = false;
  std::int64_t learning_steps_ = 0;
  double last_loss_ = 0.0;
  RunningStats tokens_, targets_;
  std::uint64_t sample_state_;
};

AgspConfig agspConfig(const PredictorConfig& c, int token_dim) {
  AgspConfig a;
  a.token_dim = token_dim;
  a.seq_len = c.seq_len;
  a.d_model = c.d_model;
  a.layers = c.layers;
  a.heads = c.heads;
  a.expansion = c.expansion;
  a.lr = c.lr;
  a.batch = c.batch;
  a.ema = c.ema;
  a.objective = c.objective;
  a.seed = c.seed;
  return a;
}

/// The AGSP transformer on the thesis's schedule, synchronous or asynchronous.
///
/// With async each schedule point hands the weights trained since the previous point to the
/// predicting model and starts the next training in a second thread, on a copy of the pairs
/// and statistics taken at that point (so it overlaps the policy updates on a second core and
/// the run stays deterministic; the pair buffer's memory doubles). The predictions therefore
/// lag by one interval: ready from the second point. save() waits for the training in flight
/// and stores its result, which a resumed run hands over at the next point.
class TransformerPredictor final : public Scheduled {
 public:
  TransformerPredictor(const PredictorConfig& c, int token_dim)
      : Scheduled(c, token_dim),
        model_(std::make_unique<AgspModel>(agspConfig(c, token_dim))),
        pairs_(c.buffer, c.seq_len, token_dim),
        batch_windows_(static_cast<std::size_t>(c.batch) * window_),
        batch_targets_(static_cast<std::size_t>(c.batch) * 3) {
    if (c.async) {
      trainer_ = std::make_unique<AgspModel>(agspConfig(c, token_dim));  // same initial weights
      snapshot_ = std::make_unique<SequenceBuffer>(c.buffer, c.seq_len, token_dim);
    }
  }
  ~TransformerPredictor() override {
    if (job_.joinable()) job_.join();
  }

  void predict(const float* window, float* dv) const override {
    if (!ready_) {
      std::copy_n(kZeros, 3, dv);
      return;
    }
    model_->predict(window, 1, dv);
    checkFinite(dv, cfg_.kind);
  }
  void addPair(const float* window, const float* target) override {
    targets_.add(target);
    pairs_.add(window, target);
  }
  bool learningStep() override {
    if (!schedulePoint()) return false;
    if (trainer_) {
      // Asynchronous: hand over what the previous point's training produced, start the next.
      finishJob();
      if (pending_) {
        publish();
        last_loss_ = job_loss_;
        ready_ = true;
      }
      if (pairs_.size() > 0) {
        trainer_->setNormalization(tokens_, targets_);
        startJob(cfg_.updates, cfg_.batch);
      }
      return true;
    }
    if (pairs_.size() > 0) {
      model_->setNormalization(tokens_, targets_);
      if (cfg_.updates > 0) last_loss_ = train(*model_, pairs_, cfg_.updates, cfg_.batch);
    }
    ready_ = true;
    return true;
  }
  bool asynchronous() const override { return trainer_ != nullptr; }
  std::int64_t updates() const override { return model_->updates(); }

  void save(std::ostream& out) const override {
    finishJob();  // the trainer's state is only read between trainings
    saveHeader(out);
    pairs_.save(out);
    model_->save(out);
    if (trainer_) {
      const std::uint8_t pending = pending_ ? 1 : 0;
      binary::put(out, pending);
      binary::put(out, job_loss_);
      trainer_->save(out);
    }
  }
  void load(std::istream& in) override {
    finishJob();
    loadHeader(in);
    pairs_.load(in);
    model_->load(in);
    if (trainer_) {
      std::uint8_t pending = 0;
      binary::get(in, pending);
      binary::get(in, job_loss_);
      if (!in) throw std::runtime_error("predictor state is truncated (asynchronous trainer)");
      pending_ = pending != 0;
      trainer_->load(in);
    }
  }
  std::string exportFile() const override { return "predictor.pt"; }
  std::string exportTo(const std::string& dir) const override {
    agsp::files::writeFileAtomically(dir + "/predictor.pt", model_->exportToBytes());
    std::ostringstream j;
    j << exportFields(dir, "predictor.pt") << ", \"d_model\": " << cfg_.d_model
      << ", \"layers\": " << cfg_.layers << ", \"heads\": " << cfg_.heads
      << ", \"expansion\": " << cfg_.expansion << ", \"objective\": \"" << cfg_.objective
      << "\", \"updates\": " << updates() << exportTail();
    return j.str();
  }
  void loadWeights(const std::string& bytes, const std::string& name) override {
    model_->importFromBytes(bytes, name);
  }

 private:
  // Waits for the training in flight (if any); rethrows what it threw.
  void finishJob() const {
    if (job_.joinable()) job_.join();
    if (job_error_) {
      const std::exception_ptr e = job_error_;
      job_error_ = nullptr;
      pending_ = false;  // the failed job's weights are never handed to the predicting model
      std::rethrow_exception(e);
    }
  }
  // Hands the trainer's weights (and normalization) to the predicting model.
  void publish() {
    std::stringstream state;
    trainer_->save(state);
    model_->load(state);
    pending_ = false;
  }
  // `updates` updates of `net` on batches drawn from `from`; returns the last update's loss.
  double train(AgspModel& net, const SequenceBuffer& from, int updates, int batch) {
    double loss = 0.0;
    for (int u = 0; u < updates; ++u) {
      from.sample(batch, &sample_state_, batch_windows_.data(), batch_targets_.data());
      loss = net.update(batch_windows_.data(), batch_targets_.data(), batch).loss;
    }
    return loss;
  }
  // Everything the thread reads is fixed here, so the run stays deterministic.
  void startJob(int updates, int batch) {
    *snapshot_ = pairs_;
    job_ = std::thread([this, updates, batch] {
      try {
        useSingleThread();  // the intra-op setting is per thread
        if (updates > 0) job_loss_ = train(*trainer_, *snapshot_, updates, batch);
      } catch (...) {
        job_error_ = std::current_exception();
      }
    });
    pending_ = true;
  }

  std::unique_ptr<AgspModel> model_;
  SequenceBuffer pairs_;
  std::vector<float> batch_windows_, batch_targets_;
  std::unique_ptr<AgspModel> trainer_;  // async: trains on *snapshot_ while model_ predicts
  std::unique_ptr<SequenceBuffer> snapshot_;
  mutable std::thread job_;
  mutable std::exception_ptr job_error_;
  mutable bool pending_ = false;  // the trainer holds weights not yet handed to model_
  double job_loss_ = 0.0;
};

/// The Kalman (ridge/RLS) baseline: adds every pair to its statistics and re-solves its
/// weights on the transformer's schedule.
class KalmanDvPredictor final : public Scheduled {
 public:
  KalmanDvPredictor(const PredictorConfig& c, int token_dim)
      : Scheduled(c, token_dim), kalman_(window_, c.kalman_forgetting, c.kalman_ridge) {}

  void predict(const float* window, float* dv) const override {
    if (!ready_) {
      std::copy_n(kZeros, 3, dv);
      return;
    }
    kalman_.predict(window, dv);
    checkFinite(dv, cfg_.kind);
  }
  void addPair(const float* window, const float* target) override {
    targets_.add(target);
    kalman_.update(window, target);
  }
  bool learningStep() override {
    if (!schedulePoint()) return false;
    kalman_.fit();
    ready_ = true;
    return true;
  }
  void save(std::ostream& out) const override {
    saveHeader(out);
    kalman_.save(out);
  }
  void load(std::istream& in) override {
    loadHeader(in);
    kalman_.load(in);
  }
  std::string exportFile() const override { return "kalman.bin"; }
  std::string exportTo(const std::string& dir) const override {
    std::ostringstream bytes;
    kalman_.save(bytes);
    agsp::files::writeFileAtomically(dir + "/kalman.bin", bytes.str());
    return exportFields(dir, "kalman.bin") + exportTail();
  }
  void loadWeights(const std::string& bytes, const std::string&) override {
    std::istringstream in(bytes);
    kalman_.load(in);
  }

 private:
  KalmanPredictor kalman_;
};

/// The naive references every learned predictor must beat: "zero" predicts no change, "last"
/// the last finished pair's dV (in that pair's heading frame). Always ready, nothing to train.
class NaiveDvPredictor final : public DvPredictor {
 public:
  NaiveDvPredictor(const PredictorConfig& c, int token_dim)
      : kind_(c.kind), tokens_(c.tokens), token_dim_(token_dim), window_(token_dim * c.seq_len) {}
  const std::string& kind() const override { return kind_; }
  const std::string& tokens() const override { return tokens_; }
  bool ready() const override { return true; }
  int tokenDim() const override { return token_dim_; }
  int windowSize() const override { return window_; }
  void predict(const float*, float* dv) const override {
    std::copy_n(kind_ == "last" ? last_ : kZeros, 3, dv);
  }
  void observeToken(const float*) override {}
  void addPair(const float*, const float* target) override { std::copy_n(target, 3, last_); }
  bool learningStep() override { return false; }
  void save(std::ostream& out) const override {
    binary::putArray(out, last_, 3);
  }
  void load(std::istream& in) override {
    binary::getArray(in, last_, 3);
    if (!in) throw std::runtime_error("predictor state is truncated");
  }
  std::string exportFile() const override { return ""; }
  std::string exportTo(const std::string&) const override {
    return "{\"kind\": \"" + kind_ +
           "\", \"ready\": true, \"token_dim\": " + std::to_string(token_dim_) +
           ", \"seq_len\": " + std::to_string(window_ / token_dim_) +
           (tokens_ != "body" ? ", \"tokens\": \"" + tokens_ + "\"" : std::string()) + "}";
  }

 private:
  std::string kind_, tokens_;
  int token_dim_, window_;
  float last_[3] = {0.0f, 0.0f, 0.0f};
};

}  // namespace

std::unique_ptr<DvPredictor> makePredictor(const PredictorConfig& c, int token_dim) {
  validate(c);
  if (token_dim < 1) throw std::invalid_argument("makePredictor: token_dim must be >= 1");
  if (c.kind == "agsp") return std::make_unique<TransformerPredictor>(c, token_dim);
  if (c.kind == "kalman") return std::make_unique<KalmanDvPredictor>(c, token_dim);
  return std::make_unique<NaiveDvPredictor>(c, token_dim);
}

bool accepts(const DvPredictor& p, const TokenFeed& feed) {
  return feed.tokenDim() == p.tokenDim() && feed.windowSize() == p.windowSize() &&
         feed.pooled() == (p.tokens() == "pooled");
}

void predictWorld(const DvPredictor& p, const TokenFeed& feed, float* dv_world) {
  if (!accepts(p, feed)) {
    throw std::invalid_argument(
        "predictor: the feed's window (" + std::to_string(feed.windowSize()) +
        " values) is not the predictor's (" + std::to_string(p.windowSize()) +
        "): agsp_seq_len, legs or agsp_tokens differ");
  }
  float heading[3];
  p.predict(feed.window().data(), heading);
  feed.toWorld(heading, dv_world);
}

namespace {

// The "predictor" entry of a run's policy.json (null when there is none).
YAML::Node runPredictorEntry(const std::string& run_dir) {
  const std::string json = run_dir + "/policy.json";
  try {
    return YAML::LoadFile(json)["predictor"];
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(json + ": unreadable (" + e.what() + ")");
  }
}

std::string runPredictorPath(const std::string& run_dir, const YAML::Node& entry) {
  const std::string json = run_dir + "/policy.json";
  if (!entry || !entry["file"]) throw std::runtime_error(json + ": no predictor.file");
  const std::string name = entry["file"].as<std::string>();
  if (!isFileNameInRun(name))
    throw std::runtime_error(json + ": predictor.file must name a file in the run, got '" + name +
                             "'");
  return run_dir + "/" + name;
}

template <typename T>
T field(const YAML::Node& p, const char* key, const T& fallback, const std::string& json) {
  if (!p[key]) return fallback;
  try {
    return p[key].as<T>();
  } catch (const YAML::Exception&) {
    throw std::runtime_error(json + ": predictor." + key + " is malformed");
  }
}

}  // namespace

std::string exportedPredictorPath(const std::string& run_dir) {
  return runPredictorPath(run_dir, runPredictorEntry(run_dir));
}

ExportedPredictor loadExportedPredictor(const std::string& run_dir) {
  const std::string json = run_dir + "/policy.json";
  const YAML::Node p = runPredictorEntry(run_dir);
  if (!p || !p["kind"] || !p["token_dim"])
    throw std::runtime_error(json + ": no 'predictor' object with kind and token_dim");
  // Features that left the suite: their exports need tokens no module can build any more.
  for (const char* removed : {"foot_force", "provisional_action"}) {
    if (field<bool>(p, removed, false, json))
      throw std::runtime_error(json + ": the predictor was trained with tokens carrying " +
                               removed + " (agsp_" + removed +
                               "), which the suite no longer builds (docs/experiments.md)");
  }
  if (p["ensemble"])
    throw std::runtime_error(json +
                             ": the predictor is an output ensemble, which the suite no "
                             "longer loads (docs/experiments.md)");
  ExportedPredictor e;
  PredictorConfig& c = e.config;
  c.kind = field<std::string>(p, "kind", "agsp", json);
  c.seq_len = field<int>(p, "seq_len", c.seq_len, json);
  c.d_model = field<int>(p, "d_model", c.d_model, json);
  c.layers = field<int>(p, "layers", c.layers, json);
  c.heads = field<int>(p, "heads", c.heads, json);
  c.expansion = field<int>(p, "expansion", c.expansion, json);
  c.objective = field<std::string>(p, "objective", c.objective, json);
  c.tokens = field<std::string>(p, "tokens", "body", json);
  c.buffer = 1;  // predicts only: no pair buffer (ant8: ~240 MB at the training size)
  c.async = false;
  e.token_dim = field<int>(p, "token_dim", 0, json);
  try {
    validate(c);
  } catch (const std::invalid_argument& err) {
    throw std::runtime_error(json + ": " + err.what());
  }
  if (e.token_dim < 1) throw std::runtime_error(json + ": predictor.token_dim must be >= 1");
  e.predictor = makePredictor(c, e.token_dim);
  auto* scheduled = dynamic_cast<Scheduled*>(e.predictor.get());
  if (scheduled) {
    const std::string file = runPredictorPath(run_dir, p);
    // Read once, so the bytes checked are the bytes loaded. Written before policy.json by the
    // same export: another file here (an interrupted export) must not predict for this policy.
    const std::string bytes = leg_controller::readWholeFile(file, "predictor weights");
    if (p["file_fnv1a"]) {
      leg_controller::checkChecksum(bytes, file, p["file_fnv1a"].as<std::string>(),
                                    "predictor weights");
    } else {
      std::cerr << "WARNING: " << json << " records no checksum for " << file
                << ": a damaged or replaced file would load unnoticed (re-export the run)\n";
    }
    scheduled->loadWeights(bytes, file);
    scheduled->setReady(field<bool>(p, "ready", false, json));
  }
  return e;
}

}  // namespace agsp::predictor
