#pragma once

#include <memory>
#include <string>
#include <vector>

namespace agsp::leg_controller {

/// \brief The JSON sidecar of an exported policy (policy.json next to policy.pt).
struct PolicyInfo {
  int format_version = 1;
  std::string method;            ///< baseline | agsp | centralized
  int legs = 0;
  int obs_dim = 0;
  int act_dim = 0;
  std::vector<int> hidden;
  std::vector<double> leg_angles_deg;  ///< mount angles in leg order
  std::vector<double> knee_sign;
  /// The module view it was trained with: "full" (every leg; exports without the field) or
  /// "local" with `neighbours` legs on each side (ModuleView), which runs on any leg count.
  std::string module_view = "full";
  int neighbours = 0;
  /// An agsp policy's predictor tokens: "body" (whole-body, tied to the leg count; exports
  /// without the field) or "pooled" (any body); empty for other methods.
  std::string predictor_tokens;
  long env_steps = 0;            ///< training steps when exported
  std::string weights_path;      ///< absolute path of the weights file
  /// The weights file's checksum (leg_controller::checksumHex) as exported; empty in exports
  /// that predate it (then the file is not checked).
  std::string weights_fnv1a;
  bool centralized() const { return method == "centralized"; }
};

/// \brief Reads and validates a policy sidecar; `path` is a run directory or the .json file.
/// Throws std::runtime_error naming the file and the missing or malformed field.
PolicyInfo readPolicyInfo(const std::string& path);

/// \brief Runs an exported actor: obs (rows x obs_dim) -> actions in [-1, 1] (rows x act_dim).
///
/// Loads LibTorch weights written by agsp_learner (layers.K.weight [out, in], layers.K.bias),
/// checks them against the sidecar, copies them into plain arrays and runs the MLP with
/// preallocated scratch (no allocation per call once reserve() covers the rows; LibTorch is
/// only used to read the file), clamping the output. Non-finite input is rejected, never run.
/// act() uses internal scratch: one caller at a time (each controller owns its runtime).
class PolicyRuntime {
 public:
  /// \brief Throws std::runtime_error on a missing file or mismatched dimensions.
  explicit PolicyRuntime(const std::string& path);
  ~PolicyRuntime();
  PolicyRuntime(const PolicyRuntime&) = delete;
  PolicyRuntime& operator=(const PolicyRuntime&) = delete;

  const PolicyInfo& info() const { return info_; }
  /// \brief Throws std::invalid_argument when an input value is not finite and std::range_error
  /// when an output is (finite weights and inputs can still overflow); `out` then holds no command.
  void act(const float* obs, int rows, float* out) const;
  /// \brief Sizes the scratch for `rows` rows (16 at construction).
  void reserve(int rows) const;

 private:
  struct Impl;
  PolicyInfo info_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace agsp::leg_controller
