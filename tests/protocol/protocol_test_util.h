// Shared by the protocol tests: two small hand-made arms (limits known to the test, not read from
// a URDF), one valid message of each type for them, and byte patches in LCM's wire format
// (big-endian; offsets computed from the .lcm layouts, independently of the code under test).
#pragma once

#include <array>
#include <cstdint>
#include <cstring>
#include <ikinqp/command_t.hpp>
#include <ikinqp/obstacle_t.hpp>
#include <ikinqp/state_t.hpp>
#include <ikinqp/waypoint_t.hpp>
#include <limits>
#include <string>
#include <vector>

#include "ikinqp_protocol/decoder.h"

namespace ikinqp::protocol::testing {

using Bytes = std::vector<std::uint8_t>;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// "left": 2 joints, the second continuous and unlimited in speed; "right": 3 joints.
inline std::vector<ArmInfo> toy_arms() {
  ArmInfo left{"left", 2, {"base", "upper", "tip"}, {-1.0, -kInf}, {1.0, kInf}, {2.0, kInf}};
  ArmInfo right{"right",        3, {"base", "forearm", "hand"}, {-2.0, -0.5, 0.0}, {2.0, 0.5, 3.0},
                {1.0, 1.5, 3.0}};
  return {left, right};
}

template <typename Message>
Bytes encode(const Message& m) {
  Bytes b(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

inline int size_of(const Bytes& b) {
  return static_cast<int>(b.size());
}

// Arms in the reverse of the scenario order (the decoder maps them by name), at mid-range.
inline ikinqp::state_t valid_state(const std::vector<ArmInfo>& arms, int contacts = 1) {
  ikinqp::state_t s{};
  s.utime = 1000;
  s.sender = 77;
  s.step = 5;
  s.command_cycle = 4;
  for (auto a = arms.rbegin(); a != arms.rend(); ++a) {
    ikinqp::arm_state_t m{};
    m.name = a->name;
    m.dof = a->dof;
    for (int j = 0; j < a->dof; ++j) {
      m.q.push_back(0.1 * (j + 1));
      m.qd.push_back(-0.05 * (j + 1));
      m.tau.push_back(1.5);
    }
    s.arms.push_back(m);
  }
  s.num_arms = static_cast<std::int32_t>(s.arms.size());
  for (int k = 0; k < contacts; ++k) {
    ikinqp::contact_t c{};
    c.geom_a = "left/upper/0";
    c.geom_b = "world/floor";
    c.distance = -0.001;
    c.position[0] = 0.3, c.position[1] = 0.1, c.position[2] = 0.0;
    s.contacts.push_back(c);
  }
  s.num_contacts = contacts;
  s.contact_steps = 3;
  s.holding = false;
  return s;
}

inline ikinqp::command_t valid_command(const std::vector<ArmInfo>& arms) {
  ikinqp::command_t c{};
  c.utime = 2000;
  c.cycle = 9;
  c.state_step = 5;
  for (const ArmInfo& a : arms) {
    ikinqp::arm_command_t m{};
    m.name = a.name;
    m.dof = a.dof;
    m.q_ref.assign(static_cast<std::size_t>(a.dof), 0.2);
    m.qd_ref.assign(static_cast<std::size_t>(a.dof), -0.1);
    m.qdd_ref.assign(static_cast<std::size_t>(a.dof), 3.0);
    c.arms.push_back(m);
  }
  c.num_arms = static_cast<std::int32_t>(c.arms.size());
  return c;
}

inline ikinqp::waypoint_t valid_waypoint() {
  ikinqp::waypoint_t w{};
  w.utime = 3000;
  w.id = 12;
  w.arm = "right";
  w.position[0] = 0.5, w.position[1] = -0.1, w.position[2] = 0.4;
  w.orientation[0] = 0.5, w.orientation[1] = 0.5, w.orientation[2] = -0.5, w.orientation[3] = 0.5;
  w.duration = 2.0;
  w.mode = ikinqp::waypoint_t::APPEND;
  return w;
}

inline ikinqp::obstacle_t valid_obstacle() {
  ikinqp::obstacle_t o{};
  o.utime = 4000;
  o.id = 3;
  o.action = ikinqp::obstacle_t::ADD;
  o.shape = ikinqp::obstacle_t::BOX;
  o.position[0] = -0.25, o.position[1] = 0.2, o.position[2] = 0.5;
  o.orientation[0] = 1.0;
  o.velocity[0] = 0.1;
  o.size[0] = 0.1, o.size[1] = 0.2, o.size[2] = 0.3;
  o.arm = "left";
  o.link = "upper";
  return o;
}

// Appends one primitive to an OBSTACLE SET (every array and count kept consistent).
inline void add_primitive(ikinqp::obstacle_t& m, std::int8_t shape, std::array<double, 3> size,
                          std::array<double, 3> position,
                          std::array<double, 4> orientation = {1, 0, 0, 0}) {
  m.shapes.push_back(shape);
  m.positions.insert(m.positions.end(), position.begin(), position.end());
  m.orientations.insert(m.orientations.end(), orientation.begin(), orientation.end());
  m.sizes.insert(m.sizes.end(), size.begin(), size.end());
  m.num_primitives = static_cast<std::int32_t>(m.shapes.size());
  m.num_position_values = static_cast<std::int32_t>(m.positions.size());
  m.num_orientation_values = static_cast<std::int32_t>(m.orientations.size());
  m.num_size_values = static_cast<std::int32_t>(m.sizes.size());
}

// SET `id` of n spheres of 1 cm radius, 5 cm apart along x at z = 0.5 m, moving at 0.1 m/s
// along y.
inline ikinqp::obstacle_t sphere_set(int id, int n) {
  ikinqp::obstacle_t m{};
  m.utime = 5000;
  m.id = id;
  m.action = ikinqp::obstacle_t::SET;
  m.orientation[0] = 1.0;
  m.velocity[1] = 0.1;
  for (int i = 0; i < n; ++i) {
    add_primitive(m, ikinqp::obstacle_t::SPHERE, {0.01, 0, 0}, {0.05 * i, 0, 0.5});
  }
  return m;
}

// Big-endian writes into an encoded packet.
inline void put_i32(Bytes& b, std::size_t at, std::int32_t v) {
  const auto u = static_cast<std::uint32_t>(v);
  for (int i = 0; i < 4; ++i) b.at(at + i) = static_cast<std::uint8_t>(u >> (24 - 8 * i));
}
inline void put_f64(Bytes& b, std::size_t at, double v) {
  std::uint64_t u = 0;
  std::memcpy(&u, &v, 8);
  for (int i = 0; i < 8; ++i) b.at(at + i) = static_cast<std::uint8_t>(u >> (56 - 8 * i));
}

// Offsets in the wire format (8-byte fingerprint first).
constexpr std::size_t kHash = 8;
constexpr std::size_t kStateNumArms = kHash + 4 * 8;    // after utime, sender, step, cycle
constexpr std::size_t kCommandNumArms = kHash + 3 * 8;  // after utime, cycle, state_step
constexpr std::size_t kWaypointArm = kHash + 2 * 8;     // length of `arm`
// length of `arm`: after utime, id, action, shape and 13 doubles
constexpr std::size_t kObstacleArm = kHash + 8 + 4 + 1 + 1 + 13 * 8;

// Offset of field `name_len` (the string length) of arm record 0 and of its dof.
inline std::size_t first_arm(std::size_t num_arms_at) {
  return num_arms_at + 4;
}
inline std::size_t dof_of_arm(std::size_t arm_at, const std::string& name) {
  return arm_at + 4 + name.size() + 1;
}

}  // namespace ikinqp::protocol::testing
