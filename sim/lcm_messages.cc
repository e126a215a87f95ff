#include "lcm_messages.h"

#include <algorithm>
#include <cmath>

#include "ikinqp_protocol/limits.h"

#include "ikinqp_common/obstacle_time.h"

namespace ikinqp::sim {

ikinqp::state_t to_message(const SimState& s, std::int64_t sender,
                           const protocol::RefusalCounts& refusals) {
  ikinqp::state_t m{};
  m.utime = std::llround(s.time * 1e6);
  m.sender = sender;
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
  // At most what a receiver takes (protocol::kMaxContacts); contact_steps still counts them all.
  const std::size_t contacts =
      std::min(s.contacts.size(), static_cast<std::size_t>(protocol::kMaxContacts));
  m.num_contacts = static_cast<std::int32_t>(contacts);
  for (std::size_t k = 0; k < contacts; ++k) {
    const Contact& c = s.contacts[k];
    ikinqp::contact_t cm{};
    cm.geom_a = c.geom_a;
    cm.geom_b = c.geom_b;
    cm.distance = c.distance;
    for (int i = 0; i < 3; ++i) cm.position[i] = c.position[i];
    m.contacts.push_back(std::move(cm));
  }
  m.contact_steps = s.contact_steps;
  m.holding = s.holding;
  m.num_refusal_codes = protocol::kNumRefusals;
  m.refusals.assign(refusals.begin(), refusals.end());
  return m;
}

Command to_command(const protocol::CommandInput& in, const std::vector<ArmLayout>& arms) {
  Command out;
  out.cycle = in.cycle;
  for (std::size_t k = 0; k < arms.size(); ++k) {
    const auto n = static_cast<std::size_t>(arms[k].dofs());
    const auto* q = in.q_ref[k].data();
    const auto* qd = in.qd_ref[k].data();
    const auto* qdd = in.qdd_ref[k].data();
    out.arms.push_back({static_cast<int>(k), std::vector<double>(q, q + n),
                        std::vector<double>(qd, qd + n), std::vector<double>(qdd, qdd + n)});
  }
  return out;
}

namespace {

ObstacleSpec to_spec(const protocol::ObstacleInput& in, const Eigen::Isometry3d& pose) {
  Shape shape = in.shape;
  shape.pose = pose * shape.pose;
  return obstacle_spec(shape, in.velocity);
}

}  // namespace

std::string apply_obstacle(const protocol::ObstacleInput& in,
                           const std::vector<protocol::ArmInfo>& arms, ObstaclePool& pool,
                           double now, std::span<const Shape> set_shapes) {
  using A = protocol::ObstacleAction;
  // Moved on from the time it holds at to now, as the daemon does.
  const Eigen::Vector3d lead =
      config::obstacle_lead(in.utime, std::llround(now * 1e6)) * in.velocity;
  Eigen::Isometry3d pose = in.pose;
  pose.translation() += lead;
  switch (in.action) {
    case A::kAdd:
      return pool.add(in.id, to_spec(in, pose));
    case A::kMove:
      return pool.move(in.id, pose.translation(), Eigen::Quaterniond(pose.linear()), in.velocity);
    case A::kRemove:
      return pool.remove(in.id);
    case A::kAttach: {
      const protocol::ArmInfo& arm = arms[static_cast<std::size_t>(in.arm)];
      return pool.attach(in.id, arm.name, arm.links[static_cast<std::size_t>(in.link)]);
    }
    case A::kDetach:
      return pool.detach(in.id);
    case A::kClear:
      pool.clear();
      return {};
    case A::kSet: {
      std::vector<Shape> shapes(set_shapes.begin(), set_shapes.end());
      for (Shape& shape : shapes) shape.pose.translation() += lead;
      return pool.set(in.id, shapes, in.velocity);
    }
  }
  return "unknown action";
}

}  // namespace ikinqp::sim
