// One Gen3 from the installed description, the floor, a sphere dropped beside the arm and one
// waypoint; the caller's own loop runs the controller until the tip is there. Exit 0 when the
// waypoint is reached with every pair at d_buff or more.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "ikinqp/controller.h"
#include "ikinqp_common/scenario.h"

int main() {
  const std::string dir = IKINQP_DATA_DIR "/gen3/";
  std::ifstream file(dir + "gen3.urdf");
  std::stringstream urdf;
  urdf << file.rdbuf();

  ikinqp::ArmDescription arm;
  arm.name = "arm";
  arm.urdf_xml = urdf.str();
  const auto collision = ikinqp::config::load_collision(
      dir + "gen3_collision.yaml", ikinqp::config::urdf_link_names(arm.urdf_xml, "gen3.urdf"));
  for (const auto& s : collision.shapes) arm.shapes.emplace_back(s.link, s.shape);
  arm.excluded = collision.excluded;

  ikinqp::ControllerSettings settings;  // d_buff = 0.02 m
  settings.acceleration_limit = 10.0;   // [rad/s^2]
  const double dt = 0.001;              // [s]
  ikinqp::Controller controller({arm}, {{"floor", ikinqp::Shape::half_space({0, 0, 1}, 0.0)}},
                                settings, dt);
  Eigen::VectorXd q(7);
  q << 0.0, 0.2618, 3.1416, -2.2689, 0.0, 0.9599, 1.5708;  // Kinova's "home" [rad]
  controller.reset(q);

  // A 0.08 m sphere beside the straight path of the tip.
  const Eigen::Isometry3d start = controller.tip_pose(0);
  ikinqp::Waypoint goal;
  goal.position = start.translation() + Eigen::Vector3d(0.0, 0.3, -0.15);
  goal.orientation = Eigen::Quaterniond(start.rotation());
  goal.duration = 3.0;  // [s]
  Eigen::Isometry3d ball = Eigen::Isometry3d::Identity();
  ball.translation() = start.translation() + Eigen::Vector3d(0.0, 0.15, -0.2);
  int id = -1;
  const auto added = controller.collision_world().add_obstacle(
      ikinqp::Shape::sphere({0, 0, 0}, 0.08), ball, Eigen::Vector3d::Zero(), id);
  const auto queued = controller.add_waypoint(0, goal);
  if (added != ikinqp::ObstacleStatus::kOk || queued != ikinqp::WaypointError::kNone) {
    std::printf("refused: %s, %s\n", ikinqp::obstacle_status_name(added),
                ikinqp::to_string(queued));
    return 1;
  }

  double min_distance = 1e9;  // [m]
  int cycles = 0;
  double error = 1e9;  // tip to waypoint [m]
  for (; cycles < 10000 && error > 1e-3; ++cycles) {
    const ikinqp::CycleOutcome outcome = controller.update();
    min_distance = std::min(min_distance, controller.stats().min_distance);
    error = (controller.tip_pose(0).translation() - goal.position).norm();
    if (cycles % 500 == 0 || outcome != ikinqp::CycleOutcome::kOk) {
      std::printf("t %.3f s  outcome %s  min distance %.4f m  tip error %.4f m\n", cycles * dt,
                  ikinqp::to_string(outcome), controller.stats().min_distance, error);
    }
  }
  const bool reached = error <= 1e-3;
  const bool clear = min_distance >= settings.d_buff - 1e-4;
  std::printf("%s after %.3f s; min distance %.4f m (d_buff %.3f m): %s\n",
              reached ? "REACHED" : "NOT REACHED", cycles * dt, min_distance, settings.d_buff,
              clear ? "CLEARANCE HELD" : "CLEARANCE LOST");
  return reached && clear ? 0 : 1;
}
