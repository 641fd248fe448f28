#include "agsp_learner/train_config.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <functional>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <type_traits>

namespace agsp::learner {
namespace {

template <typename T>
void need(bool ok, const char* field, const T& value, const char* expected) {
  if (!ok) {
    std::ostringstream s;
    s << "config field '" << field << "' must be " << expected << ", got " << value;
    throw std::invalid_argument(s.str());
  }
}

// One table of fields serves reading and writing, so both always agree.
struct FieldTable {
  std::map<std::string, std::function<void(const YAML::Node&)>> read;
  std::vector<std::pair<std::string, std::function<void(YAML::Emitter&)>>> write;

  template <typename T>
  void add(const std::string& key, T* field, const char* expected) {
    read[key] = [key, field, expected](const YAML::Node& n) {
      try {
        // yaml-cpp reads 0300000 as octal and 0x10 as hex: a config integer is plain decimal.
        if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
          if (!n.IsScalar() || !std::regex_match(n.Scalar(), std::regex("[+-]?(0|[1-9][0-9]*)")))
            throw std::invalid_argument("config field '" + key + "' is malformed: expected " +
                                        expected + " (decimal digits), got '" +
                                        (n.IsScalar() ? n.Scalar() : "?") + "'");
        }
        *field = n.as<T>();
      } catch (const YAML::Exception&) {
        throw std::invalid_argument("config field '" + key + "' is malformed: expected " + expected);
      }
    };
    write.emplace_back(key, [key, field](YAML::Emitter& e) { e << YAML::Key << key << YAML::Value << *field; });
  }
};

FieldTable table(TrainConfig* c) {
  FieldTable t;
  t.add("legs", &c->legs, "an even integer >= 4");
  t.add("method", &c->method, "baseline|agsp|centralized");
  t.add("steps", &c->steps, "a positive integer");
  t.add("seed", &c->seed, "a non-negative integer");
  t.add("ctrl_cost_mode", &c->ctrl_cost_mode, "thesis|sum|per_leg");
  t.add("max_episode_steps", &c->max_episode_steps, "a positive integer");
  t.add("hidden", &c->hidden, "a list of positive layer sizes, e.g. [256, 256]");
  t.add("actor_lr", &c->actor_lr, "a positive number");
  t.add("critic_lr", &c->critic_lr, "a positive number");
  t.add("batch", &c->batch, "a positive integer");
  t.add("gamma", &c->gamma, "a number in (0, 1]");
  t.add("tau", &c->tau, "a number in (0, 1]");
  t.add("policy_noise", &c->policy_noise, "a non-negative number");
  t.add("noise_clip", &c->noise_clip, "a non-negative number");
  t.add("policy_delay", &c->policy_delay, "a positive integer");
  t.add("actor_preact_l2", &c->actor_preact_l2, "a non-negative number");
  t.add("exploration_noise", &c->exploration_noise, "a non-negative number");
  t.add("warmup_steps", &c->warmup_steps, "a non-negative integer");
  t.add("updates_per_step", &c->updates_per_step, "a non-negative integer");
  t.add("replay_capacity", &c->replay_capacity, "a positive integer");
  t.add("critic", &c->critic, "local|joint");
  t.add("mirror", &c->mirror, "true|false");
  t.add("eval_interval", &c->eval_interval, "a positive integer");
  t.add("eval_episodes", &c->eval_episodes, "a non-negative integer");
  t.add("checkpoint_interval", &c->checkpoint_interval, "a positive integer");
  t.add("success_threshold", &c->success_threshold, "a number");
  t.add("predictor", &c->predictor, "agsp|kalman");
  t.add("agsp_objective", &c->agsp_objective, "supervised|rl");
  t.add("agsp_loss", &c->agsp_loss, "mse|normalized");
  t.add("agsp_seq_len", &c->agsp_seq_len, "a positive integer");
  t.add("agsp_foot_force", &c->agsp_foot_force, "true|false");
  t.add("agsp_provisional_action", &c->agsp_provisional_action, "true|false");
  t.add("agsp_provisional_passes", &c->agsp_provisional_passes, "an integer in [1, 10]");
  t.add("agsp_d_model", &c->agsp_d_model, "a positive multiple of agsp_heads");
  t.add("agsp_layers", &c->agsp_layers, "a positive integer");
  t.add("agsp_heads", &c->agsp_heads, "a positive integer");
  t.add("agsp_expansion", &c->agsp_expansion, "a positive integer");
  t.add("agsp_lr", &c->agsp_lr, "a positive number");
  t.add("agsp_batch", &c->agsp_batch, "a positive integer");
  t.add("agsp_ema", &c->agsp_ema, "a number in [0, 1) (0 = off)");
  t.add("agsp_autograd", &c->agsp_autograd, "true|false");
  t.add("predictor_interval", &c->predictor_interval, "a positive integer");
  t.add("predictor_updates", &c->predictor_updates, "a non-negative integer");
  t.add("predictor_buffer", &c->predictor_buffer, "a positive integer");
  t.add("predictor_async", &c->predictor_async, "true|false");
  t.add("kalman_forgetting", &c->kalman_forgetting, "a number in (0, 1]");
  t.add("kalman_ridge", &c->kalman_ridge, "a positive number");
  return t;
}

}  // namespace

void validate(const TrainConfig& c) {
  need(c.legs >= 4 && c.legs % 2 == 0, "legs", c.legs, "an even integer >= 4");
  need(c.method == "baseline" || c.method == "agsp" || c.method == "centralized", "method", c.method,
       "baseline|agsp|centralized");
  need(c.steps > 0, "steps", c.steps, "a positive integer");
  need(c.ctrl_cost_mode == "thesis" || c.ctrl_cost_mode == "sum" || c.ctrl_cost_mode == "per_leg",
       "ctrl_cost_mode", c.ctrl_cost_mode, "thesis|sum|per_leg");
  need(c.max_episode_steps > 0, "max_episode_steps", c.max_episode_steps, "a positive integer");
  need(!c.hidden.empty(), "hidden", "[]", "a non-empty list of layer sizes");
  for (int h : c.hidden) need(h > 0, "hidden", h, "a list of positive layer sizes");
  need(c.actor_lr > 0, "actor_lr", c.actor_lr, "a positive number");
  need(c.critic_lr > 0, "critic_lr", c.critic_lr, "a positive number");
  need(c.batch > 0, "batch", c.batch, "a positive integer");
  need(c.gamma > 0 && c.gamma <= 1, "gamma", c.gamma, "a number in (0, 1]");
  need(c.tau > 0 && c.tau <= 1, "tau", c.tau, "a number in (0, 1]");
  need(c.policy_noise >= 0, "policy_noise", c.policy_noise, "a non-negative number");
  need(c.noise_clip >= 0, "noise_clip", c.noise_clip, "a non-negative number");
  need(c.policy_delay > 0, "policy_delay", c.policy_delay, "a positive integer");
  need(c.actor_preact_l2 >= 0 && std::isfinite(c.actor_preact_l2), "actor_preact_l2",
       c.actor_preact_l2, "a non-negative number");
  need(c.exploration_noise >= 0, "exploration_noise", c.exploration_noise, "a non-negative number");
  need(c.warmup_steps >= 0, "warmup_steps", c.warmup_steps, "a non-negative integer");
  need(c.updates_per_step >= 0, "updates_per_step", c.updates_per_step, "a non-negative integer");
  need(c.replay_capacity > 0, "replay_capacity", c.replay_capacity, "a positive integer");
  need(c.critic == "local" || c.critic == "joint", "critic", c.critic, "local|joint");
  need(c.eval_interval > 0, "eval_interval", c.eval_interval, "a positive integer");
  need(c.eval_episodes >= 0, "eval_episodes", c.eval_episodes, "a non-negative integer");
  need(c.checkpoint_interval > 0, "checkpoint_interval", c.checkpoint_interval, "a positive integer");
  need(c.predictor == "agsp" || c.predictor == "kalman", "predictor", c.predictor, "agsp|kalman");
  need(c.agsp_objective == "supervised" || c.agsp_objective == "rl", "agsp_objective", c.agsp_objective,
       "supervised|rl");
  need(c.agsp_loss == "mse" || c.agsp_loss == "normalized", "agsp_loss", c.agsp_loss,
       "mse|normalized");
  need(c.agsp_seq_len > 0, "agsp_seq_len", c.agsp_seq_len, "a positive integer");
  need(!c.agsp_provisional_action || (c.predictor == "agsp" && c.agsp_objective == "supervised"),
       "agsp_provisional_action", "true",
       "false unless predictor is agsp with agsp_objective supervised");
  need(c.agsp_provisional_passes >= 1 && c.agsp_provisional_passes <= 10, "agsp_provisional_passes",
       c.agsp_provisional_passes, "an integer in [1, 10]");
  need(c.agsp_provisional_passes == 1 || c.agsp_provisional_action, "agsp_provisional_passes",
       c.agsp_provisional_passes, "1 unless agsp_provisional_action is true");
  need(c.agsp_heads > 0, "agsp_heads", c.agsp_heads, "a positive integer");
  need(c.agsp_d_model > 0 && c.agsp_d_model % c.agsp_heads == 0, "agsp_d_model", c.agsp_d_model,
       "a positive multiple of agsp_heads");
  need(c.agsp_layers > 0, "agsp_layers", c.agsp_layers, "a positive integer");
  need(c.agsp_expansion > 0, "agsp_expansion", c.agsp_expansion, "a positive integer");
  need(c.agsp_lr > 0, "agsp_lr", c.agsp_lr, "a positive number");
  need(c.agsp_batch > 0, "agsp_batch", c.agsp_batch, "a positive integer");
  need(c.agsp_ema >= 0 && c.agsp_ema < 1, "agsp_ema", c.agsp_ema, "a number in [0, 1) (0 = off)");
  need(c.predictor_interval > 0, "predictor_interval", c.predictor_interval, "a positive integer");
  need(c.predictor_updates >= 0, "predictor_updates", c.predictor_updates, "a non-negative integer");
  need(c.predictor_buffer > 0, "predictor_buffer", c.predictor_buffer, "a positive integer");
  need(c.kalman_forgetting > 0 && c.kalman_forgetting <= 1, "kalman_forgetting", c.kalman_forgetting,
       "a number in (0, 1]");
  need(c.kalman_ridge > 0, "kalman_ridge", c.kalman_ridge, "a positive number");
}

namespace {
void applyNode(const YAML::Node& root, const std::string& path, TrainConfig* c);
}  // namespace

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

namespace {
void applyNode(const YAML::Node& root, const std::string& path, TrainConfig* c) {
  if (root.IsNull()) return;
  if (!root.IsMap()) throw std::invalid_argument("config file '" + path + "' must be a YAML mapping of key: value");
  auto t = table(c);
  std::set<std::string> seen;
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    // yaml-cpp keeps both of a repeated key and the last would silently win.
    if (!seen.insert(key).second)
      throw std::invalid_argument("config file '" + path + "': key '" + key + "' appears twice");
    auto it = t.read.find(key);
    if (it == t.read.end()) throw std::invalid_argument("config file '" + path + "': unknown key '" + key + "'");
    it->second(kv.second);
  }
}
}  // namespace

std::string toYaml(const TrainConfig& c) {
  TrainConfig copy = c;
  auto t = table(&copy);
  YAML::Emitter e;
  e << YAML::BeginMap;
  for (auto& [key, w] : t.write) w(e);
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace agsp::learner
