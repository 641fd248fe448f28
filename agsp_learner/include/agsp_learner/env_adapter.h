#pragma once

#include "agsp_leg_controller/module_view.h"
#include "agsp_sim/ant_env.h"

namespace agsp::learner {

/// \brief The module view for the legs of a sim model (mount angles and knee signs).
leg_controller::ModuleView makeModuleView(const std::vector<sim::LegInfo>& legs);

/// \brief Copies the sim's raw state into the module view's input (no allocation once sized).
void toRobotState(const sim::AntState& in, leg_controller::RobotState* out);

}  // namespace agsp::learner
