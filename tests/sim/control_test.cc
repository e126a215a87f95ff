// The joint servo (PD + computed-torque feed-forward) on the mismatched plant of the shipped
// scenarios.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "sim_test_util.h"

namespace ikinqp::sim {
namespace {

using testing::hold_command;
using testing::initial_q;
using testing::scenario;

// Worst joint error [rad] holding q_init for 5 s of sim time.
double hold_error(const config::Scenario& sc) {
  Simulator sim(sc);
  const std::vector<std::vector<double>> q0 = initial_q(sc);
  double worst = 0.0;
  const int steps = static_cast<int>(std::lround(5.0 / sim.timestep()));
  for (int i = 0; i < steps; ++i) {
    EXPECT_EQ(sim.apply(hold_command(sim, q0, i)), "");
    sim.step();
    for (std::size_t k = 0; k < q0.size(); ++k) {
      for (std::size_t j = 0; j < q0[k].size(); ++j) {
        worst = std::max(worst, std::abs(sim.state().arms[k].q[j] - q0[k][j]));
      }
    }
  }
  EXPECT_FALSE(sim.state().holding);
  EXPECT_EQ(sim.state().command_cycle, steps - 1);
  EXPECT_NEAR(sim.state().time, 5.0, 1e-9);
  std::printf(
      "[ hold %s ] kp joint 2 %.0f N m/rad, mass scale %.2f, friction %.2f N m, damping "
      "%.2f N m s/rad: worst joint error over 5 s %.4f mrad\n",
      sc.name.c_str(), sc.sim.servo_stiffness[1], sc.sim.mass_scale, sc.sim.joint_friction,
      sc.sim.joint_damping, 1e3 * worst);
  return worst;
}

class Hold : public ::testing::TestWithParam<const char*> {};

// The shipped mismatch (5 % heavier plant than the controller's model) leaves a steady error
// e = (g_plant - g_nominal) / kp per joint, about 0.1 mrad on joint 2 at home with 2000 N m/rad.
TEST_P(Hold, WithinHalfMilliradianAgainstGravityFor5s) {
  const config::Scenario sc = scenario(GetParam());  // the shipped mismatch and gains
  EXPECT_LT(hold_error(sc), 0.5e-3);
}

// The mismatch sag goes as 1 / kp: a quarter of the stiffness gives about four times the error.
TEST_P(Hold, SagGrowsAtLowerStiffness) {
  config::Scenario sc = scenario(GetParam());
  const double shipped = hold_error(sc);
  for (double& kp : sc.sim.servo_stiffness) kp /= 4.0;
  EXPECT_GT(hold_error(sc), 2.0 * shipped);
}

TEST(Hold, ExactWithoutMismatch) {
  config::Scenario sc = scenario("scenario3_two_arms");
  sc.sim.mass_scale = 1.0;
  EXPECT_LT(hold_error(sc), 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Scenarios, Hold,
                         ::testing::Values("scenario1_floor", "scenario2_sphere",
                                           "scenario3_two_arms"));

// q_init + 0.3 rad (1 - cos(2 pi 0.5 Hz t)) on every joint, with analytic velocity and
// acceleration, starting at rest; the error is against the reference at the state's time.
// Returns the paper's measure averaged over joints: |mean| + std of the error [rad].
double track_error(const config::Scenario& sc, double* joints_1_to_4, double* peak_effort_use) {
  Simulator sim(sc);
  const std::vector<double>& q0 = sc.arms[0].q_init;
  const double amplitude = 0.3, w = 2.0 * std::numbers::pi * 0.5;
  const int steps = static_cast<int>(std::lround(10.0 / sim.timestep()));
  const std::size_t n = q0.size();
  std::vector<double> sum(n, 0.0), sum2(n, 0.0);
  double worst = 0.0, peak_tau = 0.0, peak_use = 0.0;
  for (int i = 0; i < steps; ++i) {
    const double tc = i * sim.timestep();  // the command holds over this step
    Command c;
    c.cycle = i;
    ArmReference r{0, std::vector<double>(n), std::vector<double>(n), std::vector<double>(n)};
    for (std::size_t j = 0; j < n; ++j) {
      r.q[j] = q0[j] + amplitude * (1.0 - std::cos(w * tc));
      r.qd[j] = amplitude * w * std::sin(w * tc);
      r.qdd[j] = amplitude * w * w * std::cos(w * tc);
    }
    c.arms.push_back(r);
    EXPECT_EQ(sim.apply(c), "");
    sim.step();
    const double t = sim.state().time;
    for (std::size_t j = 0; j < n; ++j) {
      const double e = sim.state().arms[0].q[j] - (q0[j] + amplitude * (1.0 - std::cos(w * t)));
      sum[j] += e;
      sum2[j] += e * e;
      worst = std::max(worst, std::abs(e));
      peak_tau = std::max(peak_tau, std::abs(sim.state().arms[0].tau[j]));
      peak_use = std::max(peak_use, std::abs(sim.state().arms[0].tau[j]) / sim.arms()[0].effort[j]);
    }
  }
  double metric = 0.0, first = 0.0;
  std::printf(
      "[ track ] kp joint 2 %.0f N m/rad, 0.3 rad 0.5 Hz (1 - cos) on every joint for 10 s; "
      "|mean| + std per joint [mrad]:",
      sc.sim.servo_stiffness[1]);
  for (std::size_t j = 0; j < n; ++j) {
    const double mean = sum[j] / steps;
    const double sd = std::sqrt(std::max(0.0, sum2[j] / steps - mean * mean));
    std::printf(" %.3f", 1e3 * (std::abs(mean) + sd));
    metric += (std::abs(mean) + sd) / static_cast<double>(n);
    if (j < 4) first += (std::abs(mean) + sd) / 4.0;
  }
  std::printf(
      "\n[ track ] mean over joints %.3f mrad (joints 1-4: %.3f), worst %.3f mrad, peak "
      "|tau| %.2f N m\n",
      1e3 * metric, 1e3 * first, 1e3 * worst, peak_tau);
  *joints_1_to_4 = first;
  *peak_effort_use = peak_use;
  return metric;
}

// Menagerie's servo gains with the feed-forward of the nominal model: the wrists are as stiff
// as the real arm's, so friction no longer dominates their error; the torque stays within the
// URDF effort limits (the actuators clamp it, and this motion does not need the clamp).
TEST(Track, SinusoidOnEveryJoint) {
  double big = 0.0, use = 0.0;
  const double all = track_error(scenario("scenario1_floor"), &big, &use);
  EXPECT_LT(big, 1e-3);
  EXPECT_LT(all, 1e-3);
  EXPECT_LE(use, 1.0);
}

// Softer servos track worse: the PD, not only the feed-forward, carries the mismatch.
TEST(Track, SofterServoTracksWorse) {
  config::Scenario sc = scenario("scenario1_floor");
  double big = 0.0, use = 0.0;
  const double shipped = track_error(sc, &big, &use);
  for (double& kp : sc.sim.servo_stiffness) kp /= 10.0;
  EXPECT_GT(track_error(sc, &big, &use), 2.0 * shipped);
}

TEST(Track, NearlyExactWithoutMismatch) {
  config::Scenario sc = scenario("scenario1_floor");
  sc.sim.mass_scale = 1.0;
  sc.sim.joint_friction = 0.0;
  sc.sim.joint_damping = 0.0;
  double big = 0.0, use = 0.0;
  EXPECT_LT(track_error(sc, &big, &use), 0.5e-3);
}

TEST(Hold, StaleCommandHoldsTheLastReference) {
  const config::Scenario sc = scenario("scenario1_floor");
  Simulator sim(sc);
  std::vector<std::vector<double>> q = initial_q(sc);
  q[0][0] += 0.05;
  // Sent every step for 1 s, as a daemon would (a far command is approached within the limits),
  // then no more.
  for (int i = 0; i < 1000; ++i) {
    ASSERT_EQ(sim.apply(hold_command(sim, q, 7)), "");
    sim.step();
  }
  const int timeout_steps = static_cast<int>(std::lround(sc.sim.command_timeout / sim.timestep()));
  for (int i = 0; i < timeout_steps - 1; ++i) sim.step();
  EXPECT_FALSE(sim.state().holding);
  for (int i = 0; i < 2000; ++i) sim.step();
  EXPECT_TRUE(sim.state().holding);
  EXPECT_EQ(sim.state().command_cycle, 7);
  EXPECT_NEAR(sim.state().arms[0].q[0], q[0][0], 0.5e-3);
  EXPECT_NEAR(sim.state().arms[0].qd[0], 0.0, 1e-3);
  ASSERT_EQ(sim.apply(hold_command(sim, q, 8)), "");
  EXPECT_FALSE(sim.state().holding);
}

// A reference moving near the velocity limit whose commands arrive every other step (each late
// by a period, as in real time) is followed as it is. Each such command once set off a catch-up
// from rest: the arm fell about 0.1 rad behind (process.replay_realtime: 41 mrad tracking).
TEST(Command, LateCommandsOfAMovingReferenceAreFollowed) {
  const config::Scenario sc = scenario("scenario1_floor");
  Simulator sim(sc);
  std::vector<std::vector<double>> q = initial_q(sc);
  const double dt = sim.timestep();
  const double v_top = 0.9 * 1.3963;  // joint 1 [rad/s]
  const double ramp = 0.5;            // [s] to v_top
  double v = 0.0;
  double worst = 0.0;
  for (int k = 0; k < 1500; ++k) {
    const double t = k * dt;
    const double a = t < ramp ? v_top / ramp : 0.0;
    Command c = hold_command(sim, q, k);
    c.arms[0].qd[0] = v;
    c.arms[0].qdd[0] = a;
    if (k % 2 == 0) {
      ASSERT_EQ(sim.apply(c), "");
    }
    sim.step();
    if (t > ramp + 0.1 && k % 2 == 0) {
      worst = std::max(worst, std::abs(q[0][0] - sim.state().arms[0].q[0]));
    }
    q[0][0] += v * dt + 0.5 * a * dt * dt;
    v += a * dt;
  }
  EXPECT_LT(worst, 5e-3);
  std::printf("late commands at %.2f rad/s: worst joint 1 error %.2f mrad\n", v_top, 1e3 * worst);
}

// A far command while the reference moves (a restart of the sender, say) is approached from the
// reference's own velocity: the applied reference does not first stop.
TEST(Command, FarCommandIsApproachedFromTheCurrentSpeed) {
  const config::Scenario sc = scenario("scenario1_floor");
  Simulator sim(sc);
  std::vector<std::vector<double>> q = initial_q(sc);
  const double dt = sim.timestep();
  const double v = 0.5;  // joint 1 [rad/s], reached by a ramp first
  double speed = 0.0;
  for (int k = 0; k < 400; ++k) {
    Command c = hold_command(sim, q, k);
    const double a = k < 100 ? v / (100 * dt) : 0.0;
    c.arms[0].qd[0] = speed;
    c.arms[0].qdd[0] = a;
    ASSERT_EQ(sim.apply(c), "");
    sim.step();
    q[0][0] += speed * dt + 0.5 * a * dt * dt;
    speed += a * dt;
  }
  q[0][0] += 0.2;  // the next command is 0.2 rad ahead, still at v
  double slowest = v;
  for (int k = 400; k < 1400; ++k) {
    Command c = hold_command(sim, q, k);
    c.arms[0].qd[0] = v;
    ASSERT_EQ(sim.apply(c), "");
    sim.step();
    slowest = std::min(slowest, sim.state().arms[0].qd[0]);
    q[0][0] += v * dt;
  }
  EXPECT_GT(slowest, 0.8 * v);
  EXPECT_NEAR(sim.state().arms[0].q[0], q[0][0] - v * dt, 5e-3);  // caught up
}

TEST(Command, RefusesBadInput) {
  const config::Scenario sc = scenario("scenario1_floor");
  Simulator sim(sc);
  Command c = hold_command(sim, initial_q(sc), 1);
  c.arms[0].q.pop_back();
  EXPECT_NE(sim.apply(c), "");
  c = hold_command(sim, initial_q(sc), 1);
  c.arms[0].qd[2] = std::nan("");
  EXPECT_NE(sim.apply(c), "");
  c.arms[0].arm = 3;
  EXPECT_NE(sim.apply(c), "");
  EXPECT_EQ(sim.state().command_cycle, -1);
}

}  // namespace
}  // namespace ikinqp::sim
