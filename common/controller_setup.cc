#include "ikinqp_common/controller_setup.h"

namespace ikinqp::config {

std::vector<ArmDescription> arm_descriptions(const Scenario& scenario) {
  std::vector<ArmDescription> arms;
  for (const ArmConfig& a : scenario.arms) {
    ArmDescription d;
    d.name = a.name;
    d.urdf_xml = a.urdf_xml;
    d.root_link = a.root_link;
    d.tip_link = a.tip_link;
    d.base = a.base;
    for (const LinkShape& s : a.collision.shapes) d.shapes.emplace_back(s.link, s.shape);
    d.excluded = a.collision.excluded;
    d.q_posture = a.q_posture;
    arms.push_back(std::move(d));
  }
  return arms;
}

std::vector<WorldShape> world_shapes(const Scenario& scenario) {
  std::vector<WorldShape> shapes;
  for (const EnvironmentShape& e : scenario.environment) shapes.push_back({e.name, e.shape});
  return shapes;
}

std::unique_ptr<Controller> make_controller(const Scenario& scenario) {
  return std::make_unique<Controller>(arm_descriptions(scenario), world_shapes(scenario),
                                      scenario.controller, 1.0 / scenario.rate);
}

Eigen::VectorXd initial_configuration(const Scenario& scenario) {
  std::size_t n = 0;
  for (const ArmConfig& a : scenario.arms) n += a.q_init.size();
  Eigen::VectorXd q(static_cast<Eigen::Index>(n));
  Eigen::Index k = 0;
  for (const ArmConfig& a : scenario.arms) {
    for (double v : a.q_init) q[k++] = v;
  }
  return q;
}

}  // namespace ikinqp::config
