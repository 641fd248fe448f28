#include "agsp_learner/train_config.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <iomanip>
#include <limits>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <variant>

namespace agsp::learner {
namespace {

// One row per key: the member, what values it takes and what it means. Reading, validation,
// writing (config.yaml) and the documentation (agsp_train --config-keys) all come from it.
struct Key {
  std::string name;
  std::variant<int TrainConfig::*, long TrainConfig::*, std::uint64_t TrainConfig::*,
               double TrainConfig::*, bool TrainConfig::*, std::string TrainConfig::*,
               std::vector<int> TrainConfig::*>
      member;
  double min = 0, max = 0;           // numbers (and list elements): the inclusive range
  std::vector<std::string> choices;  // strings: the allowed values
  bool min_open = false;             // (min, max] instead of [min, max]
  std::string doc;
  bool empty_ok = false;  // lists: [] allowed
};

constexpr double kBig = 1e12;

const std::vector<Key>& keys() {
  using C = TrainConfig;
  // One key per row: the table reads as the documentation it generates.
  // clang-format off
  static const std::vector<Key> k = {
      {"legs", &C::legs, 4, 64, {}, false, "leg count (even): 4 as in gym Ant-v2, 8, ..."},
      {"train_legs", &C::train_legs, 4, 64, {}, false,
       "a mix of bodies (agsp_train --legs 4,6): each training episode draws one; legs among them (evaluations, export); one actor, one pooled buffer; needs module_view local (and agsp_tokens pooled for agsp); []: legs only",
       true},
      {"method", &C::method, 0, 0, {"baseline", "agsp", "centralized"}, false,
       "baseline (A-CTDE modules), agsp (modules + the global state predictor) or centralized"},
      {"steps", &C::steps, 1, 1e10, {}, false, "env steps in total"},
      {"seed", &C::seed, 0, 1e15, {}, false, "seeds networks, exploration and episodes"},
      {"ctrl_cost_mode", &C::ctrl_cost_mode, 0, 0, {"thesis", "sum", "per_leg"}, false,
       "thesis: 0.5 sum(a^2) for 4 legs (gym), / N above; sum: always gym's; per_leg: / N"},
      {"max_episode_steps", &C::max_episode_steps, 1, 100000, {}, false,
       "truncation (not a terminal for bootstrapping)"},
      {"hidden", &C::hidden, 1, 4096, {}, false, "hidden layer sizes of actor and critics"},
      {"actor_lr", &C::actor_lr, 0, 1, {}, true, "actor Adam step size (thesis 1e-3)"},
      {"critic_lr", &C::critic_lr, 0, 1, {}, true, "critic Adam step size (thesis 2e-3)"},
      {"batch", &C::batch, 1, 65536, {}, false, "TD3 minibatch (thesis 200)"},
      {"gamma", &C::gamma, 0, 1, {}, true, "discount"},
      {"tau", &C::tau, 0, 1, {}, true, "target network Polyak step"},
      {"policy_noise", &C::policy_noise, 0, 10, {}, false, "target policy smoothing noise"},
      {"noise_clip", &C::noise_clip, 0, 10, {}, false, "clip of the smoothing noise"},
      {"policy_delay", &C::policy_delay, 1, 1000, {}, false,
       "critic updates per actor and target update"},
      {"exploration_noise", &C::exploration_noise, 0, 10, {}, false,
       "Gaussian exploration on every action (its standard deviation)"},
      {"warmup_steps", &C::warmup_steps, 0, 1e10, {}, false,
       "uniform random actions, no updates, for the first steps"},
      {"updates_per_step", &C::updates_per_step, 0, 1000, {}, false,
       "TD3 updates per env step after the warm-up"},
      {"termination_penalty", &C::termination_penalty, 0, 1e6, {}, false,
       "subtracted from a terminal transition's TD3 target (the learner's cost of leaving the healthy range; buffer, returns, evaluations and metrics keep the env's rewards); with termination_rate_target > 0 its starting value"},
      {"termination_rate_target", &C::termination_rate_target, 0, 1, {}, false,
       "0: the penalty stays fixed; r in (0, 1): the penalty is a Lagrange multiplier for 'terminated training episodes <= r', moved after every training episode by termination_penalty_lr * (terminated - r), floored at 0"},
      {"termination_penalty_lr", &C::termination_penalty_lr, 0, 1e6, {}, false,
       "step of the adaptive penalty per training episode (with termination_rate_target > 0)"},
      {"replay_capacity", &C::replay_capacity, 1, 1e8, {}, false,
       "transitions kept (N per env step with modules)"},
      {"critic", &C::critic, 0, 0, {"joint", "local"}, false,
       "module critic: joint sees the other legs' actions of the step (default; walks), local is "
       "the thesis's Q(o_i, a_i) (stayed standing on ant4, docs/experiments.md)"},
      {"module_view", &C::module_view, 0, 0, {"full", "local"}, false,
       "what a module observes: full (the body and every leg: the thesis's, tied to the leg count) or local (the body, its own leg and module_neighbours legs on each side: the same size on any body); a joint critic sees the same legs' actions"},
      {"module_neighbours", &C::module_neighbours, 1, 16, {}, false,
       "module_view local: legs observed on each side (2K+1 <= legs)"},
      {"eval_interval", &C::eval_interval, 1, 1e10, {}, false,
       "env steps between deterministic evaluations (and exports)"},
      {"eval_episodes", &C::eval_episodes, 0, 10000, {}, false, "episodes per evaluation"},
      {"checkpoint_interval", &C::checkpoint_interval, 1, 1e10, {}, false,
       "env steps between checkpoints (and at the end)"},
      {"success_threshold", &C::success_threshold, -kBig, kBig, {}, false,
       "an episode below this return counts as a failure (low return)"},
      {"predictor", &C::predictor, 0, 0, {"agsp", "kalman"}, false,
       "method agsp: the transformer (agsp) or the Kalman linear baseline"},
      {"agsp_objective", &C::agsp_objective, 0, 0, {"supervised", "rl"}, false,
       "supervised regression of dV, or the thesis's rl objective (reward = -normalized error)"},
      {"agsp_seq_len", &C::agsp_seq_len, 1, 64, {}, false, "steps per predictor window"},
      {"agsp_tokens", &C::agsp_tokens, 0, 0, {"body", "pooled"}, false,
       "predictor tokens: body (the whole body, 11 + 6N, tied to the leg count) or pooled (legs pooled by mount direction, 29 on any body: a mix of bodies, agsp zero-shot)"},
      {"agsp_d_model", &C::agsp_d_model, 1, 1024, {}, false,
       "transformer width (a multiple of agsp_heads)"},
      {"agsp_layers", &C::agsp_layers, 1, 32, {}, false, "encoder layers (thesis 8)"},
      {"agsp_heads", &C::agsp_heads, 1, 64, {}, false, "attention heads (thesis 8)"},
      {"agsp_expansion", &C::agsp_expansion, 1, 16, {}, false,
       "feed-forward width / d_model (thesis 4)"},
      {"agsp_lr", &C::agsp_lr, 0, 1, {}, true, "predictor Adam step size"},
      {"agsp_batch", &C::agsp_batch, 1, 65536, {}, false, "predictor minibatch"},
      {"agsp_ema", &C::agsp_ema, 0, 0.999999, {}, false,
       "Polyak averaging of the predictor's weights (0 = off)"},
      {"predictor_interval", &C::predictor_interval, 1, 1e10, {}, false,
       "policy learning steps between predictor trainings (thesis 5000)"},
      {"predictor_updates", &C::predictor_updates, 0, 1000000, {}, false,
       "predictor updates per training (thesis 500)"},
      {"predictor_buffer", &C::predictor_buffer, 1, 1e8, {}, false,
       "(window, dV) pairs kept for predictor training"},
      {"predictor_async", &C::predictor_async, 0, 0, {}, false,
       "train the transformer in a second thread; its weights predict from the next schedule "
       "point"},
      {"kalman_forgetting", &C::kalman_forgetting, 0, 1, {}, true,
       "Kalman baseline: forgetting factor of its statistics (1 = all data alike)"},
      {"kalman_ridge", &C::kalman_ridge, 0, kBig, {}, true,
       "Kalman baseline: prior precision on standardized features"},
  };
  // clang-format on
  return k;
}

// Keys of features that left the suite: accepted at the value that meant "off" (old run
// directories write them), refused otherwise by name.
const std::map<std::string, std::string>& removedKeys() {
  static const std::map<std::string, std::string> r = {{"mirror", "false"},
                                                       {"agsp_loss", "mse"},
                                                       {"agsp_foot_force", "false"},
                                                       {"agsp_provisional_action", "false"},
                                                       {"agsp_provisional_passes", "1"},
                                                       {"agsp_autograd", "false"},
                                                       {"actor_preact_l2", "0"},
                                                       {"train_healthy_z_max", "1"},
                                                       {"critic_layer_norm", "false"},
                                                       {"exploration_noise_beta", "0"},
                                                       {"selection_episodes", "0"},
                                                       {"n_step", "1"},
                                                       {"ceiling_cost", "0"},
                                                       {"ceiling_cost_target", "0"},
                                                       {"ceiling_cost_lr", "0.001"}};
  return r;
}

std::string describe(const Key& k) {
  std::ostringstream s;
  s << std::setprecision(12);
  std::visit(
      [&](auto m) {
        using T = std::decay_t<decltype(TrainConfig{}.*m)>;
        if constexpr (std::is_same_v<T, bool>) {
          s << "true|false";
        } else if constexpr (std::is_same_v<T, std::string>) {
          for (std::size_t i = 0; i < k.choices.size(); ++i) s << (i ? "|" : "") << k.choices[i];
        } else if constexpr (std::is_same_v<T, std::vector<int>>) {
          s << (k.empty_ok ? "a list" : "a non-empty list") << " of integers in [" << k.min << ", "
            << k.max << "]";
        } else if constexpr (std::is_integral_v<T>) {
          s << "an integer in [" << k.min << ", " << k.max << "]";
        } else {
          s << "a number in " << (k.min_open ? "(" : "[") << k.min << ", " << k.max << "]";
        }
      },
      k.member);
  return s.str();
}

[[noreturn]] void bad(const Key& k, const std::string& got) {
  throw std::invalid_argument("config key '" + k.name + "' must be " + describe(k) + ", got " +
                              got);
}

bool inRange(const Key& k, double v) {
  return std::isfinite(v) && (k.min_open ? v > k.min : v >= k.min) && v <= k.max;
}

void checkKey(const Key& k, const TrainConfig& c) {
  std::visit(
      [&](auto m) {
        const auto& v = c.*m;
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, std::string>) {
          bool ok = false;
          for (const auto& choice : k.choices) ok = ok || v == choice;
          if (!ok) bad(k, "'" + v + "'");
        } else if constexpr (std::is_same_v<T, std::vector<int>>) {
          if (v.empty() && !k.empty_ok) bad(k, "[]");
          for (int h : v)
            if (!inRange(k, h)) bad(k, std::to_string(h));
        } else if constexpr (!std::is_same_v<T, bool>) {
          if (!inRange(k, static_cast<double>(v))) {
            std::ostringstream s;
            s << std::setprecision(12) << v;
            bad(k, s.str());
          }
        }
      },
      k.member);
}

// yaml-cpp reads 0300000 as octal and 0x10 as hex: a config integer is plain decimal, and one
// too large for its type is refused, not wrapped.
void readKey(const Key& k, const YAML::Node& n, TrainConfig* c) {
  std::visit(
      [&](auto m) {
        auto& field = c->*m;
        using T = std::decay_t<decltype(field)>;
        const auto scalar = [&]() -> std::string {
          if (!n.IsScalar()) bad(k, "a value that is not a scalar");
          return n.Scalar();
        };
        try {
          if constexpr (std::is_same_v<T, std::vector<int>>) {
            if (!n.IsSequence()) bad(k, "a value that is not a list");
            T out;
            for (const auto& e : n) {
              if (!e.IsScalar() ||
                  !std::regex_match(e.Scalar(), std::regex("[+-]?(0|[1-9][0-9]{0,8})")))
                bad(k, "'" + (e.IsScalar() ? e.Scalar() : std::string("?")) + "'");
              out.push_back(e.as<int>());
            }
            field = out;
          } else if constexpr (std::is_same_v<T, bool> || std::is_same_v<T, std::string>) {
            scalar();
            field = n.as<T>();
          } else if constexpr (std::is_integral_v<T>) {
            const std::string s = scalar();
            if (!std::regex_match(s, std::regex("[+-]?(0|[1-9][0-9]*)"))) bad(k, "'" + s + "'");
            const long double v = std::stold(s);
            if (v < static_cast<long double>(std::numeric_limits<T>::min()) ||
                v > static_cast<long double>(std::numeric_limits<T>::max()))
              bad(k, "'" + s + "' (out of range)");
            field = n.as<T>();
          } else {
            const std::string s = scalar();
            field = n.as<T>();
            if (!std::isfinite(field)) bad(k, "'" + s + "'");
          }
        } catch (const YAML::Exception&) {
          bad(k, "'" + (n.IsScalar() ? n.Scalar() : std::string("?")) + "'");
        } catch (const std::out_of_range&) {
          bad(k, "'" + (n.IsScalar() ? n.Scalar() : std::string("?")) + "' (out of range)");
        }
      },
      k.member);
}

void writeKey(const Key& k, const TrainConfig& c, YAML::Emitter& e) {
  std::visit([&](auto m) { e << YAML::Key << k.name << YAML::Value << c.*m; }, k.member);
}

std::string defaultText(const Key& k) {
  const TrainConfig d;
  YAML::Emitter e;
  e << YAML::Flow;
  std::visit([&](auto m) { e << d.*m; }, k.member);
  return e.c_str();
}

void applyNode(const YAML::Node& root, const std::string& path, TrainConfig* c) {
  if (root.IsNull()) return;
  if (!root.IsMap())
    throw std::invalid_argument("config file '" + path + "' must be a YAML mapping of key: value");
  std::map<std::string, const Key*> by_name;
  for (const Key& k : keys()) by_name[k.name] = &k;
  std::set<std::string> seen;
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    // yaml-cpp keeps both of a repeated key and the last would silently win.
    if (!seen.insert(key).second)
      throw std::invalid_argument("config file '" + path + "': key '" + key + "' appears twice");
    const auto removed = removedKeys().find(key);
    if (removed != removedKeys().end()) {
      const std::string v = kv.second.IsScalar() ? kv.second.Scalar() : "?";
      // "off" as written, or the same number (0.0, 1.0).
      char* end = nullptr;
      const double number = std::strtod(v.c_str(), &end);
      const bool numeric = !v.empty() && end == v.c_str() + v.size();
      const bool off = v == removed->second ||
                       (numeric && number == std::strtod(removed->second.c_str(), nullptr));
      if (!off)
        throw std::invalid_argument("config file '" + path + "': key '" + key +
                                    "' belongs to a feature that left the suite (see "
                                    "docs/experiments.md); only '" +
                                    removed->second + "' (off) is accepted, got '" + v + "'");
      continue;
    }
    const auto it = by_name.find(key);
    if (it == by_name.end())
      throw std::invalid_argument("config file '" + path + "': unknown key '" + key +
                                  "' (agsp_train --config-keys lists them)");
    readKey(*it->second, kv.second, c);
  }
}

}  // namespace

void validate(const TrainConfig& c) {
  for (const Key& k : keys()) checkKey(k, c);
  if (c.legs % 2 != 0)
    throw std::invalid_argument("config key 'legs' must be even, got " + std::to_string(c.legs));
  if (c.agsp_d_model % c.agsp_heads != 0)
    throw std::invalid_argument("config key 'agsp_d_model' must be a multiple of agsp_heads (" +
                                std::to_string(c.agsp_heads) + "), got " +
                                std::to_string(c.agsp_d_model));
  if (c.module_view == "local" && c.method == "centralized")
    throw std::invalid_argument(
        "config key 'module_view' must be full for method centralized (one agent sees the body)");
  if (c.module_view == "local" && 2 * c.module_neighbours + 1 > c.legs)
    throw std::invalid_argument("config key 'module_neighbours' (" +
                                std::to_string(c.module_neighbours) + ") must have 2K+1 <= legs (" +
                                std::to_string(c.legs) + ")");
  if (!c.train_legs.empty()) {
    const auto& t = c.train_legs;
    for (int l : t)
      if (l % 2 != 0)
        throw std::invalid_argument("config key 'train_legs' must hold even leg counts, got " +
                                    std::to_string(l));
    if (std::find(t.begin(), t.end(), c.legs) == t.end())
      throw std::invalid_argument("config key 'train_legs' must include legs (" +
                                  std::to_string(c.legs) + ")");
    if (std::set<int>(t.begin(), t.end()).size() != t.size())
      throw std::invalid_argument("config key 'train_legs' lists a leg count twice");
    if (t.size() > 1 && (c.module_view != "local" || c.method == "centralized" ||
                         (c.method == "agsp" && c.agsp_tokens != "pooled")))
      throw std::invalid_argument(
          "config key 'train_legs' with several bodies needs module_view local and, for method "
          "agsp, agsp_tokens pooled (a full view and whole-body tokens are tied to one leg "
          "count)");
    const int fewest = *std::min_element(t.begin(), t.end());
    if (c.module_view == "local" && 2 * c.module_neighbours + 1 > fewest)
      throw std::invalid_argument(
          "config key 'module_neighbours' (" + std::to_string(c.module_neighbours) +
          ") must have 2K+1 <= the fewest train_legs (" + std::to_string(fewest) + ")");
  }
  if (c.predictor_async && c.predictor != "agsp")
    throw std::invalid_argument(
        "config key 'predictor_async' must be false unless predictor is agsp");
  // A replay buffer of transitions larger than the machine's memory dies inside the allocator:
  // refuse it here, naming the key (obs and next obs, action, reward, flag; float32).
  const double obs = 11.0 + 4.0 * c.legs + 3.0, act = 2.0 * c.legs;
  const double bytes = static_cast<double>(c.replay_capacity) * 4.0 * (2 * obs + act + 2);
  if (bytes > 64e9)
    throw std::invalid_argument("config key 'replay_capacity' (" +
                                std::to_string(c.replay_capacity) + ") needs ~" +
                                std::to_string(static_cast<long>(bytes / 1e9)) +
                                " GB of replay memory; at most 64 GB is allowed");
}

void applyYamlString(const std::string& text, const std::string& what, TrainConfig* c) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument("config '" + what + "' is not valid YAML: " + e.what());
  }
  applyNode(root, what, c);
}

void applyYamlFile(const std::string& path, TrainConfig* c) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw std::invalid_argument("config file '" + path + "' does not exist or is unreadable");
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument("config file '" + path + "' is not valid YAML: " + e.what());
  }
  applyNode(root, path, c);
}

std::string toYaml(const TrainConfig& c) {
  YAML::Emitter e;
  e << YAML::BeginMap;
  for (const Key& k : keys()) writeKey(k, c, e);
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

std::vector<std::string> differingKeys(const TrainConfig& a, const TrainConfig& b) {
  std::vector<std::string> out;
  for (const Key& k : keys()) {
    YAML::Emitter ea, eb;
    ea << YAML::Flow;
    eb << YAML::Flow;
    std::visit(
        [&](auto m) {
          ea << a.*m;
          eb << b.*m;
        },
        k.member);
    if (std::string(ea.c_str()) != eb.c_str())
      out.push_back(k.name + " (" + ea.c_str() + " vs " + eb.c_str() + ")");
  }
  return out;
}

std::string configKeysMarkdown() {
  std::ostringstream s;
  s << "| key | default | values | meaning |\n|---|---|---|---|\n";
  const auto cell = [](std::string text) {  // a '|' inside a cell would end it
    for (std::size_t at = text.find('|'); at != std::string::npos; at = text.find('|', at + 2))
      text.replace(at, 1, "\\|");
    return text;
  };
  for (const Key& k : keys())
    s << "| `" << k.name << "` | `" << defaultText(k) << "` | " << cell(describe(k)) << " | "
      << cell(k.doc) << " |\n";
  return s.str();
}

predictor::PredictorConfig predictorConfig(const TrainConfig& c) {
  predictor::PredictorConfig p;
  p.kind = c.predictor;
  p.seq_len = c.agsp_seq_len;
  p.d_model = c.agsp_d_model;
  p.layers = c.agsp_layers;
  p.heads = c.agsp_heads;
  p.expansion = c.agsp_expansion;
  p.lr = c.agsp_lr;
  p.batch = c.agsp_batch;
  p.ema = c.agsp_ema;
  p.objective = c.agsp_objective;
  p.tokens = c.agsp_tokens;
  p.interval = c.predictor_interval;
  p.updates = c.predictor_updates;
  p.buffer = c.predictor_buffer;
  p.async = c.predictor_async;
  p.kalman_forgetting = c.kalman_forgetting;
  p.kalman_ridge = c.kalman_ridge;
  p.seed = c.seed;
  return p;
}

}  // namespace agsp::learner
