#include "agsp_learner/predictor_refine.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>

#include "agsp_learner/env_adapter.h"
#include "agsp_learner/global_predictor.h"
#include "agsp_learner/predictor_feed.h"
#include "agsp_learner/trainer.h"
#include "agsp_leg_controller/policy_runtime.h"
#include "agsp_predictor/agsp_model.h"
#include "agsp_sim/ant_env.h"
#include "agsp_sim/ant_model.h"

namespace agsp::learner {
namespace fs = std::filesystem;

PairSet collectPairs(leg_controller::PolicyRuntime& policy, const PairRollout& rollout,
                     const GlobalPredictor* run_predictor) {
  if (rollout.oracle_action && rollout.provisional_action)
    throw std::invalid_argument(
        "collectPairs: oracle_action and provisional_action exclude each other");
  if (rollout.provisional_passes < 1 ||
      (rollout.provisional_passes > 1 && !(rollout.provisional_action && run_predictor)))
    throw std::invalid_argument(
        "collectPairs: provisional_passes " + std::to_string(rollout.provisional_passes) +
        ": expected >= 1, and more than 1 only with provisional_action and a run predictor");
  const auto& info = policy.info();
  sim::AntEnvConfig cfg = rollout.env;
  cfg.model.legs = info.legs;
  sim::AntEnv env(cfg);
  AgentInterface agent(env.legs(), agentKindOf(info.method));
  PredictorFeed feed(agent.view(), rollout.seq_len, rollout.foot_force, rollout.provisional_action);
  std::unique_ptr<PredictorFeed> run_feed;
  if (run_predictor) run_feed = std::make_unique<PredictorFeed>(agent.view(), run_predictor->config());
  float dv[3] = {0, 0, 0};
  double dvd[3] = {0, 0, 0};
  std::vector<float> obs(agent.rows() * agent.obsDim()), act(agent.rows() * agent.actDim()),
      legs(2 * info.legs);
  std::vector<double> env_action(env.actionDim());
  std::mt19937_64 rng(rollout.seed);
  std::normal_distribution<float> g(0.0f, 1.0f);
  const float noise = static_cast<float>(rollout.noise);
  const int na = agent.view().envActionDim();
  const bool provisional = rollout.provisional_action || (run_feed && run_feed->provisional());
  ProvisionalAction prov(agent);
  const ProvisionalAction::Act deterministic = [&policy](const float* o, int rows, float* out) {
    policy.act(o, rows, out);
  };
  // Between the passes the driving predictor predicts from its own window with the pass's action
  // (without provisional slots of its own it predicts what the policy will see).
  ProvisionalAction::Predict drive;
  if (run_feed) drive = predictThrough(*run_feed, *run_predictor);
  const float* prov_legs = nullptr;
  double gap_sum = 0;
  PairSet d;
  const auto budget_left = [&] {
    return rollout.max_env_steps <= 0 || d.env_steps < rollout.max_env_steps;
  };
  for (int e = 0; e < rollout.episodes && budget_left(); ++e) {
    d.episode_start.push_back(d.rows());
    env.reset(rollout.seed + static_cast<std::uint64_t>(e));
    feed.start(env.state());
    if (run_feed) run_feed->start(env.state());
    for (double& v : dvd) v = 0.0;  // the previous step's prediction: none yet
    while (!env.done() && budget_left()) {
      if (provisional) {
        prov_legs = prov.compute(env.state(), run_feed ? dvd : nullptr, deterministic,
                                 rollout.provisional_passes, drive);
        if (feed.provisional()) feed.setProvisional(prov_legs);
        if (run_feed && run_feed->provisional()) run_feed->setProvisional(prov_legs);
      }
      if (run_feed) {
        run_predictor->predictWorld(*run_feed, dv);
        for (int k = 0; k < 3; ++k) dvd[k] = dv[k];
      }
      agent.observe(env.state(), run_feed ? dvd : nullptr, obs.data());
      policy.act(obs.data(), agent.rows(), act.data());
      for (auto& a : act) a = std::clamp(a + noise * g(rng), -1.0f, 1.0f);
      agent.toEnv(act.data(), env_action.data());
      ++d.env_steps;
      // A diverged step (MuJoCo reset the state) has no true dV: not a pair, as in training.
      if (env.step(env_action).non_finite) break;
      agent.view().envToLegActions(env_action.data(), legs.data());
      if (rollout.provisional_action)
        for (int i = 0; i < na; ++i) gap_sum += std::abs(prov_legs[i] - legs[i]);
      // toWorld before advance uses step t's yaw: recover it from a unit x vector.
      const float ex[3] = {1, 0, 0};
      float r[3];
      feed.toWorld(ex, r);
      feed.advance(legs.data(), env.state());
      if (run_feed) {
        run_feed->advance(legs.data(), env.state());
        d.run_pred.insert(d.run_pred.end(), dv, dv + 3);
      }
      const std::size_t row = d.windows.size();
      d.windows.insert(d.windows.end(), feed.lastWindow().begin(), feed.lastWindow().end());
      if (rollout.oracle_action) {
        // Token j of the window gets the action slots of token j+1 (its own step's action);
        // the last token gets a_t, which the feed just put into its newest token.
        const int td = feed.tokenDim(), seq = feed.windowSize() / td;
        float* w = &d.windows[row];
        for (int j = 0; j + 1 < seq; ++j) std::copy_n(w + (j + 1) * td + td - na, na, w + j * td + td - na);
        std::copy_n(feed.currentToken() + td - na, na, w + (seq - 1) * td + td - na);
      }
      d.targets.insert(d.targets.end(), feed.lastTarget(), feed.lastTarget() + 3);
      d.world.insert(d.world.end(), feed.lastTargetWorld(), feed.lastTargetWorld() + 3);
      d.yaw_cs.push_back(r[0]);
      d.yaw_cs.push_back(r[1]);
    }
  }
  if (rollout.provisional_action && d.rows() > 0)
    d.provisional_gap = gap_sum / (double(d.rows()) * na);
  return d;
}

namespace {

// Mean squared error of the predictor on the pairs, (m/s)^2 per component.
double meanSquaredError(const GlobalPredictor& p, const PairSet& d) {
  const std::size_t w = d.windows.size() / static_cast<std::size_t>(d.rows());
  double sum = 0.0;
  float out[3];
  for (int i = 0; i < d.rows(); ++i) {
    p.predict(&d.windows[static_cast<std::size_t>(i) * w], out);
    for (int k = 0; k < 3; ++k) {
      const double e = out[k] - d.targets[3 * static_cast<std::size_t>(i) + k];
      sum += e * e;
    }
  }
  return sum / (3.0 * d.rows());
}

std::string jsonEscaped(const std::string& s) {
  std::string o;
  for (const char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A new run is written to a missing or empty directory only: a run is never overwritten.
void checkOutputDir(const std::string& out_dir, const char* tool) {
  if (fs::exists(out_dir) && (!fs::is_directory(out_dir) || !fs::is_empty(out_dir)))
    throw std::invalid_argument(
        std::string(tool) + ": the output '" + out_dir +
        "' exists and is not an empty directory (the run is never overwritten)");
}

// The policy file a run's policy.json names: a plain name in the run (it is copied by name).
std::string policyWeightsName(const std::string& run_dir, const std::string& policy_json) {
  const std::string weights = YAML::Load(policy_json)["weights"].as<std::string>("policy.pt");
  if (!isFileNameInRun(weights))
    throw std::runtime_error(run_dir + "/policy.json: weights must name a file in the run, got '" +
                             weights + "'");
  return weights;
}

// The token size of a run's predictor (its legs and its config's token fields).
int runTokenDim(int legs, const TrainConfig& config) {
  sim::AntEnvConfig probe_cfg;
  probe_cfg.model.legs = legs;
  const sim::AntEnv probe(probe_cfg);
  const AgentInterface agent(probe.legs(), AgentKind::kModules);
  return PredictorFeed(agent.view(), config).tokenDim();
}

// Writes a complete run to out_dir: run_dir's policy weights and config.yaml (or config_text),
// and its policy.json with the predictor line replaced by `predictor`'s export and the record
// "refined": {"from": from, <record_fields>} (on the same line, so refining a refined run
// replaces the older record). Everything goes to a staging directory renamed at the end, so a
// failure leaves no half run.
void writeRunWithPredictor(const std::string& run_dir, const std::string& out_dir,
                           const GlobalPredictor& predictor, const std::string& from,
                           const std::string& record_fields, const std::string& config_text = "") {
  const std::string policy_json = readFile(run_dir + "/policy.json");
  const std::string config_yaml =
      config_text.empty() ? readFile(run_dir + "/config.yaml") : config_text;
  const std::string weights = policyWeightsName(run_dir, policy_json);
  const std::string key = "\n  \"predictor\": ";
  const std::size_t at = policy_json.find(key);
  const std::size_t end = at == std::string::npos ? at : policy_json.find('\n', at + key.size());
  if (end == std::string::npos)
    throw std::runtime_error(run_dir + "/policy.json: no predictor line in the trainer's format");
  const std::string staging = out_dir + ".partial";
  fs::remove_all(staging);
  fs::create_directories(staging);
  fs::copy_file(run_dir + "/" + weights, staging + "/" + weights);
  writeAtomically(staging + "/config.yaml", config_yaml);
  std::ostringstream block;
  block << key << predictor.exportTo(staging) << ", \"refined\": {\"from\": \"" << jsonEscaped(from)
        << "\", " << record_fields << "}" << (policy_json[end - 1] == ',' ? "," : "");
  std::string out_json = policy_json;
  out_json.replace(at, end - at, block.str());
  writeAtomically(staging + "/policy.json", out_json);
  if (fs::exists(out_dir)) fs::remove(out_dir);  // empty (checked by the caller)
  fs::rename(staging, out_dir);
}

// The batch draws' seed: seed + 1 unless the options set one.
std::uint64_t drawSeed(const RefineOptions& options) {
  return options.draw_seed >= 0 ? static_cast<std::uint64_t>(options.draw_seed) : options.seed + 1;
}

}  // namespace

std::string refineRecordFields(const RefineReport& r, const RefineOptions& options) {
  std::ostringstream o;
  o << "\"episodes\": " << r.episodes << ", \"env_steps\": " << r.env_steps
    << ", \"max_env_steps\": " << options.max_env_steps << ", \"pairs\": " << r.pairs
    << ", \"buffer_pairs\": " << r.buffer_pairs << ", \"noise\": " << options.noise
    << ", \"seed\": " << options.seed << ", \"draw_seed\": " << drawSeed(options)
    << ", \"run_updates\": " << r.run_updates << ", \"updates\": " << r.updates
    << ", \"lr\": " << r.lr << ", \"batch\": " << r.batch << ", \"swa_from\": " << options.swa_from
    << ", \"swa_every\": " << options.swa_every << ", \"swa_snapshots\": " << r.swa_snapshots
    << ", \"provisional_action\": " << (options.provisional_action ? "true" : "false")
    << ", \"provisional_passes\": " << r.provisional_passes
    << ", \"mirror\": " << (options.mirror ? "true" : "false")
    << ", \"mirrored_pairs\": " << r.mirrored_pairs << ", \"mse_before\": " << r.loss_before
    << ", \"mse_after\": " << r.loss_after;
  return o.str();
}

std::string refineSummaryJson(const std::string& run_dir, const std::string& out_dir,
                              const RefineReport& report, const RefineOptions& options) {
  return "{\"run\": \"" + jsonEscaped(run_dir) + "\", \"out\": \"" + jsonEscaped(out_dir) + "\", " +
         refineRecordFields(report, options) + "}";
}

RefineReport refinePredictor(const std::string& run_dir, const std::string& out_dir,
                             const RefineOptions& options) {
  if (options.episodes < 0 || options.buffer_pairs < 0 || options.updates < 0 ||
      !(options.noise >= 0) || options.max_env_steps < 0 || !(options.lr >= 0) ||
      !std::isfinite(options.lr) || options.batch < 0 || options.draw_seed < -1 ||
      options.provisional_passes < 0 || options.provisional_passes > 10)
    throw std::invalid_argument(
        "refine: episodes >= 0, buffer_pairs >= 0, updates >= 0, noise >= 0, max_env_steps >= 0, "
        "lr >= 0 (0: the run's), batch >= 0 (0: the run's), draw_seed >= -1 (-1: seed + 1) and "
        "provisional_passes in [0, 10] (0: the run's) are needed");
  predictor::TailAverage tail;
  tail.from = options.swa_from;
  tail.every = options.swa_every;
  tail.check(options.updates);  // before the rollouts, not after them
  if (options.episodes == 0 && options.buffer_pairs == 0)
    throw std::invalid_argument(
        "refine: no pairs to train on (episodes and buffer_pairs are both 0)");
  if (options.provisional_action && (options.buffer_pairs > 0 || options.episodes == 0))
    throw std::invalid_argument(
        "refine: the provisional action needs rollouts and no buffer pairs (the training's pairs "
        "have no provisional-action slots)");
  checkOutputDir(out_dir, "refine");
  leg_controller::PolicyRuntime policy(run_dir);
  if (policy.info().method != "agsp")
    throw std::invalid_argument("refine: " + run_dir + " is a " + policy.info().method +
                                " run; only agsp runs have a predictor");
  const TrainConfig config = loadRunConfig(run_dir);
  if (config.predictor != "agsp")
    throw std::invalid_argument("refine: " + run_dir + " predicts with '" + config.predictor +
                                "'; only the transformer (predictor: agsp) trains by updates");
  const int token_dim = runTokenDim(policy.info().legs, config);
  // Two copies: the run's predictor drives the rollouts (the gait the policy was trained
  // with), the other is trained on them.
  const auto driver = GlobalPredictor::fromRun(run_dir, config, token_dim);
  TrainConfig refine_config = config;  // only the step size and batch may differ
  if (options.lr > 0) refine_config.agsp_lr = options.lr;
  if (options.batch > 0) refine_config.agsp_batch = options.batch;
  auto refined = GlobalPredictor::fromRun(run_dir, refine_config, token_dim);
  if (!driver->ready()) throw std::invalid_argument("refine: " + run_dir + "'s predictor was never trained");
  if (options.provisional_action) {
    if (config.agsp_provisional_action)
      throw std::invalid_argument("refine: " + run_dir +
                                  "'s predictor already has the provisional action");
    refined->widenToProvisionalAction(2 * policy.info().legs);
  }
  const int passes =
      options.provisional_passes > 0 ? options.provisional_passes : config.agsp_provisional_passes;
  if (passes != config.agsp_provisional_passes && !refined->config().agsp_provisional_action)
    throw std::invalid_argument(
        "refine: provisional passes need the provisional action (--provisional-action, or a run "
        "refined with it)");
  const std::string policy_json = readFile(run_dir + "/policy.json");
  const YAML::Node policy_node = YAML::Load(policy_json);
  policyWeightsName(run_dir, policy_json);  // checked before the rollouts, not after them

  // The training's own newest pairs first (older than any rollout), then the rollouts'.
  PairSet pairs;
  if (options.buffer_pairs > 0) {
    long at_steps = 0;
    Trainer::checkpointPairs(run_dir, options.buffer_pairs, &pairs.windows, &pairs.targets,
                             &at_steps);
    if (at_steps != policy.info().env_steps)
      throw std::runtime_error("refine: " + run_dir + "/checkpoint.bin is at " +
                               std::to_string(at_steps) + " env steps but the exported policy at " +
                               std::to_string(policy.info().env_steps) +
                               " (its pairs would not be the exported predictor's)");
  }
  const long buffer_rows = pairs.rows();
  sim::AntEnvConfig rollout_env = envConfig(config);  // the run's own episode length
  rollout_env.model.legs = policy.info().legs;
  if (options.episodes > 0) {
    PairRollout rollout;
    rollout.env = rollout_env;
    rollout.episodes = options.episodes;
    rollout.max_env_steps = options.max_env_steps;
    rollout.seed = 1000000 + 10000 * options.seed;
    rollout.noise = options.noise;
    rollout.seq_len = config.agsp_seq_len;
    rollout.foot_force = config.agsp_foot_force;
    rollout.provisional_action = refined->config().agsp_provisional_action;
    rollout.provisional_passes = passes;
    const PairSet rolled = collectPairs(policy, rollout, driver.get());
    pairs.windows.insert(pairs.windows.end(), rolled.windows.begin(), rolled.windows.end());
    pairs.targets.insert(pairs.targets.end(), rolled.targets.begin(), rolled.targets.end());
    pairs.episode_start = rolled.episode_start;
    pairs.env_steps = rolled.env_steps;
  }
  if (pairs.rows() < 1)
    throw std::runtime_error("refine: no pairs (the rollouts and the buffer gave none)");

  RefineReport r;
  r.provisional_passes = passes;
  r.episodes = static_cast<int>(pairs.episode_start.size());  // fewer if max_env_steps cut them
  r.updates = options.updates;
  r.lr = refine_config.agsp_lr;
  r.batch = refine_config.agsp_batch;
  r.pairs = pairs.rows();
  r.buffer_pairs = buffer_rows;
  r.env_steps = pairs.env_steps;
  // An imported model counts its updates from 0: the run's count is in its policy.json.
  const YAML::Node recorded = policy_node["predictor"]["updates"];
  r.run_updates = recorded ? recorded.as<std::int64_t>() : -1;
  r.loss_before = meanSquaredError(*refined, pairs);
  if (options.mirror) {
    std::vector<float> windows = pairs.windows, targets = pairs.targets;
    const leg_controller::ModuleView view = makeModuleView(sim::legLayout(rollout_env.model));
    TokenMirror(view, config.agsp_foot_force, refined->config().agsp_provisional_action)
        .appendMirrored(&windows, &targets);
    r.mirrored_pairs = pairs.rows();
    refined->refine(windows.data(), targets.data(), static_cast<int>(targets.size() / 3),
                    options.updates, drawSeed(options), tail);
  } else {
    refined->refine(pairs.windows.data(), pairs.targets.data(), pairs.rows(), options.updates,
                    drawSeed(options), tail);
  }
  r.swa_snapshots = tail.snapshots(options.updates);
  r.loss_after = meanSquaredError(*refined, pairs);

  TrainConfig out_config = config;
  out_config.agsp_provisional_action = refined->config().agsp_provisional_action;
  out_config.agsp_provisional_passes = passes;
  const bool new_config = options.provisional_action || passes != config.agsp_provisional_passes;
  writeRunWithPredictor(run_dir, out_dir, *refined, run_dir, refineRecordFields(r, options),
                        new_config ? toYaml(out_config) : "");
  return r;
}

std::string averageRecordFields(const AverageReport& a) {
  std::ostringstream o;
  o << "\"episodes\": " << a.episodes << ", \"env_steps\": " << a.env_steps
    << ", \"max_env_steps\": " << a.max_env_steps << ", \"pairs\": " << a.pairs
    << ", \"buffer_pairs\": " << a.buffer_pairs << ", \"noise\": " << a.noise
    << ", \"seed\": " << a.seed << ", \"mirror\": " << (a.mirror ? "true" : "false")
    << ", \"run_updates\": " << a.run_updates << ", \"updates\": " << a.updates << ", \""
    << (a.ensemble ? "ensemble_of" : "average_of") << "\": [";
  for (std::size_t i = 0; i < a.members.size(); ++i)
    o << (i ? ", " : "") << "\"" << jsonEscaped(a.members[i]) << "\"";
  o << "]";
  return o.str();
}

std::string averageSummaryJson(const std::string& out_dir, const AverageReport& a) {
  return "{\"run\": \"" + jsonEscaped(a.from) + "\", \"out\": \"" + jsonEscaped(out_dir) + "\", " +
         averageRecordFields(a) + "}";
}

namespace {

// averageRefinements (a weight average) or ensembleRefinements (an output ensemble): the same
// checks that the members refined one run on the same pairs.
AverageReport combineRefinements(const std::vector<std::string>& members,
                                 const std::string& out_dir, bool ensemble) {
  const std::string tool = ensemble ? "ensemble" : "average";
  if (members.size() < 2)
    throw std::invalid_argument(tool + ": at least two refined runs are needed");
  checkOutputDir(out_dir, tool.c_str());
  // A member listed twice would weigh double without saying so.
  const auto canonical = [](const std::string& dir) {
    fs::path p = fs::weakly_canonical(dir);
    return p.has_filename() ? p : p.parent_path();  // "run/" is "run"
  };
  for (std::size_t i = 0; i < members.size(); ++i)
    for (std::size_t k = 0; k < i; ++k)
      if (canonical(members[i]) == canonical(members[k]))
        throw std::invalid_argument(tool + ": " + members[i] + " is listed twice");
  const std::string& first = members.front();
  const TrainConfig config = loadRunConfig(first);
  if (config.predictor != "agsp")
    throw std::invalid_argument(tool + ": " + first + " predicts with '" + config.predictor +
                                "'; only transformer predictors are combined");
  const std::string policy_json = readFile(first + "/policy.json");
  const std::string weights = policyWeightsName(first, policy_json);
  const std::string policy_weights = readFile(first + "/" + weights);
  const int legs = YAML::Load(policy_json)["legs"].as<int>(0);
  const int token_dim = runTokenDim(legs, config);

  // What makes the members refinements on the same pairs; updates, lr and batch may differ.
  static const char* const kShared[] = {"from",        "episodes",     "env_steps", "max_env_steps",
                                        "pairs",       "buffer_pairs", "noise",     "seed",
                                        "run_updates", "mirror"};
  // Records written before buffer_pairs (mirror) existed refined on rollouts only (unmirrored).
  const auto field = [](const YAML::Node& record, const char* key) -> std::string {
    if (record[key]) return record[key].as<std::string>();
    if (std::string(key) == "buffer_pairs") return "0";
    return std::string(key) == "mirror" ? "false" : "";
  };
  const YAML::Node shared = YAML::Load(policy_json)["refined"];  // member 0's (checked below)
  AverageReport a;
  a.ensemble = ensemble;
  std::vector<std::unique_ptr<GlobalPredictor>> loaded;
  for (const std::string& dir : members) {
    const std::string json = readFile(dir + "/policy.json");
    const YAML::Node record = YAML::Load(json)["refined"];
    if (!record || !record.IsMap())
      throw std::invalid_argument(
          tool + ": " + dir + " is not a refined run (its policy.json has no \"refined\" record)");
    for (const char* key : kShared) {
      if (field(record, key).empty() || field(record, key) != field(shared, key))
        throw std::invalid_argument(tool + ": " + dir + "'s refinement differs from " + first +
                                    "'s in '" + key +
                                    "' (members must refine one run on the same pairs)");
    }
    // The configs' values, not their text: a run written before a key existed lacks its line.
    if (toYaml(loadRunConfig(dir)) != toYaml(config) || policyWeightsName(dir, json) != weights ||
        readFile(dir + "/" + weights) != policy_weights)
      throw std::invalid_argument(tool + ": " + dir + " has another policy or config.yaml than " +
                                  first);
    a.updates += record["updates"].as<std::int64_t>(0);
    loaded.push_back(GlobalPredictor::fromRun(dir, config, token_dim));
    a.members.push_back(dir);
  }
  try {
    a.from = shared["from"].as<std::string>();
    a.episodes = shared["episodes"].as<int>();
    a.env_steps = shared["env_steps"].as<long>();
    a.max_env_steps = shared["max_env_steps"].as<long>();
    a.pairs = shared["pairs"].as<long>();
    a.buffer_pairs = std::stol(field(shared, "buffer_pairs"));
    a.noise = shared["noise"].as<double>();
    a.seed = shared["seed"].as<std::uint64_t>();
    a.mirror = field(shared, "mirror") == "true";
    a.run_updates = shared["run_updates"].as<std::int64_t>();
  } catch (const std::exception& e) {  // YAML conversion or std::stol
    throw std::runtime_error(first + "/policy.json: its \"refined\" record is malformed (" +
                             e.what() + ")");
  }
  std::vector<const GlobalPredictor*> parts;
  for (const auto& g : loaded) parts.push_back(g.get());
  auto combined = GlobalPredictor::fromRun(first, config, token_dim);
  if (ensemble)
    combined->ensembleOf(parts);
  else
    combined->averageOf(parts);
  writeRunWithPredictor(first, out_dir, *combined, a.from, averageRecordFields(a));
  return a;
}

}  // namespace

AverageReport averageRefinements(const std::vector<std::string>& members,
                                 const std::string& out_dir) {
  return combineRefinements(members, out_dir, false);
}

AverageReport ensembleRefinements(const std::vector<std::string>& members,
                                  const std::string& out_dir) {
  return combineRefinements(members, out_dir, true);
}

}  // namespace agsp::learner
