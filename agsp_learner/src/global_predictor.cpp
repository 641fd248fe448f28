#include "agsp_learner/global_predictor.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <istream>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "agsp_learner/predictor_feed.h"
#include "agsp_learner/td3.h"
#include "agsp_learner/trainer.h"
#include "agsp_leg_controller/file_checksum.h"
#include "agsp_predictor/agsp_model.h"
#include "agsp_predictor/kalman_predictor.h"
#include "agsp_predictor/sequence.h"

namespace agsp::learner {

namespace {

// The transformer a run's config describes, on tokens of `token_dim` values.
predictor::AgspConfig agspConfig(const TrainConfig& c, int token_dim) {
  predictor::AgspConfig a;
  a.token_dim = token_dim;
  a.seq_len = c.agsp_seq_len;
  a.d_model = c.agsp_d_model;
  a.layers = c.agsp_layers;
  a.heads = c.agsp_heads;
  a.expansion = c.agsp_expansion;
  a.lr = c.agsp_lr;
  a.batch = c.agsp_batch;
  a.ema = c.agsp_ema;
  a.objective = c.agsp_objective;
  a.loss = c.agsp_loss;
  a.autograd_update = c.agsp_autograd;
  a.seed = c.seed;
  return a;
}

// A copy of a model's whole state (weights, normalization, training state).
std::unique_ptr<predictor::AgspModel> copyOf(const predictor::AgspModel& from) {
  auto to = std::make_unique<predictor::AgspModel>(from.config());
  std::stringstream state;
  from.save(state);
  to->load(state);
  return to;
}

}  // namespace

struct GlobalPredictor::Impl {
  int token_dim, window;
  std::unique_ptr<predictor::AgspModel> model;
  // An output ensemble's members after `model` (ensembleOf, or an exported ensemble).
  std::vector<std::unique_ptr<predictor::AgspModel>> others;
  std::unique_ptr<predictor::KalmanPredictor> kalman;
  predictor::SequenceBuffer pairs;
  predictor::RunningStats tokens, targets;
  std::uint64_t sample_state;
  std::vector<float> batch_windows, batch_targets;
  // predictor_async: `trainer` trains on a copy of the pairs in `job` while `model` predicts;
  // `pending` says the trainer holds weights not yet handed to `model`.
  std::unique_ptr<predictor::AgspModel> trainer;
  std::unique_ptr<predictor::SequenceBuffer> snapshot;
  std::thread job;
  std::exception_ptr job_error;
  bool pending = false;
  double job_loss = 0.0;

  Impl(const TrainConfig& c, int td)
      : token_dim(td),
        window(td * c.agsp_seq_len),
        pairs(c.predictor == "agsp" ? c.predictor_buffer : 1, c.agsp_seq_len, td),
        tokens(td),
        targets(3),
        sample_state(c.seed * 7919ULL + 1),
        batch_windows(static_cast<std::size_t>(c.agsp_batch) * window),
        batch_targets(static_cast<std::size_t>(c.agsp_batch) * 3) {
    if (c.predictor == "agsp") {
      const predictor::AgspConfig a = agspConfig(c, td);
      model = std::make_unique<predictor::AgspModel>(a);
      if (c.predictor_async) {
        trainer = std::make_unique<predictor::AgspModel>(a);  // same seed: same initial weights
        snapshot =
            std::make_unique<predictor::SequenceBuffer>(c.predictor_buffer, c.agsp_seq_len, td);
      }
    } else {
      kalman = std::make_unique<predictor::KalmanPredictor>(window, c.kalman_forgetting, c.kalman_ridge);
    }
  }

  ~Impl() {
    if (job.joinable()) job.join();
  }

  /// An ensemble only predicts: `what` (training, refinement, ...) is refused by name.
  void refuseEnsemble(const char* what) const {
    if (!others.empty())
      throw std::invalid_argument(std::string(what) + ": the predictor is an ensemble of " +
                                  std::to_string(others.size() + 1) +
                                  " transformers, which only predicts (train its members, then "
                                  "combine them)");
  }

  /// Waits for the training in flight (if any); rethrows what it threw.
  void finishJob() {
    if (job.joinable()) job.join();
    if (job_error) {
      const std::exception_ptr e = job_error;
      job_error = nullptr;
      pending = false;  // the failed job's weights are never handed to the predicting model
      std::rethrow_exception(e);
    }
  }

  /// Hands the trainer's weights (and normalization) to the predicting model.
  void publish() {
    std::stringstream state;
    trainer->save(state);
    model->load(state);
    pending = false;
  }

  /// `updates` updates of `net` on batches drawn from `from`; returns the last update's loss.
  double train(predictor::AgspModel& net, const predictor::SequenceBuffer& from, int updates,
               int batch) {
    double loss = 0.0;
    for (int u = 0; u < updates; ++u) {
      from.sample(batch, &sample_state, batch_windows.data(), batch_targets.data());
      loss = net.update(batch_windows.data(), batch_targets.data(), batch).loss;
    }
    return loss;
  }

  /// Starts `updates` updates of the trainer on a copy of the pairs; everything the thread
  /// reads is fixed here, so the run stays deterministic.
  void startJob(int updates, int batch) {
    *snapshot = pairs;
    job = std::thread([this, updates, batch] {
      try {
        useSingleThread();  // the intra-op setting is per thread
        if (updates > 0) job_loss = train(*trainer, *snapshot, updates, batch);
      } catch (...) {
        job_error = std::current_exception();
      }
    });
    pending = true;
  }
};

GlobalPredictor::GlobalPredictor(const TrainConfig& config, int token_dim)
    : config_(config), kind_(config.predictor), impl_(std::make_unique<Impl>(config, token_dim)) {}

GlobalPredictor::~GlobalPredictor() = default;

void GlobalPredictor::predict(const float* window, float* dv) const {
  if (!ready_) {
    dv[0] = dv[1] = dv[2] = 0.0f;
  } else if (impl_->model) {
    impl_->model->predict(window, 1, dv);
    if (!impl_->others.empty()) {
      float member[3];
      for (const auto& m : impl_->others) {
        m->predict(window, 1, member);
        for (int k = 0; k < 3; ++k) dv[k] += member[k];
      }
      const float n = static_cast<float>(impl_->others.size() + 1);
      for (int k = 0; k < 3; ++k) dv[k] /= n;
    }
  } else {
    impl_->kalman->predict(window, dv);
  }
  // Inputs are validated before they reach a window, so only diverged weights get here: stop
  // rather than write NaN into every module's observation (and the replay buffer).
  if (!std::isfinite(dv[0]) || !std::isfinite(dv[1]) || !std::isfinite(dv[2])) {
    throw std::runtime_error("predictor (" + kind_ +
                             ") produced a non-finite dV: its weights diverged");
  }
}

void GlobalPredictor::observeToken(const float* token) { impl_->tokens.add(token); }

void GlobalPredictor::addPair(const float* window, const float* target) {
  impl_->targets.add(target);
  if (impl_->model) {
    impl_->pairs.add(window, target);
  } else {
    impl_->kalman->update(window, target);
  }
}

bool GlobalPredictor::accepts(const PredictorFeed& feed) const {
  return feed.tokenDim() == impl_->token_dim && feed.windowSize() == impl_->window;
}

void GlobalPredictor::predictWorld(const PredictorFeed& feed, float* dv) const {
  if (!accepts(feed)) {
    throw std::invalid_argument(
        "predictor: the feed's window (" + std::to_string(feed.windowSize()) +
        " values) is not the predictor's (" + std::to_string(impl_->window) +
        "): agsp_seq_len, agsp_foot_force or agsp_provisional_action differ");
  }
  float heading[3];
  predict(feed.window().data(), heading);
  feed.toWorld(heading, dv);
}

bool GlobalPredictor::learningStep() {
  ++learning_steps_;
  if (learning_steps_ % config_.predictor_interval != 0) return false;
  auto& m = *impl_;
  m.refuseEnsemble("training");
  if (m.trainer) {
    // Asynchronous: hand over what the previous point's training produced, start the next one.
    m.finishJob();
    if (m.pending) {
      m.publish();
      last_loss_ = m.job_loss;
      ready_ = true;
    }
    if (m.pairs.size() > 0) {
      m.trainer->setNormalization(m.tokens, m.targets);
      m.startJob(config_.predictor_updates, config_.agsp_batch);
    }
    return true;
  }
  if (m.model && m.pairs.size() > 0) {
    m.model->setNormalization(m.tokens, m.targets);
    if (config_.predictor_updates > 0) {
      last_loss_ = m.train(*m.model, m.pairs, config_.predictor_updates, config_.agsp_batch);
    }
  } else if (m.kalman) {
    m.kalman->fit();  // the Kalman baseline refits on the same schedule as the transformer trains
  }
  ready_ = true;
  return true;
}

double GlobalPredictor::refine(const float* windows, const float* targets, int rows, int updates,
                               std::uint64_t seed, const predictor::TailAverage& tail) {
  auto& m = *impl_;
  if (!m.model || !ready_)
    throw std::invalid_argument("refine needs a trained transformer predictor (predictor: agsp)");
  m.refuseEnsemble("refine");
  if (rows < 1 || updates < 0)
    throw std::invalid_argument("refine needs at least one pair and updates >= 0");
  m.finishJob();
  return m.model->fitUniform(windows, targets, rows, updates, seed, tail).loss;
}

void GlobalPredictor::widenToProvisionalAction(int action_dim) {
  auto& m = *impl_;
  if (!m.model || !ready_ || m.trainer)
    throw std::invalid_argument(
        "the provisional action widens a trained, synchronous transformer predictor (predictor: "
        "agsp)");
  m.refuseEnsemble("widening to the provisional action");
  if (config_.agsp_provisional_action)
    throw std::invalid_argument("the predictor's tokens already carry the provisional action");
  if (action_dim < 1 || action_dim >= m.token_dim)
    throw std::invalid_argument("widenToProvisionalAction: action_dim " +
                                std::to_string(action_dim) + " for tokens of " +
                                std::to_string(m.token_dim));
  // The previous step's actions are the token's last action_dim values: the same kind of input.
  m.model->appendTokenInputs(m.token_dim - action_dim, action_dim);
  TrainConfig c = config_;
  c.agsp_provisional_action = true;
  c.predictor_buffer = 1;  // it refines on given pairs, not on a buffer of its own
  auto wide = std::make_unique<Impl>(c, m.token_dim + action_dim);
  wide->model = std::move(m.model);
  impl_ = std::move(wide);
  config_.agsp_provisional_action = true;
}

void GlobalPredictor::averageOf(const std::vector<const GlobalPredictor*>& members) {
  auto& m = *impl_;
  if (!m.model)
    throw std::invalid_argument("only the transformer predictor (predictor: agsp) is averaged");
  // A training in a second thread would hand its own weights over the average later.
  if (m.trainer)
    throw std::invalid_argument(
        "a predictor average needs a synchronous predictor (predictor_async off)");
  m.refuseEnsemble("a weight average");
  std::vector<const predictor::AgspModel*> models;
  bool ready = true;
  for (const GlobalPredictor* g : members) {
    if (!g->impl_->model)
      throw std::invalid_argument("a predictor average takes transformers only (predictor: agsp)");
    g->impl_->refuseEnsemble("a weight average of ensembles");
    models.push_back(g->impl_->model.get());
    ready = ready && g->ready_;
  }
  m.finishJob();
  m.model->averageOf(models);
  ready_ = ready;
}

void GlobalPredictor::ensembleOf(const std::vector<const GlobalPredictor*>& members) {
  auto& m = *impl_;
  if (!m.model)
    throw std::invalid_argument("only transformer predictors (predictor: agsp) form an ensemble");
  if (m.trainer)
    throw std::invalid_argument("an ensemble needs a synchronous predictor (predictor_async off)");
  if (members.size() < 2)
    throw std::invalid_argument("an ensemble needs at least two members, got " +
                                std::to_string(members.size()));
  for (const GlobalPredictor* g : members) {
    if (!g->impl_->model)
      throw std::invalid_argument("an ensemble takes transformers only (predictor: agsp)");
    g->impl_->refuseEnsemble("an ensemble of ensembles");
    if (g->impl_->window != m.window || g->impl_->token_dim != m.token_dim)
      throw std::invalid_argument("an ensemble's members must read this predictor's windows (" +
                                  std::to_string(m.window) + " values), one reads " +
                                  std::to_string(g->impl_->window));
  }
  m.finishJob();
  // Copies first: a member may be this predictor itself.
  std::vector<std::unique_ptr<predictor::AgspModel>> copies;
  bool ready = true;
  for (const GlobalPredictor* g : members) {
    copies.push_back(copyOf(*g->impl_->model));
    ready = ready && g->ready_;
  }
  m.model = std::move(copies.front());
  copies.erase(copies.begin());
  m.others = std::move(copies);
  ready_ = ready;
}

int GlobalPredictor::ensembleSize() const {
  return impl_->model ? static_cast<int>(impl_->others.size()) + 1 : 1;
}

std::int64_t GlobalPredictor::newestPairs(std::int64_t max_pairs, std::vector<float>* windows,
                                          std::vector<float>* targets) const {
  const auto& m = *impl_;
  if (!m.model)
    throw std::invalid_argument(
        "only the transformer predictor (predictor: agsp) keeps training pairs");
  if (max_pairs < 1) throw std::invalid_argument("newestPairs needs max_pairs >= 1");
  const std::int64_t n = std::min(max_pairs, m.pairs.size()), first = m.pairs.size() - n;
  windows->resize(static_cast<std::size_t>(n) * m.window);
  targets->resize(static_cast<std::size_t>(n) * 3);
  for (std::int64_t i = 0; i < n; ++i) {
    const std::int64_t row = m.pairs.rowByAge(first + i);
    std::copy_n(m.pairs.windowRow(row), m.window, windows->data() + i * m.window);
    std::copy_n(m.pairs.targetRow(row), 3, targets->data() + i * 3);
  }
  return n;
}

bool GlobalPredictor::asynchronous() const { return impl_->trainer != nullptr; }

std::int64_t GlobalPredictor::updates() const { return impl_->model ? impl_->model->updates() : 0; }

void GlobalPredictor::save(std::ostream& out) const {
  impl_->refuseEnsemble("a checkpoint");
  impl_->finishJob();  // the trainer's state is only read between trainings
  const std::uint8_t ready = ready_ ? 1 : 0;
  out.write(reinterpret_cast<const char*>(&ready), 1);
  out.write(reinterpret_cast<const char*>(&learning_steps_), sizeof(learning_steps_));
  out.write(reinterpret_cast<const char*>(&last_loss_), sizeof(last_loss_));
  out.write(reinterpret_cast<const char*>(&impl_->sample_state), sizeof(impl_->sample_state));
  impl_->tokens.save(out);
  impl_->targets.save(out);
  if (impl_->model) {
    impl_->pairs.save(out);
    impl_->model->save(out);
    if (impl_->trainer) {
      // The finished training not yet handed over; a resumed run hands it over at the next point.
      const std::uint8_t pending = impl_->pending ? 1 : 0;
      out.write(reinterpret_cast<const char*>(&pending), 1);
      out.write(reinterpret_cast<const char*>(&impl_->job_loss), sizeof(impl_->job_loss));
      impl_->trainer->save(out);
    }
  } else {
    impl_->kalman->save(out);
  }
}

void GlobalPredictor::load(std::istream& in) {
  impl_->finishJob();
  std::uint8_t ready = 0;
  in.read(reinterpret_cast<char*>(&ready), 1);
  in.read(reinterpret_cast<char*>(&learning_steps_), sizeof(learning_steps_));
  in.read(reinterpret_cast<char*>(&last_loss_), sizeof(last_loss_));
  in.read(reinterpret_cast<char*>(&impl_->sample_state), sizeof(impl_->sample_state));
  if (!in) throw std::runtime_error("predictor state is truncated");
  ready_ = ready != 0;
  impl_->tokens.load(in);
  impl_->targets.load(in);
  if (impl_->model) {
    impl_->pairs.load(in);
    impl_->model->load(in);
    if (impl_->trainer) {
      std::uint8_t pending = 0;
      in.read(reinterpret_cast<char*>(&pending), 1);
      in.read(reinterpret_cast<char*>(&impl_->job_loss), sizeof(impl_->job_loss));
      if (!in) throw std::runtime_error("predictor state is truncated (asynchronous trainer)");
      impl_->pending = pending != 0;
      impl_->trainer->load(in);
    }
  } else {
    impl_->kalman->load(in);
  }
}

namespace {

// The file an exported ensemble's member `k` (>= 1) lives in, beside predictor.pt.
std::string memberFile(std::size_t k) { return "predictor_" + std::to_string(k) + ".pt"; }

}  // namespace

std::string GlobalPredictor::exportFile() const {
  return impl_->model ? "predictor.pt" : "kalman.bin";
}

std::string GlobalPredictor::exportTo(const std::string& dir) const {
  std::ostringstream j;
  const std::string file = exportFile();
  std::ostringstream ensemble;  // the members after the first, each with its checksum
  if (impl_->model) {
    impl_->model->exportTo(dir + "/" + file);
    for (std::size_t k = 1; k <= impl_->others.size(); ++k) {
      const std::string name = memberFile(k);
      impl_->others[k - 1]->exportTo(dir + "/" + name);
      ensemble << (k > 1 ? ", " : "") << "{\"file\": \"" << name << "\", \"file_fnv1a\": \""
               << leg_controller::checksumHex(leg_controller::fileChecksum(dir + "/" + name))
               << "\"}";
    }
  } else {
    const std::string tmp = dir + "/" + file + ".tmp";
    {
      std::ofstream o(tmp, std::ios::binary | std::ios::trunc);
      impl_->kalman->save(o);
      o.close();  // the last buffered bytes are written here
      if (!o) throw std::runtime_error("cannot write " + tmp);
    }
    if (std::rename(tmp.c_str(), (dir + "/" + file).c_str()) != 0) throw std::runtime_error("cannot write " + file);
  }
  j << "{\"kind\": \"" << kind_ << "\", \"file\": \"" << file << "\", \"file_fnv1a\": \""
    << leg_controller::checksumHex(leg_controller::fileChecksum(dir + "/" + file))
    << "\", \"ready\": " << (ready_ ? "true" : "false") << ", \"token_dim\": " << impl_->token_dim
    << ", \"seq_len\": " << config_.agsp_seq_len << ", \"d_model\": " << config_.agsp_d_model
    << ", \"layers\": " << config_.agsp_layers << ", \"heads\": " << config_.agsp_heads
    << ", \"expansion\": " << config_.agsp_expansion << ", \"objective\": \""
    << config_.agsp_objective << "\", \"loss\": \"" << config_.agsp_loss
    << "\", \"updates\": " << updates()
    << ", \"foot_force\": " << (config_.agsp_foot_force ? "true" : "false")
    << ", \"provisional_action\": " << (config_.agsp_provisional_action ? "true" : "false");
  if (!impl_->others.empty())
    j << ", \"ensemble\": [" << ensemble.str()
      << "], \"ensemble_output\": \"the mean of the predictions of predictor.pt and these\"";
  j << ", \"token\": \"whole-body observation (11 + 4N) in the torso heading frame"
    << (config_.agsp_foot_force ? " + log(1 + foot force) per leg (N)" : "")
    << " + previous module actions (2N)"
    << (config_.agsp_provisional_action ? " + provisional module actions of the step (2N)" : "")
    << "\""
    << ", \"output\": \"dV of the torso linear velocity over the next step in the heading frame of "
       "the last token, m/s, in [-3, 3]; rotate by that step yaw for the world frame\"}";
  return j.str();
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

// The predictor's weights named by that entry: a plain file name inside the run (as the trainer
// writes it), so a hand-edited policy.json cannot point a tool outside the run directory.
std::string runPredictorPath(const std::string& run_dir, const YAML::Node& entry) {
  const std::string json = run_dir + "/policy.json";
  if (!entry || !entry["file"]) throw std::runtime_error(json + ": no predictor.file");
  const std::string name = entry["file"].as<std::string>();
  if (!isFileNameInRun(name))
    throw std::runtime_error(json + ": predictor.file must name a file in the run, got '" + name +
                             "'");
  return run_dir + "/" + name;
}

// The bytes of a predictor file a policy.json entry names, checked against the entry's checksum
// when it has one. Read once, so the bytes checked are the bytes loaded.
std::string checkedWeights(const std::string& path, const YAML::Node& entry) {
  const std::string bytes = leg_controller::readWholeFile(path, "predictor weights");
  if (entry["file_fnv1a"])
    leg_controller::checkChecksum(bytes, path, entry["file_fnv1a"].as<std::string>(),
                                  "predictor weights");
  return bytes;
}

}  // namespace

std::function<void(const float*, double*)> predictThrough(PredictorFeed& feed,
                                                          const GlobalPredictor& predictor) {
  return [&feed, &predictor](const float* legs, double* out) {
    if (feed.provisional()) feed.setProvisional(legs);
    float dv[3];
    predictor.predictWorld(feed, dv);
    for (int k = 0; k < 3; ++k) out[k] = dv[k];
  };
}

std::string GlobalPredictor::fileInRun(const std::string& run_dir) {
  return runPredictorPath(run_dir, runPredictorEntry(run_dir));
}

std::unique_ptr<GlobalPredictor> GlobalPredictor::fromRun(const std::string& run_dir, const TrainConfig& run_config,
                                                          int token_dim) {
  const std::string json = run_dir + "/policy.json";
  const YAML::Node p = runPredictorEntry(run_dir);
  if (!p || !p["kind"] || !p["file"] || !p["token_dim"]) {
    throw std::runtime_error(json + ": method agsp but no 'predictor' object with kind, file, token_dim");
  }
  if (p["token_dim"].as<int>() != token_dim || p["kind"].as<std::string>() != run_config.predictor) {
    throw std::runtime_error(json + ": the predictor does not match the run's config or leg count");
  }
  // Shapes alone do not tell 8 heads from 4: the architecture recorded at export must be the
  // config's (older exports without these fields are checked by their weights' shapes only).
  if (run_config.predictor == "agsp") {
    for (const auto& [key, want] : {std::pair<const char*, int>{"seq_len", run_config.agsp_seq_len},
                                    {"d_model", run_config.agsp_d_model},
                                    {"layers", run_config.agsp_layers},
                                    {"heads", run_config.agsp_heads},
                                    {"expansion", run_config.agsp_expansion}}) {
      if (p[key] && p[key].as<int>() != want) {
        throw std::runtime_error(json + ": predictor." + key + " is " + p[key].as<std::string>() +
                                 ", the run's config has agsp_" + key + " " + std::to_string(want));
      }
    }
  }
  // Evaluation only predicts: no pair buffer (ant8: ~240 MB at the default size), no trainer.
  TrainConfig predict_only = run_config;
  predict_only.predictor_buffer = 1;
  predict_only.predictor_async = false;
  auto g = std::make_unique<GlobalPredictor>(predict_only, token_dim);
  const std::string file = runPredictorPath(run_dir, p);
  // Written before policy.json by the same export: another file here (an interrupted export)
  // must not predict for this policy.
  const std::string bytes = checkedWeights(file, p);
  if (g->impl_->model) {
    g->impl_->model->importFromBytes(bytes, file);
    if (const YAML::Node members = p["ensemble"]) {
      if (!members.IsSequence() || members.size() < 1)
        throw std::runtime_error(json + ": predictor.ensemble must list the other members' files");
      for (const YAML::Node& e : members) {
        const std::string path = runPredictorPath(run_dir, e);
        if (!e["file_fnv1a"])
          throw std::runtime_error(json + ": predictor.ensemble member " + path +
                                   " has no file_fnv1a");
        const std::string member = checkedWeights(path, e);
        g->impl_->others.push_back(
            std::make_unique<predictor::AgspModel>(g->impl_->model->config()));
        g->impl_->others.back()->importFromBytes(member, path);
      }
    }
  } else {
    std::istringstream in(bytes);
    g->impl_->kalman->load(in);
  }
  g->ready_ = p["ready"] && p["ready"].as<bool>();
  return g;
}

}  // namespace agsp::learner
