// The daemon and the sim take exactly the same OBSTACLE messages, and hold the same solid for each:
// a seeded corpus (valid messages, borderline ones at both sides of every tolerance of rules.h,
// invalid ones, corrupted bytes) goes in order through both real receive paths:
//   daemon: LcmIo::on_packet (Decoder) -> Daemon::read (apply_obstacle / add_obstacle into the
//           controller's CollisionWorld), the verdict read from STATUS.refusals after write();
//   sim:    LcmBridge::on_obstacle_packet (Decoder) -> sim::apply_obstacle -> ObstaclePool, the
//           verdict from LcmBridge::refusals(), the solid from the slot's MuJoCo geom and mocap.
// Every message must get the same verdict (accepted, or the same refusal code). For an accepted ADD
// or MOVE, the solid the daemon hands its CollisionWorld (the decoded shape and pose, moved on by
// the lead of ikinqp_common/obstacle_time.h, as Daemon::add_obstacle does) must match the geom:
// type, sizes and world pose to 1e-12 (a capsule of no length is a MuJoCo sphere). OBSTACLE SET
// likewise: the same verdict, the same count, every primitive the same solid.
// WAYPOINT: the daemon's decode plus Controller::add_waypoint must take exactly what the tools'
// check (Decoder::check_waypoint on the message before encoding) takes, with the same code.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <ikinqp/obstacle_t.hpp>
#include <ikinqp/waypoint_t.hpp>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "daemon.h"
#include "ikinqp_common/obstacle_time.h"
#include "ikinqp_common/scenario.h"
#include "ikinqp_protocol/decoder.h"
#include "ikinqp_protocol/rules.h"
#include "lcm_bridge.h"
#include "lcm_messages.h"
#include "mjcf_builder.h"
#include "simulator.h"

namespace ikinqp {
namespace {

using protocol::Refusal;
using Bytes = std::vector<std::uint8_t>;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEps = 1e-9;
constexpr double kTol = 1e-12;  // same solid in both

template <typename Message>
Bytes encode(const Message& m) {
  Bytes b(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

// The one code by which `after` exceeds `before` by exactly one, kNone when equal; -1 otherwise.
template <typename Counts>
int new_code(const Counts& before, const Counts& after) {
  int code = 0;
  for (std::size_t c = 0; c < before.size(); ++c) {
    const auto d = after[c] - before[c];
    if (d == 0) continue;
    if (d != 1 || code != 0) return -1;
    code = static_cast<int>(c);
  }
  return code;
}

// --- The corpus ------------------------------------------------------------------------------

class Corpus {
 public:
  Corpus(std::uint64_t seed, std::int64_t now_us, std::vector<protocol::ArmInfo> arms)
      : rng_(seed), now_us_(now_us), arms_(std::move(arms)) {}

  double uniform(double lo, double hi) { return std::uniform_real_distribution<>(lo, hi)(rng_); }
  int pick(int n) { return std::uniform_int_distribution<>(0, n - 1)(rng_); }
  bool chance(double p) { return uniform(0.0, 1.0) < p; }
  template <typename T>
  T one_of(std::initializer_list<T> values) {
    return values.begin()[pick(static_cast<int>(values.size()))];
  }

  // |v| plainly inside, at the bound, just either side of it, zero, or not finite; along a random
  // direction or exactly an axis.
  void vector3(double out[3], double inside, double bound) {
    Eigen::Vector3d u = Eigen::Vector3d(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
    if (u.norm() < 1e-3 || chance(0.1)) u = Eigen::Vector3d::Unit(pick(3)) * one_of({1.0, -1.0});
    u.normalize();
    double r = uniform(0.0, inside);
    switch (pick(12)) {
      case 0:
        r = one_of({bound - kEps, bound, bound + kEps, bound * (1 + 1e-15)});
        break;
      case 1:
        r = 0.0;
        break;
      default:
        break;
    }
    for (int i = 0; i < 3; ++i) out[i] = r * u[i];
    if (chance(0.04)) out[pick(3)] = one_of({kNaN, kInf, -kInf, 1e308, -1e308});
  }

  // A random rotation with |q| at, inside or beyond 1 +- the tolerance.
  void quaternion(double q[4]) {
    Eigen::Vector4d v(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
    if (v.norm() < 1e-3) v = Eigen::Vector4d(1, 0, 0, 0);
    if (chance(0.1)) v = Eigen::Vector4d(one_of({1.0, -1.0}), 0, 0, 0);
    v.normalize();
    const double t = protocol::kUnitQuaternionTolerance;
    double s = 1.0;
    switch (pick(8)) {
      case 0:
        s = one_of({1 + t - kEps, 1 - t + kEps, 1 + t + kEps, 1 - t - kEps});
        break;
      case 1:
        s = one_of({1 + t, 1 - t, 1 + 0.5 * t, 2.0, 0.5, 0.0, -1.0});
        break;
      default:
        break;
    }
    for (int i = 0; i < 4; ++i) q[i] = s * v[i];
    if (chance(0.03)) q[pick(4)] = one_of({kNaN, kInf, 1e308, 1e-308});
  }

  double size() {
    const double m = protocol::kMaxObstacleSize;
    switch (pick(10)) {
      case 0:
        return one_of({0.0, -0.0, m, m - kEps, m + kEps, 1e-300, 5e-324, 1e-13, 1e-200});
      case 1:
        return one_of({-1.0, -1e-300, kNaN, kInf, -kInf, 1e308, 6.0});
      default:
        return uniform(0.01, 0.5);
    }
  }

  std::int64_t utime() {
    switch (pick(6)) {
      case 0:
        return now_us_ - one_of<std::int64_t>({0, 1, 50000, 99999, 100000, 100001, 250000});
      case 1:
        return one_of<std::int64_t>({now_us_ + 1000, 0, -1,
                                     std::numeric_limits<std::int64_t>::max(),
                                     std::numeric_limits<std::int64_t>::min() + 1});
      default:
        return now_us_ - pick(100000);
    }
  }

  ikinqp::obstacle_t obstacle() {
    using O = ikinqp::obstacle_t;
    ikinqp::obstacle_t m{};
    m.utime = utime();
    // A few ids that fill the pool (16 slots), some never added, some negative.
    m.id = chance(0.9) ? pick(20) : one_of({-1, -100, 1000, std::numeric_limits<int>::max()});
    const int a = pick(100);
    m.action = a < 45   ? O::ADD
               : a < 70 ? O::MOVE
               : a < 77 ? O::REMOVE
               : a < 87 ? O::ATTACH
               : a < 95 ? O::DETACH
               : a < 96 ? O::CLEAR
                        : static_cast<std::int8_t>(one_of({6, 7, -1, 127, -128}));
    m.shape = chance(0.95) ? static_cast<std::int8_t>(pick(4))
                           : static_cast<std::int8_t>(one_of({4, 5, -1, 100}));
    vector3(m.position, 1.5, protocol::kWorkspaceRadius);
    quaternion(m.orientation);
    if (chance(0.5)) {
      for (double& v : m.velocity) v = 0.0;
    } else {
      vector3(m.velocity, 1.0, protocol::kMaxObstacleSpeed);
    }
    for (double& s : m.size) s = size();
    const protocol::ArmInfo& arm = arms_[static_cast<std::size_t>(pick(2))];
    m.arm = chance(0.9) ? arm.name : one_of<std::string>({"", "nobody", "LEFT", "left "});
    m.link = chance(0.85)
                 ? arm.links[static_cast<std::size_t>(pick(static_cast<int>(arm.links.size())))]
                 : one_of<std::string>({"", "world", "Shoulder_link", "tip"});
    return m;
  }

  // An OBSTACLE SET: mostly plainly valid primitives of every shape, some sets with one
  // borderline or bad primitive (the generators above), some ids or counts out of range.
  ikinqp::obstacle_t obstacle_set(int sets, int capacity) {
    using O = ikinqp::obstacle_t;
    ikinqp::obstacle_t m{};
    m.utime = utime();
    m.action = O::SET;
    m.id = chance(0.9) ? pick(sets) : one_of({sets, -1, 1000});
    m.orientation[0] = 1.0;
    if (chance(0.5)) vector3(m.velocity, 1.0, protocol::kMaxObstacleSpeed);
    const int n = chance(0.9) ? pick(capacity + 1) : one_of({0, capacity, capacity + 1});
    const int bad = chance(0.3) && n > 0 ? pick(n) : -1;  // the primitive from the edge cases
    for (int i = 0; i < n; ++i) {
      double p[3], q[4], z[3];
      if (i == bad) {
        vector3(p, 1.5, protocol::kWorkspaceRadius);
        quaternion(q);
        for (double& v : z) v = size();
      } else {
        for (double& v : p) v = uniform(-1.5, 1.5);
        Eigen::Vector4d v(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
        v /= std::max(v.norm(), 1e-3);
        for (int k = 0; k < 4; ++k) q[k] = v[k];
        for (double& x : z) x = uniform(0.01, 0.3);
      }
      m.shapes.push_back(i == bad && chance(0.2) ? static_cast<std::int8_t>(one_of({4, -1}))
                                                 : static_cast<std::int8_t>(pick(4)));
      m.positions.insert(m.positions.end(), p, p + 3);
      m.orientations.insert(m.orientations.end(), q, q + 4);
      m.sizes.insert(m.sizes.end(), z, z + 3);
    }
    m.num_primitives = n;
    m.num_position_values = 3 * n;
    m.num_orientation_values = 4 * n;
    m.num_size_values = 3 * n;
    return m;
  }

  ikinqp::waypoint_t waypoint() {
    ikinqp::waypoint_t m{};
    m.utime = now_us_;
    m.id = id_++;
    const protocol::ArmInfo& arm = arms_[static_cast<std::size_t>(pick(2))];
    m.arm = chance(0.93) ? arm.name
                         : one_of<std::string>({"", "nobody", "Right", std::string("left\0x", 6),
                                                std::string(protocol::kMaxNameLength + 1, 'a')});
    vector3(m.position, 1.0, protocol::kWorkspaceRadius);
    quaternion(m.orientation);
    const double tmax = protocol::kMaxWaypointDuration;
    switch (pick(8)) {
      case 0:
        m.duration = one_of({0.0, -0.0, -1.0, 1e-300, tmax, tmax + 1e-3, tmax * 2});
        break;
      case 1:
        m.duration = one_of({kNaN, kInf, -kInf, 5e-324, 1e308});
        break;
      default:
        m.duration = uniform(0.1, 20.0);
        break;
    }
    m.mode = chance(0.95) ? static_cast<std::int8_t>(pick(2))
                          : static_cast<std::int8_t>(one_of({2, -1, 127}));
    return m;
  }

  // Some packets cut short or of another type: the wire scan refuses them.
  void corrupt(Bytes& b) {
    if (chance(0.5)) {
      b.resize(static_cast<std::size_t>(pick(static_cast<int>(b.size()))));
    } else {
      b[static_cast<std::size_t>(pick(8))] ^= static_cast<std::uint8_t>(1 + pick(255));
    }
  }

 private:
  std::mt19937_64 rng_;
  std::int64_t now_us_;
  std::vector<protocol::ArmInfo> arms_;
  std::int64_t id_ = 0;
};

// --- The solids ------------------------------------------------------------------------------

// A solid as both sides can state it: a capsule of no length is a sphere.
struct Solid {
  int type = mjGEOM_SPHERE;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // MuJoCo's geom_size convention
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
};

Solid core_solid(const Shape& shape, const Eigen::Isometry3d& body) {
  Solid s;
  s.pose = body * shape.pose;
  switch (shape.type) {
    case ShapeType::kSphere:
      s.size = {shape.radius, 0, 0};
      break;
    case ShapeType::kCapsule:
      s.type = mjGEOM_CAPSULE;
      s.size = {shape.radius, shape.half_length, 0};
      break;
    case ShapeType::kCylinder:
      s.type = mjGEOM_CYLINDER;
      s.size = {shape.radius, shape.half_length, 0};
      break;
    case ShapeType::kBox:
      s.type = mjGEOM_BOX;
      s.size = shape.half_extents;
      break;
    case ShapeType::kHalfSpace:
      s.type = -1;
      break;
  }
  return s;
}

// The world pose, type and size of geom g (on a mocap body).
Solid geom_solid(const sim::Simulator& sim, int g) {
  const mjModel& m = sim.model();
  const mjData& d = sim.data();
  const int mocap = m.body_mocapid[m.geom_bodyid[g]];
  const double* p = d.mocap_pos + 3 * mocap;
  const double* q = d.mocap_quat + 4 * mocap;
  const double* gp = m.geom_pos + 3 * g;
  const double* gq = m.geom_quat + 4 * g;
  Eigen::Isometry3d body = Eigen::Isometry3d::Identity();
  body.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  body.linear() = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
  Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
  local.translation() = Eigen::Vector3d(gp[0], gp[1], gp[2]);
  local.linear() = Eigen::Quaterniond(gq[0], gq[1], gq[2], gq[3]).normalized().toRotationMatrix();
  Solid out;
  out.type = m.geom_type[g];
  out.size = Eigen::Vector3d(m.geom_size[3 * g], m.geom_size[3 * g + 1], m.geom_size[3 * g + 2]);
  out.pose = body * local;
  return out;
}

// The geom of the pool slot holding obstacle `id`; false when no slot holds it.
bool sim_solid(sim::Simulator& sim, int id, Solid& out) {
  for (int slot = 0; slot < sim.obstacles().capacity(); ++slot) {
    const int g = mj_name2id(&sim.model(), mjOBJ_GEOM, sim::obstacle_slot_name(slot).c_str());
    if (g < 0 || sim.obstacles().obstacle_id(g) != id) continue;
    out = geom_solid(sim, g);
    return true;
  }
  return false;
}

// Empty when the same solid, else what differs.
std::string compare(Solid a, Solid b) {
  const auto as_sphere = [](Solid& s) {
    if (s.type == mjGEOM_CAPSULE && s.size[1] <= kTol) s.type = mjGEOM_SPHERE;
  };
  as_sphere(a);
  as_sphere(b);
  char text[256];
  if (a.type != b.type) {
    std::snprintf(text, sizeof(text), "type %d vs %d", a.type, b.type);
    return text;
  }
  const int used = a.type == mjGEOM_SPHERE ? 1 : a.type == mjGEOM_BOX ? 3 : 2;
  const double ds = (a.size - b.size).head(used).cwiseAbs().maxCoeff();
  const double dp = (a.pose.translation() - b.pose.translation()).cwiseAbs().maxCoeff();
  // A sphere has no orientation to agree on.
  const double dr =
      a.type == mjGEOM_SPHERE ? 0.0 : (a.pose.linear() - b.pose.linear()).cwiseAbs().maxCoeff();
  if (ds <= kTol && dp <= kTol && dr <= kTol) return {};
  std::snprintf(text, sizeof(text), "size %.3g, position %.3g, rotation %.3g apart", ds, dp, dr);
  return text;
}

// --- The receivers ---------------------------------------------------------------------------

class AgreementTest : public ::testing::Test {
 protected:
  AgreementTest()
      : sc_(with_sets(config::load_scenario(std::string(IKINQP_SOURCE_DIR) +
                                            "/config/scenario3_two_arms.yaml"))),
        daemon_(sc_, daemon_options()),
        sim_(sc_, sc_.controller.obstacle_capacity),
        bridge_(sim_, sc_.lcm, "memq://"),
        tool_(sc_) {
    // Both clocks at the same STATE time: the sim's, which the daemon then follows.
    for (int i = 0; i < 150; ++i) sim_.step();
    const ikinqp::state_t state = sim::to_message(sim_.state(), 42);
    now_us_ = state.utime;
    const Bytes b = encode(state);
    daemon_.io().on_packet(daemon::LcmIo::Channel::kState, b.data(), static_cast<int>(b.size()));
    daemon_.read();
    daemon_.write();
  }

  static constexpr int kSets = 2;
  static constexpr int kSetCapacity = 64;
  static config::Scenario with_sets(config::Scenario sc) {
    sc.controller.obstacle_sets = kSets;
    sc.controller.obstacle_set_capacity = kSetCapacity;
    return sc;
  }

  static daemon::Options daemon_options() {
    daemon::Options o;
    o.lockstep = true;
    o.lcm_url = "memq://";
    return o;
  }

  // The daemon's verdict on one packet: the refusal code STATUS counted, kNone, or -1.
  int daemon_verdict(daemon::LcmIo::Channel channel, const Bytes& b) {
    const std::vector<std::int64_t> before = daemon_.status().refusals;
    daemon_.io().on_packet(channel, b.data(), static_cast<int>(b.size()));
    daemon_.read();
    daemon_.write();
    return new_code(before, daemon_.status().refusals);
  }
  int sim_verdict(const Bytes& b) {
    const protocol::RefusalCounts before = bridge_.refusals();
    bridge_.on_obstacle_packet(b.data(), static_cast<int>(b.size()));
    return new_code(before, bridge_.refusals());
  }

  config::Scenario sc_;
  daemon::Daemon daemon_;
  sim::Simulator sim_;
  sim::LcmBridge bridge_;
  protocol::Decoder tool_;  // the tools' check, and the daemon's decode of the expected solid
  std::int64_t now_us_ = 0;
};

// "agreement: N WHAT, C COMPARED compared; verdicts: accepted .., <refusal> .., ..".
void print_verdicts(const char* what, int messages, const char* compared_what, int compared,
                    const std::map<int, int>& verdicts) {
  std::printf("agreement: %d %s, %d %s compared; verdicts:", messages, what, compared,
              compared_what);
  for (const auto& [code, n] : verdicts) {
    std::printf(" %s %d,",
                code <= 0 ? (code == 0 ? "accepted" : "?")
                          : protocol::refusal_name(static_cast<Refusal>(code)),
                n);
  }
  std::printf("\n");
}

std::string describe(const ikinqp::obstacle_t& m) {
  char text[512];
  std::snprintf(text, sizeof(text),
                "id %d action %d shape %d utime %lld p (%.17g %.17g %.17g) q (%.17g %.17g %.17g "
                "%.17g) v (%.17g %.17g %.17g) size (%.17g %.17g %.17g) arm '%s' link '%s'",
                m.id, m.action, m.shape, static_cast<long long>(m.utime), m.position[0],
                m.position[1], m.position[2], m.orientation[0], m.orientation[1], m.orientation[2],
                m.orientation[3], m.velocity[0], m.velocity[1], m.velocity[2], m.size[0], m.size[1],
                m.size[2], m.arm.c_str(), m.link.c_str());
  return text;
}

TEST_F(AgreementTest, DaemonAndSimTakeTheSameObstaclesAndHoldTheSameSolids) {
  constexpr int kMessages = 9000;
  Corpus corpus(0x5eed0b57, now_us_, tool_.arms());
  std::map<int, Shape> shapes;       // by sender id: the shape of its last accepted ADD
  std::map<int, int> verdicts;       // code -> count (0: accepted)
  std::map<int, int> accepted_adds;  // shape type -> count
  int disagreements = 0, solid_mismatches = 0, compared = 0, count_mismatches = 0;
  for (int i = 0; i < kMessages; ++i) {
    const ikinqp::obstacle_t m = corpus.obstacle();
    Bytes b = encode(m);
    const bool corrupted = corpus.chance(0.04);
    if (corrupted) corpus.corrupt(b);
    const int dv = daemon_verdict(daemon::LcmIo::Channel::kObstacle, b);
    const int sv = sim_verdict(b);
    ++verdicts[dv];
    if (dv != sv) {
      if (++disagreements <= 10) {
        ADD_FAILURE() << "message " << i << (corrupted ? " (corrupted)" : "") << ": daemon " << dv
                      << ", sim " << sv << ": " << describe(m);
      }
      continue;
    }
    const int in_world = daemon_.controller().collision_world().num_obstacles();
    if (in_world != sim_.obstacles().active() && ++count_mismatches <= 10) {
      ADD_FAILURE() << "message " << i << ": " << in_world << " obstacles in the daemon, "
                    << sim_.obstacles().active() << " in the sim";
    }
    if (dv != 0) continue;
    protocol::ObstacleInput in;
    protocol::Rejection why;
    ASSERT_TRUE(tool_.decode_obstacle(b.data(), static_cast<int>(b.size()), in, why))
        << "message " << i << ": accepted by both, refused by a Decoder: " << why.view();
    using A = protocol::ObstacleAction;
    if (in.action == A::kClear) shapes.clear();
    if (in.action == A::kRemove) shapes.erase(in.id);
    if (in.action != A::kAdd && in.action != A::kMove) continue;
    if (in.action == A::kAdd) {
      shapes[in.id] = in.shape;
      ++accepted_adds[static_cast<int>(in.shape.type)];
    }
    // What Daemon::add_obstacle and apply_obstacle hand the CollisionWorld.
    Eigen::Isometry3d pose = in.pose;
    pose.translation() += config::obstacle_lead(in.utime, now_us_) * in.velocity;
    Solid mine;
    ASSERT_TRUE(sim_solid(sim_, in.id, mine)) << "message " << i << ": no slot holds " << in.id;
    ASSERT_EQ(shapes.count(in.id), 1u) << "message " << i;
    const std::string diff = compare(core_solid(shapes[in.id], pose), mine);
    ++compared;
    if (!diff.empty() && ++solid_mismatches <= 10) {
      ADD_FAILURE() << "message " << i << ": " << diff << ": " << describe(m);
    }
  }
  print_verdicts("OBSTACLE messages", kMessages, "solids", compared, verdicts);
  EXPECT_EQ(disagreements, 0);
  EXPECT_EQ(solid_mismatches, 0);
  EXPECT_EQ(count_mismatches, 0);
  // The corpus reached what it was made for: every shape accepted, every obstacle refusal.
  for (int t = 0; t < 4; ++t) EXPECT_GT(accepted_adds[t], 50) << "shape " << t;
  for (Refusal r :
       {Refusal::kUndecodable, Refusal::kUnknownArm, Refusal::kNonFinite, Refusal::kOutOfRange,
        Refusal::kNonUnitQuaternion, Refusal::kBadSize, Refusal::kUnknownEnum,
        Refusal::kUnknownLink, Refusal::kUnknownId, Refusal::kFull, Refusal::kAttachment}) {
    EXPECT_GT(verdicts[protocol::wire(r)], 10) << protocol::refusal_name(r);
  }
  EXPECT_GT(compared, 2000);
}

// OBSTACLE SETs: the same verdict from both, and for an accepted one the same number of
// primitives, each the same solid (the daemon's CollisionWorld primitive, moved on by the lead,
// against the sim's set slot geom).
TEST_F(AgreementTest, DaemonAndSimTakeTheSameSetsAndHoldTheSamePrimitives) {
  constexpr int kMessages = 400;
  Corpus corpus(0x5e75, now_us_, tool_.arms());
  std::map<int, int> verdicts;  // code -> count (0: accepted)
  int disagreements = 0, mismatches = 0, compared = 0;
  const CollisionWorld& world = daemon_.controller().collision_world();
  for (int i = 0; i < kMessages; ++i) {
    const ikinqp::obstacle_t m = corpus.obstacle_set(kSets, kSetCapacity);
    const Bytes b = encode(m);
    const int dv = daemon_verdict(daemon::LcmIo::Channel::kObstacle, b);
    const int sv = sim_verdict(b);
    ++verdicts[dv];
    if (dv != sv) {
      if (++disagreements <= 10) {
        ADD_FAILURE() << "set " << i << ": daemon " << dv << ", sim " << sv << ": " << describe(m);
      }
      continue;
    }
    for (int set = 0; set < kSets; ++set) {
      const int n = world.obstacle_set_size(set);
      if (n != sim_.obstacles().set_size(set) && ++mismatches <= 10) {
        ADD_FAILURE() << "set " << i << ": set " << set << " holds " << n << " in the daemon, "
                      << sim_.obstacles().set_size(set) << " in the sim";
      }
      if (dv != 0 || set != m.id) continue;
      for (int e = 0; e < n; ++e) {
        const int g =
            mj_name2id(&sim_.model(), mjOBJ_GEOM, sim::obstacle_set_slot_name(set, e).c_str());
        ASSERT_GE(g, 0);
        const std::string diff =
            compare(core_solid(world.obstacle_set_shape(set, e), Eigen::Isometry3d::Identity()),
                    geom_solid(sim_, g));
        ++compared;
        if (!diff.empty() && ++mismatches <= 10) {
          ADD_FAILURE() << "set " << i << " primitive " << e << ": " << diff;
        }
      }
    }
  }
  print_verdicts("OBSTACLE SETs", kMessages, "primitives", compared, verdicts);
  EXPECT_EQ(disagreements, 0);
  EXPECT_EQ(mismatches, 0);
  EXPECT_GT(verdicts[0], 150);
  for (Refusal r : {Refusal::kTooLarge, Refusal::kNonFinite, Refusal::kOutOfRange,
                    Refusal::kNonUnitQuaternion, Refusal::kBadSize, Refusal::kUnknownId}) {
    EXPECT_GT(verdicts[protocol::wire(r)], 3) << protocol::refusal_name(r);
  }
  EXPECT_GT(compared, 3000);
}

// ATTACH to every link of every arm: both take it (the daemon's link index, the sim's body).
TEST_F(AgreementTest, EveryLinkOfEveryArmTakesAnAttachment) {
  using O = ikinqp::obstacle_t;
  int id = 0;
  for (const protocol::ArmInfo& arm : tool_.arms()) {
    for (const std::string& link : arm.links) {
      ikinqp::obstacle_t m{};
      m.utime = now_us_;
      m.id = id % 8;
      m.action = O::ADD;
      m.shape = O::SPHERE;
      m.orientation[0] = 1.0;
      m.position[0] = 1.0, m.position[2] = 0.5;
      m.size[0] = 0.05;
      m.arm = arm.name;
      m.link = link;
      EXPECT_EQ(daemon_verdict(daemon::LcmIo::Channel::kObstacle, encode(m)), 0);
      EXPECT_EQ(sim_verdict(encode(m)), 0);
      m.action = O::ATTACH;
      EXPECT_EQ(daemon_verdict(daemon::LcmIo::Channel::kObstacle, encode(m)), 0)
          << arm.name << "/" << link;
      EXPECT_EQ(sim_verdict(encode(m)), 0) << arm.name << "/" << link;
      ++id;
    }
  }
  EXPECT_GT(id, 10);
}

// The tool's check (the message before encoding) and the daemon's decode plus
// Controller::add_waypoint agree on every waypoint: accepted, or refused with the same code. Two
// names differ by design: one longer than the wire allows is too large on the wire and unknown to
// the check; one with a NUL inside is unknown to the check, while lcm-gen's encoder sends it cut
// at the NUL (it writes c_str()), so the daemon judges the cut name.
TEST_F(AgreementTest, ToolCheckAndDaemonTakeTheSameWaypoints) {
  constexpr int kMessages = 4000;
  Corpus corpus(0x5eedda7a, now_us_, tool_.arms());
  int disagreements = 0, nul_names = 0;
  std::map<int, int> verdicts;
  for (int i = 0; i < kMessages; ++i) {
    const ikinqp::waypoint_t m = corpus.waypoint();
    const int arm = tool_.arm_index(m.arm);
    // Keep the queue (64) from filling: a fresh REPLACE empties it.
    if (arm >= 0 && daemon_.status().waypoints_queued[static_cast<std::size_t>(arm)] >= 60) {
      ikinqp::waypoint_t reset = m;
      reset.position[0] = 0.5, reset.position[1] = reset.position[2] = 0.0;
      reset.orientation[0] = 1.0, reset.orientation[1] = reset.orientation[2] = 0.0;
      reset.orientation[3] = 0.0;
      reset.duration = 1.0;
      reset.mode = ikinqp::waypoint_t::REPLACE;
      ASSERT_EQ(daemon_verdict(daemon::LcmIo::Channel::kWaypoint, encode(reset)), 0);
    }
    protocol::WaypointInput in;
    protocol::Rejection why;
    int tool = tool_.check_waypoint(m, in, why) ? 0 : protocol::wire(why.code);
    const int dv = daemon_verdict(daemon::LcmIo::Channel::kWaypoint, encode(m));
    ++verdicts[dv];
    const bool long_name = m.arm.size() > static_cast<std::size_t>(protocol::kMaxNameLength);
    if (long_name) {
      EXPECT_EQ(tool, protocol::wire(Refusal::kUnknownArm));
      EXPECT_EQ(dv, protocol::wire(Refusal::kTooLarge));
      continue;
    }
    if (m.arm.find('\0') != std::string::npos) {
      EXPECT_EQ(tool, protocol::wire(Refusal::kUnknownArm));
      ikinqp::waypoint_t cut = m;
      cut.arm = m.arm.c_str();
      tool = tool_.check_waypoint(cut, in, why) ? 0 : protocol::wire(why.code);
      ++nul_names;
    }
    if (tool != dv && ++disagreements <= 10) {
      ADD_FAILURE() << "waypoint " << i << ": tool " << tool << ", daemon " << dv << " arm '"
                    << m.arm << "' p " << m.position[0] << " " << m.position[1] << " "
                    << m.position[2] << " q " << m.orientation[0] << " " << m.orientation[1] << " "
                    << m.orientation[2] << " " << m.orientation[3] << " T " << m.duration
                    << " mode " << int{m.mode};
    }
  }
  std::printf("agreement: %d WAYPOINT messages; verdicts:", kMessages);
  for (const auto& [code, n] : verdicts) std::printf(" %d: %d,", code, n);
  std::printf("\n");
  EXPECT_EQ(disagreements, 0);
  EXPECT_GT(nul_names, 10);
  EXPECT_GT(verdicts[0], kMessages / 2);
  for (Refusal r : {Refusal::kUnknownArm, Refusal::kNonFinite, Refusal::kOutOfRange,
                    Refusal::kNonUnitQuaternion, Refusal::kBadDuration, Refusal::kUnknownEnum}) {
    EXPECT_GT(verdicts[protocol::wire(r)], 10) << protocol::refusal_name(r);
  }
}

}  // namespace
}  // namespace ikinqp
