// From a scenario file to a controller: the one place that maps config structs onto the core.
#pragma once

#include <memory>

#include "ikinqp/controller.h"
#include "ikinqp_common/scenario.h"

namespace ikinqp::config {

std::vector<ArmDescription> arm_descriptions(const Scenario& scenario);
std::vector<WorldShape> world_shapes(const Scenario& scenario);

// The controller of a scenario at its rate (dt = 1 / rate). Throws what the core throws.
std::unique_ptr<Controller> make_controller(const Scenario& scenario);

// The scenario's initial configuration, all arms stacked [rad].
Eigen::VectorXd initial_configuration(const Scenario& scenario);

}  // namespace ikinqp::config
