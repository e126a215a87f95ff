#include "lcm_messages.h"

#include <cmath>

#include "ikinqp_common/obstacle_time.h"

namespace ikinqp::sim {

ikinqp::state_t to_message(const SimState& s) {
  ikinqp::state_t m{};
  m.utime = std::llround(s.time * 1e6);
  m.step = s.step;
  m.command_cycle = s.command_cycle;
  m.num_arms = static_cast<std::int32_t>(s.arms.size());
  for (const ArmState& a : s.arms) {
    ikinqp::arm_state_t am{};
    am.name = a.name;
    am.dof = static_cast<std::int32_t>(a.q.size());
    am.q = a.q;
    am.qd = a.qd;
    am.tau = a.tau;
    m.arms.push_back(std::move(am));
  }
  m.num_contacts = static_cast<std::int32_t>(s.contacts.size());
  for (const Contact& c : s.contacts) {
    ikinqp::contact_t cm{};
    cm.geom_a = c.geom_a;
    cm.geom_b = c.geom_b;
    cm.distance = c.distance;
    for (int i = 0; i < 3; ++i) cm.position[i] = c.position[i];
    m.contacts.push_back(std::move(cm));
  }
  m.contact_steps = s.contact_steps;
  m.holding = s.holding;
  return m;
}

std::string from_message(const ikinqp::command_t& msg, const std::vector<ArmLayout>& arms,
                         Command& out) {
  out.cycle = msg.cycle;
  out.arms.clear();
  if (msg.num_arms != static_cast<std::int32_t>(msg.arms.size())) return "num_arms mismatch";
  for (const ikinqp::arm_command_t& a : msg.arms) {
    int index = -1;
    for (std::size_t k = 0; k < arms.size(); ++k) {
      if (arms[k].name == a.name) index = static_cast<int>(k);
    }
    if (index < 0) return "unknown arm '" + a.name + "'";
    if (a.dof != arms[index].dofs()) {
      return "arm '" + a.name + "': dof " + std::to_string(a.dof) + ", expected " +
             std::to_string(arms[index].dofs());
    }
    out.arms.push_back({index, a.q_ref, a.qd_ref, a.qdd_ref});
  }
  return {};
}

std::string apply_obstacle(const ikinqp::obstacle_t& msg, ObstaclePool& pool, double now) {
  const Eigen::Vector3d v(msg.velocity[0], msg.velocity[1], msg.velocity[2]);
  // Moved on from the time it holds at to now, as the daemon does.
  const double lead = config::obstacle_lead(msg.utime, std::llround(now * 1e6));
  const Eigen::Vector3d p =
      Eigen::Vector3d(msg.position[0], msg.position[1], msg.position[2]) + lead * v;
  const Eigen::Quaterniond q(msg.orientation[0], msg.orientation[1], msg.orientation[2],
                             msg.orientation[3]);
  switch (msg.action) {
    case ikinqp::obstacle_t::ADD: {
      ObstacleSpec spec;
      switch (msg.shape) {
        case ikinqp::obstacle_t::SPHERE:
          spec.type = ShapeType::kSphere;
          break;
        case ikinqp::obstacle_t::CAPSULE:
          spec.type = ShapeType::kCapsule;
          break;
        case ikinqp::obstacle_t::BOX:
          spec.type = ShapeType::kBox;
          break;
        case ikinqp::obstacle_t::CYLINDER:
          spec.type = ShapeType::kCylinder;
          break;
        default:
          return "unknown shape " + std::to_string(msg.shape);
      }
      spec.size = Eigen::Vector3d(msg.size[0], msg.size[1], msg.size[2]);
      spec.position = p;
      spec.orientation = q;
      spec.velocity = v;
      return pool.add(msg.id, spec);
    }
    case ikinqp::obstacle_t::MOVE:
      return pool.move(msg.id, p, q, v);
    case ikinqp::obstacle_t::REMOVE:
      return pool.remove(msg.id);
    case ikinqp::obstacle_t::ATTACH:
      return pool.attach(msg.id, msg.arm, msg.link);
    case ikinqp::obstacle_t::DETACH:
      return pool.detach(msg.id);
    case ikinqp::obstacle_t::CLEAR:
      pool.clear();
      return {};
    default:
      return "unknown action " + std::to_string(msg.action);
  }
}

}  // namespace ikinqp::sim
