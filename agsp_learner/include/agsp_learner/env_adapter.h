#pragma once

#include <string>
#include <vector>

#include "agsp_leg_controller/module_view.h"
#include "agsp_sim/ant_env.h"

namespace agsp::learner {

/// \brief The module view for the legs of a sim model (mount angles and knee signs).
leg_controller::ModuleView makeModuleView(const std::vector<sim::LegInfo>& legs,
                                          int neighbours = 0);

/// \brief Copies the sim's raw state into the module view's input (no allocation once sized).
void toRobotState(const sim::AntState& in, leg_controller::RobotState* out);

/// \brief Who acts: N modules sharing one actor (A-CTDE) or one centralized agent.
enum class AgentKind { kModules, kCentralized };

/// \brief Parses a --method value: baseline | agsp -> modules, centralized -> centralized.
/// Throws std::invalid_argument naming the allowed values.
AgentKind agentKindOf(const std::string& method);

/// \brief The policy's side of the env: `rows()` observations of `obsDim()` per step and the
/// mapping of `rows() x actDim()` policy actions to the env's action vector.
class AgentInterface {
 public:
  /// \brief `neighbours`: the modules' view (ModuleView: 0 full, K local).
  AgentInterface(const std::vector<sim::LegInfo>& legs, AgentKind kind, int neighbours = 0);
  AgentKind kind() const { return kind_; }
  int rows() const { return kind_ == AgentKind::kModules ? view_.legs() : 1; }
  int obsDim() const { return kind_ == AgentKind::kModules ? view_.obsDim() : view_.centralizedObsDim(); }
  int actDim() const { return kind_ == AgentKind::kModules ? 2 : view_.envActionDim(); }
  const leg_controller::ModuleView& view() const { return view_; }
  /// \brief Writes rows() x obsDim() values; dv (3 values, world frame) may be null.
  void observe(const sim::AntState& s, const double* dv, float* obs);
  /// \brief rows() x actDim() policy actions -> the env's 2N actions.
  void toEnv(const float* act, double* env_action) const;
  /// \brief Inverse of toEnv: the env's 2N actions -> rows() x actDim() policy actions.
  void fromEnv(const double* env_action, float* act) const;

 private:
  AgentKind kind_;
  leg_controller::ModuleView view_;
  leg_controller::RobotState state_;
};

}  // namespace agsp::learner
