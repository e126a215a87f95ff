// STATUS carries the stats of every cycle in which the controller ran, whatever its outcome, and
// none in a cycle it did not run. A sphere flying at the tip faster than the arm may accelerate
// away (acceleration limit 1 rad/s^2) makes cycles ACCELERATION_RELAXED, so that outcome is
// covered, not only OK.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <ikinqp/obstacle_t.hpp>
#include <ikinqp/state_t.hpp>
#include <vector>

#include "daemon.h"
#include "daemon_test_util.h"
#include "ikinqp/kinematics.h"
#include "ikinqp_common/scenario.h"

namespace ikinqp::daemon {
namespace {

using testing::encode;

TEST(DaemonStatus, CarriesTheStatsOfEveryCycleTheControllerRan) {
  config::Scenario sc =
      config::load_scenario(std::string(IKINQP_SOURCE_DIR) + "/config/scenario1_floor.yaml");
  sc.controller.acceleration_limit = 1.0;  // [rad/s^2]
  Options o;
  o.config = sc.path;
  o.lockstep = true;
  o.lcm_url = "memq://";
  Daemon d(sc, o);
  const config::ArmConfig& arm = sc.arms.front();

  // Before any STATE the controller does not run: no stats.
  d.read();
  d.update();
  d.write();
  EXPECT_EQ(d.status().outcome, +ikinqp::status_t::NO_STATE);
  EXPECT_EQ(d.status().cycle_time, 0.0);
  EXPECT_EQ(d.status().pairs_checked, 0);

  ikinqp::state_t state = testing::resting_state(arm);

  const ArmModel model = ArmModel::from_urdf(arm.urdf_xml, arm.root_link, arm.tip_link, arm.base);
  ArmData data(model);
  forward_kinematics(model, Eigen::Map<const Eigen::VectorXd>(arm.q_init.data(), model.dof()),
                     data);
  const Eigen::Vector3d tip = tip_pose(model, data).translation();
  ikinqp::obstacle_t ob{};
  ob.id = 3;
  ob.action = ikinqp::obstacle_t::ADD;
  ob.shape = ikinqp::obstacle_t::SPHERE;
  ob.orientation[0] = 1.0;
  ob.size[0] = 0.05;
  ob.position[0] = tip.x() + 0.4, ob.position[1] = tip.y(), ob.position[2] = tip.z();
  ob.velocity[0] = -0.6;  // [m/s], at the tip: the arm can get away, not at 1 rad/s^2

  int ran = 0;
  int relaxed = 0;
  for (int c = 0; c < 400; ++c) {
    state.step = c;
    state.utime = 1000LL * c;
    const auto sb = encode(state);
    d.io().on_packet(LcmIo::Channel::kState, sb.data(), static_cast<int>(sb.size()));
    if (c == 10) {
      ob.utime = state.utime;
      const auto obb = encode(ob);
      d.io().on_packet(LcmIo::Channel::kObstacle, obb.data(), static_cast<int>(obb.size()));
    }
    d.read();
    d.update();
    d.write();
    const ikinqp::status_t& s = d.status();
    ASSERT_NE(s.outcome, +ikinqp::status_t::NO_STATE) << "cycle " << c;
    ++ran;
    if (s.outcome == ikinqp::status_t::ACCELERATION_RELAXED) ++relaxed;
    EXPECT_GT(s.cycle_time, 0.0) << "cycle " << c << " outcome " << int{s.outcome};
    EXPECT_GT(s.solve_time, 0.0) << "cycle " << c << " outcome " << int{s.outcome};
    EXPECT_GT(s.pairs_checked, 0) << "cycle " << c << " outcome " << int{s.outcome};
    EXPECT_LT(s.min_distance, 1.0) << "cycle " << c << " outcome " << int{s.outcome};
    EXPECT_FALSE(s.min_pair.empty()) << "cycle " << c << " outcome " << int{s.outcome};
  }
  EXPECT_EQ(ran, 400);
  EXPECT_GT(relaxed, 0) << "no ACCELERATION_RELAXED cycle: the test covers OK only";
  std::printf("%d cycles, %d of them ACCELERATION_RELAXED\n", ran, relaxed);
}

// One in-process daemon on memq:// fed STATE packets by hand.
class Fed {
 public:
  explicit Fed(const std::string& name)
      : sc_(config::load_scenario(std::string(IKINQP_SOURCE_DIR) + "/config/" + name + ".yaml")),
        d_(sc_, testing::memq_lockstep(sc_)),
        state_(testing::resting_state(sc_.arms.front())) {
    state_.sender = 11;
  }
  template <typename Message>
  void send(LcmIo::Channel channel, const Message& m) {
    const auto b = encode(m);
    d_.io().on_packet(channel, b.data(), static_cast<int>(b.size()));
  }
  // One STATE (the next step of the current stream), then read, update, write.
  void cycle() {
    ++state_.step;
    state_.utime = 1000 * state_.step;
    send(LcmIo::Channel::kState, state_);
    d_.read();
    d_.update();
    d_.write();
  }
  config::Scenario sc_;
  Daemon d_;
  ikinqp::state_t state_;
};

TEST(DaemonStatus, NamesObstaclesByTheSenderIdAndFlagsAJumpIntoTheBuffer) {
  Fed f("scenario1_floor");
  const config::ArmConfig& arm = f.sc_.arms.front();
  const ArmModel model = ArmModel::from_urdf(arm.urdf_xml, arm.root_link, arm.tip_link, arm.base);
  ArmData data(model);
  forward_kinematics(model, Eigen::Map<const Eigen::VectorXd>(arm.q_init.data(), model.dof()),
                     data);
  const Eigen::Vector3d tip = tip_pose(model, data).translation();
  ikinqp::obstacle_t ob{};
  ob.id = 42;
  ob.action = ikinqp::obstacle_t::ADD;
  ob.shape = ikinqp::obstacle_t::SPHERE;
  ob.orientation[0] = 1.0;
  ob.size[0] = 0.03;
  ob.position[0] = tip.x() + 0.12, ob.position[1] = tip.y(), ob.position[2] = tip.z();
  for (int c = 0; c < 5; ++c) f.cycle();
  f.send(LcmIo::Channel::kObstacle, ob);
  for (int c = 0; c < 5; ++c) f.cycle();
  EXPECT_EQ(f.d_.status().obstacle_jumps, 0);
  ob.action = ikinqp::obstacle_t::MOVE;
  ob.position[0] = tip.x();  // onto the tip in one update
  f.send(LcmIo::Channel::kObstacle, ob);
  f.cycle();
  EXPECT_EQ(f.d_.status().obstacle_jumps, 1);  // one update, however many pairs it took in
  EXPECT_NE(f.d_.status().last_obstacle_jump.find("|obstacle/42"), std::string::npos)
      << f.d_.status().last_obstacle_jump;
  EXPECT_NE(f.d_.status().min_pair.find("|obstacle/42"), std::string::npos)
      << f.d_.status().min_pair;
  for (int c = 0; c < 5; ++c) f.cycle();  // staying inside is no new jump
  EXPECT_EQ(f.d_.status().obstacle_jumps, 1);
}

TEST(DaemonStatus, ARestartedStateStreamResyncsAndASecondSenderIsRefused) {
  Fed f("scenario1_floor");
  for (int c = 0; c < 20; ++c) f.cycle();
  const std::int64_t cycles = f.d_.status().cycle;
  EXPECT_EQ(f.d_.status().state_sender, 11);

  // A second publisher while the first is alive: refused with its reason, no cycle run.
  ikinqp::state_t fake = f.state_;
  fake.sender = 99;
  fake.step = f.state_.step + 1;
  for (double& q : fake.arms[0].q) q += 1.0;
  f.send(LcmIo::Channel::kState, fake);
  f.d_.read();
  EXPECT_EQ(f.d_.status().cycle, cycles);
  f.d_.update();
  f.d_.write();
  EXPECT_EQ(f.d_.status().refusals.at(ikinqp::status_t::REFUSED_OTHER_SENDER), 1);
  EXPECT_NE(f.d_.status().last_rejection.find("sender 99"), std::string::npos);

  // The followed stream restarts (step back to 0) 0.5 rad away: the first COMMAND starts there.
  f.state_.step = -1;
  f.state_.arms[0].q[1] += 0.5;
  f.cycle();
  EXPECT_EQ(f.d_.status().resyncs, 1);
  for (std::size_t j = 0; j < f.state_.arms[0].q.size(); ++j) {
    EXPECT_NEAR(f.d_.command().arms[0].q_ref[j], f.state_.arms[0].q[j], 1e-4) << j;
  }
}

// A replay (ikinqp-replay) is given the live run's count of refusals for a full ring, which the
// live timing decided: it counts those it did not make itself, once, with the live text. A packet
// it marks as refused by the live run advances the channel's tag without being queued.
TEST(DaemonStatus, AReplayCountsTheLiveRunsFullRingRefusalsOnce) {
  Fed f("scenario1_floor");
  Daemon::ClockReadings clock;
  f.d_.replay_clock(&clock);
  const int full = ikinqp::status_t::REFUSED_FULL;
  const std::string live = "STATE: queue full (cycle thread stalled), step 3 dropped";
  const auto step = [&](std::int64_t refused) {
    clock.full_refusals = refused;
    clock.last_rejection = live;
    f.d_.read();
    f.d_.update();
    f.d_.write();
  };
  // Six more STATEs than the ring holds between two reads: the replay refuses six itself.
  const int sent = static_cast<int>(LcmIo::kStateQueue) + 6;
  for (int k = 0; k < sent; ++k) {
    ++f.state_.step;
    f.send(LcmIo::Channel::kState, f.state_);
  }
  step(9);  // the live run refused nine
  EXPECT_EQ(f.d_.status().refusals.at(full), 9);
  EXPECT_EQ(f.d_.status().rejected_inputs, 9);
  EXPECT_EQ(f.d_.status().last_rejection, live);
  EXPECT_EQ(f.d_.adopted_refusals(), 3);
  EXPECT_EQ(f.d_.status().state_seq, static_cast<std::int64_t>(LcmIo::kStateQueue));

  step(9);  // the same count again adds none
  EXPECT_EQ(f.d_.status().refusals.at(full), 9);
  EXPECT_EQ(f.d_.adopted_refusals(), 3);

  ++f.state_.step;
  const auto refused = encode(f.state_);
  f.d_.io().on_refused_packet(LcmIo::Channel::kState, refused.data(),
                              static_cast<int>(refused.size()));
  ++f.state_.step;
  f.send(LcmIo::Channel::kState, f.state_);
  step(10);
  EXPECT_EQ(f.d_.status().state_seq, sent + 2);
  EXPECT_EQ(f.d_.status().state_step, f.state_.step);
  EXPECT_EQ(f.d_.status().refusals.at(full), 10);
  EXPECT_EQ(f.d_.adopted_refusals(), 4);
}

}  // namespace
}  // namespace ikinqp::daemon
