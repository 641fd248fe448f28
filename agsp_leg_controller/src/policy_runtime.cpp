#include "agsp_leg_controller/policy_runtime.h"

#include <torch/torch.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <sys/stat.h>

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
  if (info.legs < 4 || info.legs % 2 || static_cast<int>(info.leg_angles_deg.size()) != info.legs ||
      static_cast<int>(info.knee_sign.size()) != info.legs) {
    throw std::runtime_error(json + ": legs, leg_angles_deg and knee_sign disagree");
  }
  return info;
}

struct PolicyRuntime::Impl {
  std::vector<torch::Tensor> w, b;  // w stored [in, out] for addmm
};

PolicyRuntime::PolicyRuntime(const std::string& path) : info_(readPolicyInfo(path)), impl_(std::make_unique<Impl>()) {
  if (!std::ifstream(info_.weights_path).good()) {
    throw std::runtime_error("policy weights '" + info_.weights_path + "' do not exist or are unreadable");
  }
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(info_.weights_path);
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
    impl_->w.push_back(w.to(torch::kFloat32).t().contiguous());
    impl_->b.push_back(b.to(torch::kFloat32).contiguous());
    in = out;
  }
}

PolicyRuntime::~PolicyRuntime() = default;

void PolicyRuntime::act(const float* obs, int rows, float* out) const {
  const std::size_t n = static_cast<std::size_t>(rows) * info_.obs_dim;
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(obs[i])) throw std::invalid_argument("PolicyRuntime::act: observation is not finite");
  }
  c10::InferenceMode guard;
  torch::Tensor h = torch::from_blob(const_cast<float*>(obs), {rows, info_.obs_dim});
  const std::size_t layers = impl_->w.size();
  for (std::size_t k = 0; k < layers; ++k) {
    h = torch::addmm(impl_->b[k], h, impl_->w[k]);
    h = (k + 1 < layers) ? torch::relu(h) : torch::tanh(h).clamp(-1.0, 1.0);
  }
  h = h.contiguous();
  std::memcpy(out, h.data_ptr<float>(), sizeof(float) * rows * info_.act_dim);
}

}  // namespace agsp::leg_controller
