// OBSTACLE SET in the daemon: a set is applied whole at the read() of a cycle, a refused one
// changes nothing, sets and single obstacles coexist, CLEAR empties both, at most kSetBuffers
// sets wait between two cycles (the next is refused as queue full), and a SET that puts a
// primitive within d_buff of a link in one step is an obstacle jump in STATUS.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <ikinqp/obstacle_t.hpp>
#include <ikinqp/state_t.hpp>
#include <limits>
#include <vector>

#include "daemon.h"
#include "daemon_test_util.h"
#include "ikinqp/kinematics.h"
#include "ikinqp_common/scenario.h"
#include "ikinqp_protocol/refusal.h"

namespace ikinqp::daemon {
namespace {

using testing::encode;

constexpr int kCapacity = 300;

// SET `id` of n spheres of radius r, 2 m in front of the arm (far from it), 1 cm apart along y
// from y0, at rest.
ikinqp::obstacle_t far_set(int id, int n, double y0 = 0.0, double r = 0.01) {
  ikinqp::obstacle_t m{};
  m.id = id;
  m.action = ikinqp::obstacle_t::SET;
  m.orientation[0] = 1.0;
  for (int i = 0; i < n; ++i) {
    m.shapes.push_back(std::int8_t{ikinqp::obstacle_t::SPHERE});
    m.positions.insert(m.positions.end(), {2.0, y0 + 0.01 * i, 0.5});
    m.orientations.insert(m.orientations.end(), {1.0, 0.0, 0.0, 0.0});
    m.sizes.insert(m.sizes.end(), {r, 0.0, 0.0});
  }
  m.num_primitives = n;
  m.num_position_values = 3 * n;
  m.num_orientation_values = 4 * n;
  m.num_size_values = 3 * n;
  return m;
}

class DaemonObstacleSet : public ::testing::Test {
 protected:
  DaemonObstacleSet() : sc_(scenario()), d_(sc_, testing::memq_lockstep(sc_)) { cycle(); }

  static config::Scenario scenario() {
    config::Scenario sc =
        config::load_scenario(std::string(IKINQP_SOURCE_DIR) + "/config/scenario1_floor.yaml");
    sc.controller.obstacle_sets = 2;
    sc.controller.obstacle_set_capacity = kCapacity;
    return sc;
  }
  template <typename Message>
  void send(LcmIo::Channel c, const Message& m) {
    const auto b = encode(m);
    d_.io().on_packet(c, b.data(), static_cast<int>(b.size()));
  }
  void send(const ikinqp::obstacle_t& m) { send(LcmIo::Channel::kObstacle, m); }
  // One lockstep cycle on a new STATE step.
  void cycle() {
    ikinqp::state_t s = testing::resting_state(sc_.arms.front());
    s.step = step_;
    s.utime = 1000 * step_++;
    send(LcmIo::Channel::kState, s);
    d_.read();
    d_.update();
    d_.write();
  }
  const CollisionWorld& world() { return d_.controller().collision_world(); }
  double y_of(int set, int element) {
    return world().obstacle_set_shape(set, element).pose.translation().y();
  }
  std::int64_t refused(protocol::Refusal r) const {
    return d_.status().refusals[static_cast<std::size_t>(protocol::wire(r))];
  }

  config::Scenario sc_;
  Daemon d_;
  std::int64_t step_ = 0;
};

TEST_F(DaemonObstacleSet, ASetIsAppliedWholeAtTheNextCycle) {
  send(far_set(0, kCapacity));
  EXPECT_EQ(world().obstacle_set_size(0), 0);  // received, not applied before the cycle
  cycle();
  ASSERT_EQ(world().obstacle_set_size(0), kCapacity);
  EXPECT_DOUBLE_EQ(y_of(0, kCapacity - 1), 0.01 * (kCapacity - 1));
  EXPECT_EQ(d_.status().rejected_inputs, 0);
  // Replaced by a smaller one, then emptied.
  send(far_set(0, 3, 0.5));
  cycle();
  ASSERT_EQ(world().obstacle_set_size(0), 3);
  EXPECT_DOUBLE_EQ(y_of(0, 0), 0.5);
  send(far_set(0, 0));
  cycle();
  EXPECT_EQ(world().obstacle_set_size(0), 0);
}

TEST_F(DaemonObstacleSet, ARefusedSetChangesNothing) {
  send(far_set(0, 10));
  cycle();
  ikinqp::obstacle_t bad = far_set(0, 20, 0.7);
  bad.positions[3 * 17] = std::numeric_limits<double>::quiet_NaN();
  send(bad);
  ikinqp::obstacle_t too_many = far_set(1, kCapacity + 1, 0.7);
  send(too_many);
  cycle();
  EXPECT_EQ(world().obstacle_set_size(0), 10);
  EXPECT_DOUBLE_EQ(y_of(0, 9), 0.09);
  EXPECT_EQ(world().obstacle_set_size(1), 0);
  EXPECT_EQ(refused(protocol::Refusal::kNonFinite), 1);
  EXPECT_EQ(refused(protocol::Refusal::kTooLarge), 1);
}

TEST_F(DaemonObstacleSet, SetsAndSingleObstaclesCoexistAndClearEmptiesBoth) {
  ikinqp::obstacle_t single{};
  single.id = 4;
  single.action = ikinqp::obstacle_t::ADD;
  single.shape = ikinqp::obstacle_t::BOX;
  single.orientation[0] = 1.0;
  single.position[0] = -2.0;
  single.size[0] = single.size[1] = single.size[2] = 0.1;
  send(far_set(0, 7));
  send(single);
  send(far_set(1, 5, 1.0));
  cycle();
  EXPECT_EQ(world().obstacle_set_size(0), 7);
  EXPECT_EQ(world().obstacle_set_size(1), 5);
  EXPECT_EQ(world().num_obstacles(), 1);
  ikinqp::obstacle_t clear{};
  clear.action = ikinqp::obstacle_t::CLEAR;
  send(clear);
  send(far_set(1, 2));  // after the CLEAR: it stays
  cycle();
  EXPECT_EQ(world().obstacle_set_size(0), 0);
  EXPECT_EQ(world().obstacle_set_size(1), 2);
  EXPECT_EQ(world().num_obstacles(), 0);
  EXPECT_EQ(d_.status().rejected_inputs, 0);
}

TEST_F(DaemonObstacleSet, SetsBeyondTheBuffersBetweenTwoCyclesAreRefusedAsQueueFull) {
  for (int k = 0; k <= static_cast<int>(kSetBuffers); ++k) send(far_set(0, k + 1));
  cycle();
  // Applied in order: the last that fitted wins; the one after it was refused.
  EXPECT_EQ(world().obstacle_set_size(0), static_cast<int>(kSetBuffers));
  EXPECT_EQ(refused(protocol::Refusal::kFull), 1);
  send(far_set(0, 1));  // the buffers are free again
  cycle();
  EXPECT_EQ(world().obstacle_set_size(0), 1);
}

TEST_F(DaemonObstacleSet, ASetOntoALinkIsAnObstacleJumpNamedByItsPrimitive) {
  const config::ArmConfig& arm = sc_.arms.front();
  const ArmModel model = ArmModel::from_urdf(arm.urdf_xml, arm.root_link, arm.tip_link, arm.base);
  ArmData data(model);
  forward_kinematics(model, Eigen::Map<const Eigen::VectorXd>(arm.q_init.data(), model.dof()),
                     data);
  const Eigen::Vector3d tip = tip_pose(model, data).translation();
  // Primitive 1 of set 1: 12 cm beside the resting tip, then onto it in one SET.
  ikinqp::obstacle_t set = far_set(1, 3, 0.0, 0.03);
  const auto put = [&](double dx) {
    set.positions[3] = tip.x() + dx, set.positions[4] = tip.y(), set.positions[5] = tip.z();
    send(set);
    cycle();
  };
  for (int c = 0; c < 5; ++c) put(0.12);
  EXPECT_EQ(d_.status().obstacle_jumps, 0);
  put(0.0);
  EXPECT_EQ(d_.status().obstacle_jumps, 1);  // one SET, however many pairs it took in
  EXPECT_NE(d_.status().last_obstacle_jump.find("|obstacle_set/1#1"), std::string::npos)
      << d_.status().last_obstacle_jump;
  EXPECT_NE(d_.status().min_pair.find("|obstacle_set/1#1"), std::string::npos)
      << d_.status().min_pair;
  for (int c = 0; c < 5; ++c) put(0.0);  // the same frame again: staying inside is no new jump
  EXPECT_EQ(d_.status().obstacle_jumps, 1);
}

}  // namespace
}  // namespace ikinqp::daemon
