#include "agsp_learner/trainer.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <limits>
#include <map>
#include <ostream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <vector>

#include "agsp_learner/env_adapter.h"
#include "agsp_learner/evaluator.h"
#include "agsp_learner/recent_rate.h"
#include "agsp_learner/replay_buffer.h"
#include "agsp_learner/rollout.h"
#include "agsp_learner/td3.h"
#include "agsp_leg_controller/file_checksum.h"
#include "agsp_leg_controller/policy_runtime.h"
#include "agsp_msgs/atomic_file.h"
#include "agsp_msgs/binary_io.h"
#include "agsp_predictor/dv_predictor.h"
#include "agsp_predictor/token_feed.h"

namespace agsp::learner {
namespace fs = std::filesystem;

namespace {

constexpr std::uint32_t kCheckpointMagic = 0x4147434B;  // "AGCK"
// 2: optional predictor section; 3: the observation the next action sees and the input cursor;
// 4: a checksum of the whole file after its trailer (1 to 3 still load, unchecked); 5: the
// current prediction; 6: the n-step queues (n_step, since removed); 7: the termination penalty
// (it adapts with termination_rate_target); 8: no n-step queues; 9: the ceiling cost (since
// removed) and the current episode's steps above the range; 10: the current episode's body
// (train_legs); 11: no ceiling cost.
constexpr std::uint32_t kCheckpointVersion = 11;
const char* kMetricsHeader =
    "episode,env_steps,return,length,forward,healthy,ctrl,contact,terminated,wall_s,"
    "updates_per_s\n";
const char* kPredictionHeader =
    "env_steps,steps,normalized_error,within_30,r2_x,r2_y,r2_z,mae_x,mae_y,mae_z,"
    "zero_normalized_error,zero_within_30,zero_r2_mean,"
    "last_normalized_error,last_within_30,last_r2_mean,predictor_updates\n";
const char* kEvalHeader =
    "env_steps,episodes,mean_return,std_return,min_return,max_return,mean_length,failure_rate,"
    "early_termination_rate,mean_forward_velocity,mean_forward,mean_healthy,mean_ctrl,"
    "mean_contact,wall_s,torso_below_range,torso_above_range,non_finite,low_return\n";
// Runs started before the failure causes were counted: their rows keep this layout on resume.
const char* kEvalHeaderWithoutCauses =
    "env_steps,episodes,mean_return,std_return,min_return,max_return,mean_length,failure_rate,"
    "early_termination_rate,mean_forward_velocity,mean_forward,mean_healthy,mean_ctrl,"
    "mean_contact,wall_s\n";

std::uint64_t evalSeed(std::uint64_t seed) { return 1000000000ULL + seed * 1000ULL; }

using binary::getString;
using binary::putString;

// A failed write of a streamed file: its partial temporary (a checkpoint can be hundreds of MB)
// would keep the disk full, so it goes; the previous file stays.
[[noreturn]] void writeFailed(std::ofstream& out, const std::string& tmp, const std::string& path) {
  out.close();
  std::error_code ignored;
  fs::remove(tmp, ignored);
  throw std::runtime_error("cannot write " + path + " (disk full or not writable); the previous " +
                           fs::path(path).filename().string() + " is intact");
}

// A checkpoint is streamed, not built in memory: closes the stream (its last buffered bytes are
// written only then) and commits it like every other file (files::commitTemporary).
void commitFile(std::ofstream& out, const std::string& tmp, const std::string& path) {
  out.close();
  if (!out) writeFailed(out, tmp, path);
  files::commitTemporary(tmp, path);
}

// Checkpoint versions 6 and 7 hold n-step queues (the removed n_step key); at n_step 1, the
// only value a config loads at, a queue between steps is always empty: read past it.
void skipEmptyNStepQueue(std::istream& in, std::size_t next_obs_floats, const std::string& path) {
  std::uint32_t magic = 0;
  std::int32_t head[5] = {0, 0, 0, 0, 0};  // n, rows, obs_dim, act_dim, pending
  binary::get(in, magic);
  binary::getArray(in, head, 5);
  if (!in || magic != 0x4147534e /* "AGSN" */ || head[0] != 1 || head[4] != 0 ||
      static_cast<std::size_t>(head[1]) * static_cast<std::size_t>(head[2]) != next_obs_floats)
    throw std::runtime_error(path + ": its n-step queue section is corrupt or not empty");
  std::vector<float> last_next_obs(next_obs_floats);
  binary::getArray(in, last_next_obs.data(), last_next_obs.size());
}

std::string jsonList(const std::vector<double>& v) {
  std::ostringstream s;
  s << std::setprecision(10) << "[";
  for (std::size_t i = 0; i < v.size(); ++i) s << (i ? ", " : "") << v[i];
  s << "]";
  return s.str();
}

}  // namespace

// Running sums of the current episode.
struct EpisodeStats {
  double ret = 0, forward = 0, healthy = 0, ctrl = 0, contact = 0;
  // The env step this trainer first saw of the episode: an external episode joined after a gap or
  // a resume starts late, and its row counts only the steps whose rewards it summed.
  int first_step = 0;
  // TD3 updates done (by every sim's steps) when the episode started: its metrics.csv
  // updates_per_s is the learner's rate during the episode. Fixed width: 8 bytes in checkpoints.
  std::int64_t updates = 0;
  double wall_start = 0;
};

// An external sim's current episode: its token window and sums.
struct ExternalEnv {
  std::unique_ptr<Rollout> rollout;  // its window and observations (its env is not stepped)
  EpisodeStats ep;
  bool running = false;
  std::uint32_t episode = 0;
  int next_step = 0;  // the state.step the next transition of this episode must start from
};

struct Trainer::State {
  sim::AntEnvConfig env_config;
  // Method agsp: the predictor (trained here) that fills the rollout's dV slots.
  std::unique_ptr<predictor::DvPredictor> predictor;
  // One rollout per training body (trainingBodies); the current episode's is ro(), the one
  // evaluations and exports use (`legs`) home().
  std::vector<std::unique_ptr<Rollout>> rollouts;
  std::size_t body = 0, home_body = 0;
  Td3 td3;
  ReplayBuffer replay;
  std::mt19937_64 rng;
  std::vector<float> obs, next_obs, act;
  // Progress
  // Fixed width: the checkpoint stores both as 8 bytes whatever `long` is on the machine.
  std::int64_t env_steps = 0, episode = 0;
  bool running = false;
  EpisodeStats ep;
  // Steps fed from outside (ROS learner): one context per sim, see addStep().
  std::map<int, ExternalEnv> external;
  double last_return = std::nan(""), last_eval_return = std::nan("");
  Td3Losses last_losses{std::nan(""), std::nan(""), false};
  double last_actor_loss = std::nan("");
  double critic_loss_avg = std::nan("");
  double best_eval_return = -std::numeric_limits<double>::infinity();  // of best/
  long stop_at = -1;
  std::int64_t input_cursor = -1;  // -1: never set
  double wall_before = 0;          // wall time of earlier sittings
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  long steps_at_start = 0;
  std::unique_ptr<std::ofstream> metrics_out;  // external steps' metrics.csv
  bool eval_causes = true;     // eval.csv has the failure-cause columns (false: an older run's)
  RecentRate step_rate{60.0};  // the log's steps/s and ETA: the last minute, not since start

  State(const TrainConfig& c, const sim::AntEnvConfig& ec, AgentKind kind)
      : env_config(ec),
        predictor(c.method == "agsp"
                      ? predictor::makePredictor(
                            predictorConfig(c),
                            predictor::TokenFeed::tokenDimFor(c.legs, c.agsp_tokens == "pooled"))
                      : nullptr),
        rollouts(makeRollouts(c, ec, kind, predictor.get())),
        home_body(homeBody(c)),
        td3(td3Config(c, home().agent())),
        // One body: whole steps fill the ring (sampleJoint). A mix: steps may straddle its end.
        replay(rollouts.size() > 1 ? c.replay_capacity
                                   : c.replay_capacity / home().rows() * home().rows(),
               home().agent().obsDim(), home().agent().actDim()),
        rng(c.seed),
        obs(home().observation().size()),
        next_obs(obs.size()),
        act(static_cast<std::size_t>(home().rows()) * home().agent().actDim()) {
    body = home_body;
    td3.setTerminationPenalty(c.termination_penalty);
  }

  Rollout& ro() { return *rollouts[body]; }
  Rollout& home() { return *rollouts[home_body]; }
  AgentInterface& agent() { return ro().agent(); }
  sim::AntEnv& env() { return ro().env(); }

  static std::vector<std::unique_ptr<Rollout>> makeRollouts(const TrainConfig& c,
                                                            sim::AntEnvConfig ec, AgentKind kind,
                                                            const predictor::DvPredictor* p) {
    std::vector<std::unique_ptr<Rollout>> r;
    for (int legs : trainingBodies(c)) {
      ec.model.legs = legs;
      r.push_back(std::make_unique<Rollout>(ec, kind, p, c.agsp_seq_len, neighboursOf(c)));
    }
    return r;
  }
  static std::size_t homeBody(const TrainConfig& c) {
    const std::vector<int> b = trainingBodies(c);
    return static_cast<std::size_t>(std::find(b.begin(), b.end(), c.legs) - b.begin());
  }

  // The current episode's body: its rollout and its observation and action sizes.
  void setBody(std::size_t b) {
    body = b;
    obs.resize(ro().observation().size());
    next_obs.resize(obs.size());
    act.resize(static_cast<std::size_t>(ro().rows()) * ro().agent().actDim());
  }

  // A window's newest token and finished pair into the predictor (after a reset or a step).
  void feedPredictor(const predictor::TokenFeed& f, bool pair) {
    if (pair) predictor->addPair(f.lastWindow().data(), f.lastTarget());
    predictor->observeToken(f.currentToken());
  }

  static Td3Config td3Config(const TrainConfig& c, const AgentInterface& a) {
    Td3Config t;
    t.obs_dim = a.obsDim();
    t.act_dim = a.actDim();
    t.hidden = c.hidden;
    t.actor_lr = c.actor_lr;
    t.critic_lr = c.critic_lr;
    t.batch = c.batch;
    t.gamma = c.gamma;
    t.tau = c.tau;
    t.policy_noise = c.policy_noise;
    t.noise_clip = c.noise_clip;
    t.policy_delay = c.policy_delay;
    t.seed = c.seed;
    if (c.critic == "joint" && a.kind() == AgentKind::kModules) {
      t.joint_offsets = a.view().observedOffsets();  // full view: 0, 1, ..., N-1
      t.joint_legs = static_cast<int>(t.joint_offsets.size());
      t.step_rows = a.rows();
      t.mixed_steps = trainingBodies(c).size() > 1;
    }
    return t;
  }

  double wall() const {
    return wall_before +
           std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
};

sim::AntEnvConfig envConfig(const TrainConfig& c) {
  sim::AntEnvConfig e;
  e.model.legs = c.legs;
  e.max_steps = c.max_episode_steps;
  e.ctrl_cost_mode = sim::parseCtrlCostMode(c.ctrl_cost_mode);
  return e;
}

EvalSetup evalSetup(const std::string& run, int legs) {
  const fs::path run_path(run);
  fs::path dir = fs::is_directory(run_path) ? run_path : run_path.parent_path();
  if (dir.empty()) dir = ".";  // a bare policy.json in the working directory
  EvalSetup e;
  e.dir = dir.string();
  e.success_threshold = TrainConfig{}.success_threshold;
  if (fs::exists(dir / "config.yaml")) {
    e.config = loadRunConfig(dir.string());
    e.env = envConfig(*e.config);
    e.success_threshold = e.config->success_threshold;
  }
  if (legs > 0) e.env.model.legs = legs;
  return e;
}

std::unique_ptr<predictor::DvPredictor> loadRunPredictor(const std::string& run_dir,
                                                         const TrainConfig& c) {
  predictor::ExportedPredictor e = predictor::loadExportedPredictor(run_dir);
  const std::string json = run_dir + "/policy.json";
  if (e.config.kind != c.predictor)
    throw std::runtime_error(json + ": predictor.kind is " + e.config.kind +
                             ", the run's config has predictor " + c.predictor);
  const bool pooled = c.agsp_tokens == "pooled";
  if (e.config.tokens != c.agsp_tokens)
    throw std::runtime_error(json + ": predictor.tokens is " + e.config.tokens +
                             ", the run's config has agsp_tokens " + c.agsp_tokens);
  if (e.token_dim != predictor::TokenFeed::tokenDimFor(c.legs, pooled))
    throw std::runtime_error(json + ": the predictor reads tokens of " +
                             std::to_string(e.token_dim) + " values; the run's " +
                             std::to_string(c.legs) + " legs make " +
                             std::to_string(predictor::TokenFeed::tokenDimFor(c.legs, pooled)));
  // Shapes alone do not tell 8 heads from 4: the exported architecture must be the config's.
  const predictor::PredictorConfig want = predictorConfig(c);
  for (const auto& [key, got, expected] :
       {std::tuple<const char*, int, int>{"seq_len", e.config.seq_len, want.seq_len},
        {"d_model", e.config.d_model, want.d_model},
        {"layers", e.config.layers, want.layers},
        {"heads", e.config.heads, want.heads},
        {"expansion", e.config.expansion, want.expansion}}) {
    if (c.predictor == "agsp" && got != expected)
      throw std::runtime_error(json + ": predictor." + key + " is " + std::to_string(got) +
                               ", the run's config has agsp_" + key + " " +
                               std::to_string(expected));
  }
  return std::move(e.predictor);
}

TrainConfig loadRunConfig(const std::string& run_dir) {
  TrainConfig c;
  applyYamlFile(run_dir + "/config.yaml", &c);
  return c;
}

Trainer::Trainer(const TrainConfig& config, const std::string& run_dir, bool resume,
                 std::ostream* log)
    : config_(config), dir_(run_dir), log_(log) {
  validate(config_);
  const std::string ckpt = dir_ + "/checkpoint.bin";
  if (!resume && (fs::exists(ckpt) || fs::exists(dir_ + "/metrics.csv"))) {
    throw std::runtime_error("run directory '" + dir_ +
                             "' already holds a run; pass --resume or choose another --out");
  }
  if (resume && !fs::exists(ckpt)) refuseResumeOverRun();
  fs::create_directories(dir_);
  // Two trainers on one run directory would interleave their CSV rows and checkpoints.
  lock_.fd = ::open((dir_ + "/.lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_.fd < 0) throw std::runtime_error("cannot create " + dir_ + "/.lock");
  if (::flock(lock_.fd, LOCK_EX | LOCK_NB) != 0) {
    throw std::runtime_error("run directory '" + dir_ + "' is in use by another trainer (" + dir_ +
                             "/.lock is held)");
  }
  // What an interrupted write left behind (never a valid file: the rename commits).
  for (const std::string sub : {"", "/best"}) {
    if (!fs::is_directory(dir_ + sub)) continue;
    for (const auto& f : fs::directory_iterator(dir_ + sub)) {
      if (f.path().extension() == ".tmp") {
        std::error_code ignored;
        fs::remove(f.path(), ignored);
        if (log_)
          *log_ << "[agsp_train] removed " << f.path().string() << " (an interrupted write)\n";
      }
    }
  }
  s_ = std::make_unique<State>(config_, envConfig(config_), agentKindOf(config_.method));
  if (resume && fs::exists(ckpt)) {
    try {
      loadCheckpoint(ckpt);
    } catch (const std::runtime_error&) {
      throw;
    } catch (const std::exception& e) {  // e.g. a damaged eval.csv row loadCheckpoint parses
      throw std::runtime_error(ckpt + " is corrupt: " + e.what());
    }
  } else {
    if (resume && log_)
      *log_ << "[agsp_train] no checkpoint in " << dir_ << ": starting a new run\n";
    std::ofstream(dir_ + "/metrics.csv", std::ios::trunc) << kMetricsHeader;
    std::ofstream(dir_ + "/eval.csv", std::ios::trunc) << kEvalHeader;
    if (s_->predictor)
      std::ofstream(dir_ + "/prediction.csv", std::ios::trunc) << kPredictionHeader;
  }
  files::writeFileAtomically(dir_ + "/config.yaml", toYaml(config_));
}

Trainer::~Trainer() = default;

void Trainer::refuseResumeOverRun() const {
  // A run with no checkpoint that got past its first checkpoint interval is a finished or
  // exported run (every committed result): starting afresh would overwrite it. One killed
  // before its first checkpoint restarts (nothing of it could be resumed).
  if (!fs::exists(dir_ + "/policy.json")) return;
  // A sidecar that cannot be read cannot tell how far the run got: refused too.
  long exported = 0;
  try {
    exported = leg_controller::readPolicyInfo(dir_).env_steps;
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("run directory '" + dir_ +
                             "' holds a policy.json but no checkpoint.bin (" + e.what() +
                             "); --resume would overwrite it. Choose another --out");
  }
  if (exported >= config_.checkpoint_interval)
    throw std::runtime_error("run directory '" + dir_ + "' holds a run exported at " +
                             std::to_string(exported) +
                             " env steps but no checkpoint.bin, so it cannot be resumed; "
                             "--resume would overwrite it. Choose another --out");
}

Trainer::RunLock::~RunLock() {
  if (fd >= 0) ::close(fd);  // releases the flock (also when the constructor throws)
}

long Trainer::envSteps() const { return s_->env_steps; }
const Td3& Trainer::td3() const { return s_->td3; }
const ReplayBuffer& Trainer::replay() const { return s_->replay; }
const predictor::DvPredictor* Trainer::predictor() const { return s_->predictor.get(); }

void Trainer::run() {
  State& s = *s_;
  const TrainConfig& c = config_;
  s.t0 = std::chrono::steady_clock::now();
  s.steps_at_start = s.env_steps;
  s.step_rate.add(s.wall(), static_cast<double>(s.env_steps));
  const long stop_at = stop_after_ >= 0 ? s.env_steps + stop_after_ : c.steps;
  s.stop_at = stop_at;
  std::ofstream metrics(dir_ + "/metrics.csv", std::ios::app);
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  std::normal_distribution<float> normal(0.0f, 1.0f);

  while (s.env_steps < c.steps && s.env_steps < stop_at) {
    if (!s.running) {
      // A mix of bodies: each episode draws its own (one body draws nothing).
      if (s.rollouts.size() > 1)
        s.setBody(std::uniform_int_distribution<std::size_t>(0, s.rollouts.size() - 1)(s.rng));
      s.ro().reset(sim::episodeSeed(c.seed, s.episode));
      if (s.predictor) s.feedPredictor(*s.ro().feed(), false);
      std::copy(s.ro().observation().begin(), s.ro().observation().end(), s.obs.begin());
      s.running = true;
      s.ep = EpisodeStats{};
      s.ep.wall_start = s.wall();
      s.ep.updates = s.td3.criticUpdates();
    }
    if (s.env_steps < c.warmup_steps) {
      for (auto& a : s.act) a = uniform(s.rng);
    } else {
      s.td3.act(s.obs.data(), s.ro().rows(), s.act.data());
      for (auto& a : s.act)
        a = std::clamp(a + static_cast<float>(c.exploration_noise) * normal(s.rng), -1.0f, 1.0f);
    }
    const sim::StepResult r = s.ro().step(s.act.data());
    if (s.predictor && !r.non_finite) s.feedPredictor(*s.ro().feed(), true);
    // A diverged step keeps the rollout's observation: the terminal transition stores its own
    // observation as the next one (never bootstrapped, but NaN * 0 would still poison the
    // critic).
    std::copy(s.ro().observation().begin(), s.ro().observation().end(), s.next_obs.begin());
    finishStep(s.env().state(), r, s.ep, metrics);
  }
}

void Trainer::finishStep(const sim::AntState& next, const sim::StepResult& r, EpisodeStats& ep,
                         std::ostream& metrics) {
  State& s = *s_;
  const TrainConfig& c = config_;
  // Truncation bootstraps, termination does not (the termination penalty is Td3's, applied to
  // the terminal transitions of each batch).
  s.replay.addRows(s.ro().rows(), s.obs.data(), s.act.data(), static_cast<float>(r.reward),
                   s.next_obs.data(), r.terminated);
  s.obs.swap(s.next_obs);
  ++s.env_steps;
  if (s.env_steps > c.warmup_steps) {
    for (int u = 0; u < c.updates_per_step; ++u) {
      s.last_losses = s.td3.update(s.replay, s.rng);
      if (!std::isfinite(s.last_losses.critic))
        throw std::runtime_error(
            "the critic loss is not finite at env step " + std::to_string(s.env_steps) +
            ": learning diverged (check critic_lr, actor_lr and the rewards); the last "
            "checkpoint and policy in " +
            dir_ + " are the last finite ones");
      if (s.last_losses.actor_updated) s.last_actor_loss = s.last_losses.actor;
      // ~100-update moving average: one minibatch's loss is too noisy to watch.
      s.critic_loss_avg = std::isnan(s.critic_loss_avg)
                              ? s.last_losses.critic
                              : 0.99 * s.critic_loss_avg + 0.01 * s.last_losses.critic;
    }
    if (s.predictor && s.predictor->learningStep() && log_) {
      const bool async = s.predictor->asynchronous();
      *log_ << "[agsp_train] predictor (" << s.predictor->kind() << ") "
            << (async ? "handed over, next training started" : "trained") << " at " << s.env_steps
            << " steps: " << s.predictor->updates()
            << (async ? " updates in use" : " updates so far") << ", last loss "
            << s.predictor->lastLoss() << "\n";
    }
  }
  ep.ret += r.reward;
  ep.forward += r.forward;
  ep.healthy += r.healthy;
  ep.ctrl += r.ctrl;
  ep.contact += r.contact;

  if (r.terminated || r.truncated) {
    const double wall = s.wall();
    const double ep_wall = wall - ep.wall_start;
    char row[512];
    std::snprintf(row, sizeof(row), "%ld,%ld,%.6f,%d,%.6f,%.6f,%.6f,%.6f,%d,%.3f,%.1f\n", s.episode,
                  s.env_steps, ep.ret, next.step - ep.first_step, ep.forward, ep.healthy, ep.ctrl,
                  ep.contact, r.terminated ? 1 : 0, wall,
                  ep_wall > 0 ? (s.td3.criticUpdates() - ep.updates) / ep_wall : 0.0);
    metrics << row;
    metrics.flush();
    s.last_return = ep.ret;
    // The adaptive penalty: dual ascent on "terminated training episodes <= target" (a
    // Lagrange multiplier), so leaving the range costs what keeps it rare, from 0 if need be.
    if (c.termination_rate_target > 0 && s.env_steps > c.warmup_steps) {
      const double step = c.termination_penalty_lr *
                          ((r.terminated ? 1.0 : 0.0) - c.termination_rate_target);
      s.td3.setTerminationPenalty(std::max(0.0, s.td3.terminationPenalty() + step));
    }
    s.step_rate.add(wall, static_cast<double>(s.env_steps));
    if (log_) {
      const double rate = s.step_rate.rate();
      char eta[32] = "   --";
      if (rate > 0) std::snprintf(eta, sizeof(eta), "%5.1f", (c.steps - s.env_steps) / rate / 60.0);
      char line[256];
      std::snprintf(line, sizeof(line),
                    "[agsp_train] ep %5ld  steps %8ld/%ld  return %9.2f  len %4d  %-17s  %6.0f "
                    "steps/s  ETA %s min",
                    s.episode, s.env_steps, c.steps, ep.ret, next.step - ep.first_step,
                    r.terminated ? sim::endCauseName(r.cause) : "", rate, eta);
      *log_ << line;
      if (c.termination_rate_target > 0) *log_ << "  penalty " << s.td3.terminationPenalty();
      if (s.rollouts.size() > 1) *log_ << "  legs " << s.ro().env().legs().size();
      *log_ << std::endl;
    }
    ++s.episode;
    s.running = false;
  }
  if (s.env_steps % c.eval_interval == 0 || s.env_steps == c.steps) evaluateAndExport();
  if (s.env_steps % c.checkpoint_interval == 0 || s.env_steps == c.steps ||
      s.env_steps == s.stop_at)
    checkpoint();
}

void Trainer::addStep(int env_id, const sim::AntState& state, const double* dv,
                      const double* env_action, const sim::AntState& next, const double* next_dv,
                      const sim::StepResult& r) {
  State& s = *s_;
  if (finished())
    throw std::logic_error("Trainer::addStep: the run already has its " +
                           std::to_string(config_.steps) + " steps");
  if (!s.metrics_out) {
    s.metrics_out = std::make_unique<std::ofstream>(dir_ + "/metrics.csv", std::ios::app);
    s.step_rate.add(s.wall(), static_cast<double>(s.env_steps));
  }
  ExternalEnv& x = s.external[env_id];
  if (!x.rollout)
    x.rollout = std::make_unique<Rollout>(s.env_config, s.agent().kind(), s.predictor.get(),
                                          config_.agsp_seq_len, neighboursOf(config_));
  Rollout& ro = *x.rollout;
  // A new episode, or a gap (a dropped message, a restarted learner): start a fresh window there.
  if (!x.running || state.step != x.next_step || state.step == 0) {
    if (x.running && log_) {
      *log_ << "[agsp_learner] env " << env_id << ": expected step " << x.next_step << ", got "
            << state.step << ": counting a new episode from here\n";
    }
    x.ep = EpisodeStats{};
    x.ep.first_step = state.step;
    x.ep.wall_start = s.wall();
    x.ep.updates = s.td3.criticUpdates();
    x.running = true;
    ro.startExternal(state, dv);
    if (ro.feed()) s.feedPredictor(*ro.feed(), false);
  }
  ro.observeExternal(state, dv);  // what the modules saw at this state
  std::copy(ro.observation().begin(), ro.observation().end(), s.obs.begin());
  s.agent().fromEnv(env_action, s.act.data());
  for (float& a : s.act) a = std::clamp(a, -1.0f, 1.0f);
  x.next_step = next.step;
  ro.stepExternal(s.act.data(), next, next_dv, r.non_finite);
  if (ro.feed() && !r.non_finite) s.feedPredictor(*ro.feed(), true);
  // A diverged step's next state is no sample of the dynamics: its own observation (see run()).
  std::copy(ro.observation().begin(), ro.observation().end(), s.next_obs.begin());
  finishStep(next, r, x.ep, *s.metrics_out);
  if (r.terminated || r.truncated) x.running = false;
}

void Trainer::setInputCursor(std::int64_t position) { s_->input_cursor = position; }
std::int64_t Trainer::inputCursor() const {
  return s_->input_cursor >= 0 ? s_->input_cursor : s_->env_steps;
}
bool Trainer::finished() const { return s_->env_steps >= config_.steps; }
long Trainer::episodes() const { return s_->episode; }
double Trainer::lastReturn() const { return s_->last_return; }
double Trainer::lastEvalReturn() const { return s_->last_eval_return; }
double Trainer::lastCriticLoss() const { return s_->last_losses.critic; }
double Trainer::criticLossAverage() const { return s_->critic_loss_avg; }
double Trainer::lastActorLoss() const { return s_->last_actor_loss; }
std::int64_t Trainer::updates() const { return s_->td3.criticUpdates(); }
void Trainer::exportNow() { exportPolicy(dir_); }
void Trainer::checkpointNow() { checkpoint(); }

void Trainer::evaluateAndExport() {
  State& s = *s_;
  const AgentKind kind = s.agent().kind();
  const Td3& td3 = s.td3;
  const EvalResult e = evaluate(
      s.env_config, kind, [&td3](const float* o, int rows, float* out) { td3.act(o, rows, out); },
      config_.eval_episodes, evalSeed(config_.seed),
      {config_.success_threshold, s.predictor.get(), nullptr, {}, neighboursOf(config_)});
  char row[512];
  std::snprintf(row, sizeof(row),
                "%ld,%d,%.6f,%.6f,%.6f,%.6f,%.2f,%.4f,%.4f,%.6f,%.6f,%.6f,%.6f,%.6f,%.3f",
                s.env_steps, e.episodes, e.mean_return, e.std_return, e.min_return, e.max_return,
                e.mean_length, e.failure_rate, e.early_termination_rate, e.mean_forward_velocity,
                e.mean_forward, e.mean_healthy, e.mean_ctrl, e.mean_contact, s.wall());
  {
    std::ofstream eval(dir_ + "/eval.csv", std::ios::app);
    eval << row;
    if (s.eval_causes)
      eval << ',' << e.below_range << ',' << e.above_range << ',' << e.non_finite << ','
           << e.low_return;
    eval << '\n';
  }
  s.last_eval_return = e.mean_return;
  if (e.has_prediction) {
    const auto& p = e.prediction;
    const auto r2 = p.r2(), mae = p.mae();
    // With no step's |dV| large enough to score (a robot standing still), the normalized error
    // is undefined: nan, not a 0 that reads as a perfect prediction.
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const auto scored = [nan](const predictor::PredictionMetrics& m, double v) {
      return m.scoredSteps() ? v : nan;
    };
    const auto& z = e.zero_prediction;
    const auto& l = e.last_prediction;
    std::snprintf(
        row, sizeof(row),
        "%ld,%ld,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%ld\n",
        s.env_steps, static_cast<long>(p.steps()), scored(p, p.normalizedError()),
        scored(p, p.within30()), r2[0], r2[1], r2[2], mae[0], mae[1], mae[2],
        scored(z, z.normalizedError()), scored(z, z.within30()), z.meanR2(),
        scored(l, l.normalizedError()), scored(l, l.within30()), l.meanR2(),
        static_cast<long>(s.predictor->updates()));
    std::ofstream(dir_ + "/prediction.csv", std::ios::app) << row;
  }
  if (log_) {
    *log_ << "[agsp_train] eval at " << s.env_steps << " steps: mean return " << std::fixed
          << std::setprecision(1) << e.mean_return << " +- " << e.std_return << ", failure rate "
          << e.failure_rate << ", forward velocity " << std::setprecision(3)
          << e.mean_forward_velocity << " m/s\n"
          << std::defaultfloat << std::flush;
  }
  exportPolicy(dir_);
  // TD3 can fall off late in a run: keep the best-evaluated policy too (run_dir/best/). Compared
  // as eval.csv holds it (%.6f), the value a resumed run rebuilds the best from: both decide alike.
  char shown[64];
  std::snprintf(shown, sizeof(shown), "%.6f", e.mean_return);
  const double mean_return = std::strtod(shown, nullptr);
  if (mean_return > s.best_eval_return) {
    s.best_eval_return = mean_return;
    fs::create_directories(dir_ + "/best");
    exportPolicy(dir_ + "/best");
    files::writeFileAtomically(dir_ + "/best/config.yaml", toYaml(config_));
  }
}

void Trainer::exportPolicy(const std::string& dir) {
  State& s = *s_;
  requireFiniteWeights("export");
  s.td3.exportActor(dir + "/policy.pt");
  std::vector<double> angles, signs;
  for (const auto& leg : s.home().env().legs()) {
    angles.push_back(leg.angle_deg);
    signs.push_back(leg.knee_sign);
  }
  std::vector<double> hidden(config_.hidden.begin(), config_.hidden.end());
  std::ostringstream j;
  j << "{\n  \"format\": \"agsp_policy\",\n  \"version\": 1,\n  \"method\": \"" << config_.method
    << "\",\n  \"legs\": " << config_.legs << ",\n  \"obs_dim\": " << s.agent().obsDim()
    << ",\n  \"act_dim\": " << s.agent().actDim() << ",\n  \"hidden\": " << jsonList(hidden)
    << ",\n  \"activation\": \"relu\",\n  \"output\": \"tanh\",\n  \"weights\": \"policy.pt\""
    << ",\n  \"weights_fnv1a\": \""
    << leg_controller::checksumHex(leg_controller::fileChecksum(dir + "/policy.pt")) << "\""
    << ",\n  \"obs_layout\": {\"body\": 11, \"per_leg\": 4, \"legs_observed\": "
    << (s.agent().kind() == AgentKind::kModules ? s.agent().view().legsObserved() : config_.legs)
    << ", \"prediction\": " << (s.agent().kind() == AgentKind::kModules ? 3 : 0)
    << ", \"body_fields\": \"z, mount-frame quaternion wxyz, world linear velocity, mount-frame "
       "angular velocity\""
    << ", \"leg_fields\": \"hip angle, knee angle * knee_sign, hip velocity, knee velocity * "
       "knee_sign\""
    << ", \"leg_order\": \""
    << (s.agent().kind() != AgentKind::kModules ? "legs 0..N-1"
        : neighboursOf(config_) > 0
            ? "own leg first, then the neighbours clockwise, then counter-clockwise"
            : "own leg first, then clockwise")
    << "\"},\n  \"leg_angles_deg\": " << jsonList(angles)
    << ",\n  \"knee_sign\": " << jsonList(signs) << ",\n  \"ctrl_cost_mode\": \""
    << config_.ctrl_cost_mode << "\",\n  \"env_steps\": " << s.env_steps
    << ",\n  \"seed\": " << config_.seed;
  if (!config_.train_legs.empty()) {  // trained on a mix of bodies
    const std::vector<double> bodies(config_.train_legs.begin(), config_.train_legs.end());
    j << ",\n  \"trained_legs\": " << jsonList(bodies);
  }
  // Written for the local view only: full-view exports stay as they were (readers default).
  if (neighboursOf(config_) > 0)
    j << ",\n  \"module_view\": \"local\",\n  \"neighbours\": " << neighboursOf(config_);
  if (s.predictor) j << ",\n  \"predictor\": " << s.predictor->exportTo(dir);
  j << "\n}\n";
  // policy.json is the commit point: the weights it names were synced (data and rename) by
  // their own atomic writes before it, so after a power loss it never points at an empty or
  // older file.
  files::writeFileAtomically(dir + "/policy.json", j.str());
}

void Trainer::requireFiniteWeights(const char* what) const {
  if (!s_->td3.finite())
    throw std::runtime_error(std::string("refusing to ") + what + " at env step " +
                             std::to_string(s_->env_steps) +
                             ": the TD3 weights are not finite (learning diverged); the last "
                             "checkpoint and policy in " +
                             dir_ + " are the last finite ones");
}

void Trainer::checkpoint() {
  State& s = *s_;
  requireFiniteWeights("checkpoint");
  const std::string path = dir_ + "/checkpoint.bin", tmp = path + ".tmp";
  std::ofstream o(tmp, std::ios::binary | std::ios::trunc);
  binary::put(o, kCheckpointMagic);
  binary::put(o, kCheckpointVersion);
  TrainConfig no_steps = config_;
  no_steps.steps = 0;
  putString(o, toYaml(no_steps));
  binary::put(o, s.env_steps);
  binary::put(o, s.episode);
  binary::put(o, static_cast<std::uint8_t>(s.running));
  binary::put(o, static_cast<std::uint32_t>(s.body));  // version 10: before what depends on it
  for (double v : {s.ep.ret, s.ep.forward, s.ep.healthy, s.ep.ctrl, s.ep.contact,
                   s.ep.wall_start - s.wall()}) {
    binary::put(o, v);
  }
  binary::put(o, s.ep.updates);
  binary::put(o, s.wall());
  std::ostringstream rng;
  rng << s.rng;
  putString(o, rng.str());
  const auto snap = s.env().snapshot();
  putString(o, std::string(snap.begin(), snap.end()));
  // The sizes recorded here must be on disk before the checkpoint that refers to them (else a
  // power loss leaves CSVs shorter than their checkpoint, which resume refuses).
  std::vector<std::string> written = {"/metrics.csv", "/eval.csv"};
  if (s.predictor) written.push_back("/prediction.csv");
  for (const auto& f : written) files::syncPath(dir_ + f);
  binary::put(o, static_cast<std::uint64_t>(fs::file_size(dir_ + "/metrics.csv")));
  binary::put(o, static_cast<std::uint64_t>(fs::file_size(dir_ + "/eval.csv")));
  s.td3.save(o);
  s.replay.save(o);
  binary::put(o, static_cast<std::uint8_t>(s.predictor ? 1 : 0));
  if (s.predictor) {
    s.predictor->save(o);
    s.ro().feed()->save(o);
    binary::put(o, static_cast<std::uint64_t>(fs::file_size(dir_ + "/prediction.csv")));
  }
  // Saved, not recomputed on resume: at a schedule point its dV came from the predictor before
  // that step's training (or hand-over), which the loaded predictor no longer is.
  binary::put(o, static_cast<std::uint64_t>(s.obs.size()));
  binary::putArray(o, s.obs.data(), s.obs.size());
  binary::put(o, s.input_cursor);
  // Version 5: the current prediction (the one in the observation's dV slots).
  static constexpr double kNoPrediction[3] = {0, 0, 0};
  const double* dv = s.ro().prediction() ? s.ro().prediction() : kNoPrediction;
  for (int k = 0; k < 3; ++k) binary::put(o, dv[k]);
  binary::put(o, s.td3.terminationPenalty());  // version 7
  binary::put(o, kCheckpointMagic);  // trailer: a truncated file is detected
  o.flush();
  if (!o) writeFailed(o, tmp, path);
  // Version 4's checksum (leg_controller::fileChecksum, FNV-1a): a byte damaged after writing
  // (disk, copy) is refused instead of resuming with, e.g., a changed replay buffer.
  binary::put(o, leg_controller::fileChecksum(tmp, static_cast<std::uint64_t>(o.tellp())));
  commitFile(o, tmp, path);  // atomic: the old checkpoint stays valid until this point
}

// A function-try-block: a damaged field that a parser refused (not a runtime_error) is
// reported as a corrupt checkpoint.
Trainer::CheckpointSizes Trainer::readState(const std::string& path, const TrainConfig& config,
                                            State& s) try {
  std::ifstream in(path, std::ios::binary);
  std::uint32_t magic = 0, version = 0;
  binary::get(in, magic);
  binary::get(in, version);
  if (in && magic == __builtin_bswap32(kCheckpointMagic))
    throw std::runtime_error(path + " was written on a machine of the other byte order");
  if (!in || magic != kCheckpointMagic)
    throw std::runtime_error(path + " is not an agsp_train checkpoint");
  if (version < 1 || version > kCheckpointVersion)
    throw std::runtime_error(path + ": unsupported checkpoint version");
  if (version >= 4) {  // before any field is trusted
    const std::uint64_t size = fs::file_size(path);
    std::uint64_t stored = 0;
    std::ifstream tail(path, std::ios::binary);
    if (size < 2 * sizeof(std::uint32_t) + sizeof(stored) ||
        !tail.seekg(static_cast<std::streamoff>(size - sizeof(stored))) ||
        !tail.read(reinterpret_cast<char*>(&stored), sizeof(stored)) ||
        stored != leg_controller::fileChecksum(path, size - sizeof(stored)))
      throw std::runtime_error(
          path + " is corrupt (checksum mismatch: damaged or cut after it was written)");
  }
  TrainConfig no_steps = config;
  no_steps.steps = 0;
  // Compare as configs, not text: keys added to TrainConfig later take their defaults.
  const std::string saved_text = getString(in);
  TrainConfig saved_config;
  applyYamlString(saved_text, path, &saved_config);
  const std::string saved = toYaml(saved_config);
  if (saved != toYaml(no_steps)) {
    std::string keys;
    for (const auto& k : differingKeys(saved_config, no_steps)) keys += "\n  " + k;
    throw std::runtime_error(path +
                             " was written with another config (only 'steps' may change on "
                             "--resume); these keys differ (checkpoint vs now):" +
                             keys);
  }
  binary::get(in, s.env_steps);
  binary::get(in, s.episode);
  std::uint8_t running = 0;
  binary::get(in, running);
  s.running = running != 0;
  if (version >= 10) {  // the episode's body: its env, window and observation follow
    std::uint32_t body = 0;
    binary::get(in, body);
    if (!in || body >= s.rollouts.size())
      throw std::runtime_error(path + ": episode body " + std::to_string(body) +
                               " out of range (corrupt checkpoint)");
    s.setBody(body);
  }
  double ep_wall_offset = 0;
  for (double* v :
       {&s.ep.ret, &s.ep.forward, &s.ep.healthy, &s.ep.ctrl, &s.ep.contact, &ep_wall_offset})
    binary::get(in, *v);
  binary::get(in, s.ep.updates);
  binary::get(in, s.wall_before);
  s.ep.wall_start = s.wall_before + ep_wall_offset;
  std::istringstream rng(getString(in));
  rng >> s.rng;
  const std::string snap = getString(in);
  CheckpointSizes sizes;
  binary::get(in, sizes.metrics);
  binary::get(in, sizes.eval);
  if (!in) throw std::runtime_error(path + " is truncated");
  s.td3.load(in);
  s.replay.load(in);
  std::uint8_t has_predictor = 0;
  if (version >= 2) binary::get(in, has_predictor);
  if ((has_predictor != 0) != (s.predictor != nullptr))
    throw std::runtime_error(path + ": predictor state mismatch");
  if (s.predictor) {
    s.predictor->load(in);
    s.ro().feed()->load(in);
    binary::get(in, sizes.prediction);
  }
  std::vector<float> obs;
  if (version >= 3) {
    std::uint64_t n = 0;
    binary::get(in, n);
    if (!in || n != s.obs.size())
      throw std::runtime_error(path + ": observation size mismatch (corrupt checkpoint)");
    obs.resize(n);
    binary::getArray(in, obs.data(), n);
    binary::get(in, s.input_cursor);
  }
  double dv[3] = {0, 0, 0};
  if (version >= 5)
    for (double& v : dv) binary::get(in, v);
  if (version == 6 || version == 7) {  // run()'s and each external env's n-step queue
    const auto rows = static_cast<std::size_t>(s.ro().rows());
    skipEmptyNStepQueue(in, rows * s.replay.obsDim(), path);
    std::uint32_t externals = 0;
    binary::get(in, externals);
    for (std::uint32_t k = 0; in && k < externals; ++k) {
      std::int32_t id = 0;
      std::uint8_t has_queue = 0;
      binary::get(in, id);
      binary::get(in, has_queue);
      if (!in) throw std::runtime_error(path + ": external env list is corrupt");
      if (has_queue) skipEmptyNStepQueue(in, rows * s.replay.obsDim(), path);
    }
  }
  if (version >= 7) {
    double penalty = 0;
    binary::get(in, penalty);
    // Td3 refuses a negative or non-finite value; the function-try-block names the file.
    if (in) s.td3.setTerminationPenalty(penalty);
  }
  if (version == 9 || version == 10) {  // the removed ceiling cost: off in every run that loads
    double weight = 0;
    std::int64_t above = 0;
    binary::get(in, weight);
    binary::get(in, above);
    if (in && weight != 0)
      throw std::runtime_error(path + ": written with a ceiling cost of " + std::to_string(weight) +
                               " (a removed feature)");
  }
  binary::get(in, magic);
  if (!in || magic != kCheckpointMagic)
    throw std::runtime_error(path + " is truncated (no trailer)");
  if (s.running) {
    s.env().restore(std::vector<char>(snap.begin(), snap.end()));
    if (version >= 3) {
      // Exact: the saved prediction (version 5) is the one in the observation's dV slots.
      s.ro().restoreObservation(obs, dv);
      s.obs = std::move(obs);
    } else {  // older checkpoints: exact unless they fall on a schedule point
      s.ro().refresh();
      s.obs = s.ro().observation();
    }
  }
  return sizes;
} catch (const std::runtime_error&) {
  throw;
} catch (const std::exception& e) {
  throw std::runtime_error(path + " is corrupt: " + e.what());
}

void Trainer::loadCheckpoint(const std::string& path) {
  State& s = *s_;
  const CheckpointSizes sizes = readState(path, config_, s);
  // Rows written after the checkpoint are replayed by the resumed run: drop them.
  std::vector<std::pair<std::string, std::uint64_t>> files{{"/metrics.csv", sizes.metrics},
                                                           {"/eval.csv", sizes.eval}};
  if (s.predictor) files.emplace_back("/prediction.csv", sizes.prediction);
  // Every file is checked before any is cut: a refused resume leaves them all as they were.
  for (const auto& [file, size] : files) {
    if (!fs::exists(dir_ + file) || fs::file_size(dir_ + file) < size) {
      throw std::runtime_error(dir_ + file +
                               " is shorter than at the checkpoint; cannot resume consistently");
    }
  }
  // The best evaluation so far (what best/ holds) follows from the eval.csv rows the
  // checkpoint counts; a damaged row is named before any file is cut.
  {
    std::ifstream evals(dir_ + "/eval.csv");
    std::string line;
    std::getline(evals, line);
    s.eval_causes = line + "\n" != kEvalHeaderWithoutCauses;
    std::uint64_t offset = line.size() + 1;
    int number = 1;
    while (offset < sizes.eval && std::getline(evals, line)) {
      ++number;
      offset += line.size() + 1;
      const auto a = line.find(','), b = a == std::string::npos ? a : line.find(',', a + 1);
      char* end = nullptr;
      const double v = b == std::string::npos ? 0.0 : std::strtod(line.c_str() + b + 1, &end);
      if (b == std::string::npos || end == line.c_str() + b + 1 || !std::isfinite(v))
        throw std::runtime_error(dir_ + "/eval.csv line " + std::to_string(number) +
                                 " is damaged (no mean_return in its third field): '" +
                                 line.substr(0, 80) + "'; repair or remove the row to resume");
      s.best_eval_return = std::max(s.best_eval_return, v);
    }
  }
  for (const auto& [file, size] : files) fs::resize_file(dir_ + file, size);
  s.t0 = std::chrono::steady_clock::now();
  if (log_)
    *log_ << "[agsp_train] resumed " << dir_ << " at " << s.env_steps << " env steps (episode "
          << s.episode << ")\n";
}

}  // namespace agsp::learner
