#include "agsp_leg_controller/policy_runtime.h"

#include <sys/stat.h>
#include <torch/torch.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "agsp_leg_controller/file_checksum.h"

namespace agsp::leg_controller {
namespace {

bool isDirectory(const std::string& p) {
  struct stat st;
  return stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

template <typename T>
T field(const YAML::Node& root, const char* key, const std::string& file, const char* expected) {
  const YAML::Node n = root[key];
  if (!n) throw std::runtime_error(file + ": missing field '" + key + "' (expected " + expected + ")");
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    throw std::runtime_error(file + ": field '" + key + "' is malformed (expected " + expected + ")");
  }
}

}  // namespace

PolicyInfo readPolicyInfo(const std::string& path) {
  const std::string json = isDirectory(path) ? path + "/policy.json" : path;
  if (!std::ifstream(json).good()) {
    throw std::runtime_error("policy sidecar '" + json + "' does not exist or is unreadable");
  }
  YAML::Node root;
  try {
    root = YAML::LoadFile(json);  // JSON is YAML
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(json + ": not valid JSON (" + e.what() + ")");
  }
  if (!root.IsMap() || field<std::string>(root, "format", json, "\"agsp_policy\"") != "agsp_policy") {
    throw std::runtime_error(json + ": not an agsp_policy sidecar");
  }
  PolicyInfo info;
  info.format_version = field<int>(root, "version", json, "an integer");
  if (info.format_version != 1) {
    throw std::runtime_error(json + ": unsupported policy format version " + std::to_string(info.format_version));
  }
  info.method = field<std::string>(root, "method", json, "baseline|agsp|centralized");
  // The controllers decide by the method whether a policy reads a prediction: an unknown one
  // (a typo, a newer method) must not run as a baseline with empty dV slots.
  if (info.method != "baseline" && info.method != "agsp" && info.method != "centralized")
    throw std::runtime_error(json + ": field 'method' is '" + info.method +
                             "' (expected baseline|agsp|centralized)");
  info.legs = field<int>(root, "legs", json, "an even integer >= 4");
  info.obs_dim = field<int>(root, "obs_dim", json, "a positive integer");
  info.act_dim = field<int>(root, "act_dim", json, "a positive integer");
  info.hidden = field<std::vector<int>>(root, "hidden", json, "a list of layer sizes");
  info.leg_angles_deg = field<std::vector<double>>(root, "leg_angles_deg", json, "a list of N angles");
  info.knee_sign = field<std::vector<double>>(root, "knee_sign", json, "a list of N signs");
  info.env_steps = field<long>(root, "env_steps", json, "an integer");
  const std::string weights = field<std::string>(root, "weights", json, "the weights file name");
  const auto slash = json.find_last_of('/');
  info.weights_path = (slash == std::string::npos ? std::string(".") : json.substr(0, slash)) + "/" + weights;
  if (root["weights_fnv1a"])
    info.weights_fnv1a = field<std::string>(root, "weights_fnv1a", json, "16 hex digits");
  if (root["module_view"]) {
    info.module_view = field<std::string>(root, "module_view", json, "full | local");
    if (info.module_view == "local") {
      info.neighbours = field<int>(root, "neighbours", json, "an integer >= 1");
      if (info.neighbours < 1 || 2 * info.neighbours + 1 > info.legs)
        throw std::runtime_error(json + ": field 'neighbours' is " +
                                 std::to_string(info.neighbours) +
                                 " (expected >= 1 with 2 * neighbours + 1 <= legs)");
    } else if (info.module_view != "full") {
      throw std::runtime_error(json + ": field 'module_view' is '" + info.module_view +
                               "' (expected full | local)");
    }
  }
  if (info.method == "agsp") {
    info.predictor_tokens = "body";
    if (root["predictor"] && root["predictor"]["tokens"]) {
      info.predictor_tokens = root["predictor"]["tokens"].as<std::string>();
      if (info.predictor_tokens != "body" && info.predictor_tokens != "pooled")
        throw std::runtime_error(json + ": field 'predictor.tokens' is '" + info.predictor_tokens +
                                 "' (expected body | pooled)");
    }
  }
  if (info.legs < 4 || info.legs % 2 || static_cast<int>(info.leg_angles_deg.size()) != info.legs ||
      static_cast<int>(info.knee_sign.size()) != info.legs) {
    throw std::runtime_error(json + ": legs, leg_angles_deg and knee_sign disagree");
  }
  return info;
}

struct PolicyRuntime::Impl {
  std::vector<std::vector<float>> w, b;  // w row-major [out][in]
  std::vector<int> in, out;
  mutable std::vector<float> h0, h1;  // scratch: rows x widest layer
  int widest = 0;
};

PolicyRuntime::PolicyRuntime(const std::string& path) : info_(readPolicyInfo(path)), impl_(std::make_unique<Impl>()) {
  // Read once: the bytes checked are the bytes loaded.
  const std::string bytes = readWholeFile(info_.weights_path, "policy weights");
  // An export writes the weights before policy.json: a process killed between them leaves new
  // weights under an older policy.json (and predictor), which must not run as a pair.
  if (!info_.weights_fnv1a.empty())
    checkChecksum(bytes, info_.weights_path, info_.weights_fnv1a, "policy weights");
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(bytes.data(), bytes.size());
  } catch (const c10::Error& e) {
    throw std::runtime_error("policy weights '" + info_.weights_path + "' are corrupt: " + e.what_without_backtrace());
  }
  const std::size_t layers = info_.hidden.size() + 1;
  int in = info_.obs_dim;
  for (std::size_t k = 0; k < layers; ++k) {
    const int out = k + 1 < layers ? info_.hidden[k] : info_.act_dim;
    torch::Tensor w, b;
    const std::string name = "layers." + std::to_string(k);
    if (!archive.try_read(name + ".weight", w) || !archive.try_read(name + ".bias", b)) {
      throw std::runtime_error("policy weights '" + info_.weights_path + "' lack " + name);
    }
    if (w.dim() != 2 || w.size(0) != out || w.size(1) != in || b.numel() != out) {
      throw std::runtime_error("policy weights '" + info_.weights_path + "': " + name + " has shape " +
                               std::to_string(w.size(0)) + "x" + std::to_string(w.dim() > 1 ? w.size(1) : 0) +
                               ", the sidecar implies " + std::to_string(out) + "x" + std::to_string(in));
    }
    w = w.to(torch::kFloat32).contiguous();
    b = b.to(torch::kFloat32).contiguous();
    impl_->w.emplace_back(w.data_ptr<float>(), w.data_ptr<float>() + w.numel());
    impl_->b.emplace_back(b.data_ptr<float>(), b.data_ptr<float>() + b.numel());
    for (const auto* values : {&impl_->w.back(), &impl_->b.back()}) {
      for (float v : *values) {
        if (!std::isfinite(v))
          throw std::runtime_error("policy weights '" + info_.weights_path + "': " + name +
                                   " is not finite");
      }
    }
    impl_->in.push_back(in);
    impl_->out.push_back(out);
    impl_->widest = std::max({impl_->widest, in, out});
    in = out;
  }
  reserve(16);
}

void PolicyRuntime::reserve(int rows) const {
  const std::size_t n = static_cast<std::size_t>(std::max(rows, 1)) * impl_->widest;
  if (impl_->h0.size() < n) {
    impl_->h0.resize(n);
    impl_->h1.resize(n);
  }
}

PolicyRuntime::~PolicyRuntime() = default;

void PolicyRuntime::act(const float* obs, int rows, float* out) const {
  const std::size_t n = static_cast<std::size_t>(rows) * info_.obs_dim;
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(obs[i])) throw std::invalid_argument("PolicyRuntime::act: observation is not finite");
  }
  reserve(rows);  // no-op once sized: the control path does not allocate
  // Plain loops: at batch 1 a 256-wide MLP is faster without a tensor library's dispatch.
  const std::size_t layers = impl_->w.size();
  const float* x = obs;
  for (std::size_t k = 0; k < layers; ++k) {
    const int in = impl_->in[k], o = impl_->out[k];
    const bool last = k + 1 == layers;
    float* y = last ? out : (k % 2 == 0 ? impl_->h0.data() : impl_->h1.data());
    const float* w = impl_->w[k].data();
    const float* b = impl_->b[k].data();
    for (int r = 0; r < rows; ++r) {
      const float* xr = x + static_cast<std::size_t>(r) * in;
      float* yr = y + static_cast<std::size_t>(r) * o;
      for (int j = 0; j < o; ++j) {
        const float* wj = w + static_cast<std::size_t>(j) * in;
        float acc = b[j];
        for (int i = 0; i < in; ++i) acc += wj[i] * xr[i];
        yr[j] = last ? std::clamp(std::tanh(acc), -1.0f, 1.0f) : std::max(acc, 0.0f);
      }
    }
    x = y;
  }
  // Finite weights and inputs can still overflow (inf - inf in a hidden layer); tanh and clamp pass
  // NaN.
  const std::size_t m = static_cast<std::size_t>(rows) * info_.act_dim;
  for (std::size_t i = 0; i < m; ++i) {
    if (!std::isfinite(out[i]))
      throw std::range_error("PolicyRuntime::act: the policy's output is not finite");
  }
}

}  // namespace agsp::leg_controller
