#include "ikinqp/controller.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "allocation_counter.h"
#include "controller_fixture.h"
#include "ikinqp/so3.h"

namespace ikinqp {
namespace {

using testing::controller;
using testing::scenario;

constexpr double kInf = std::numeric_limits<double>::infinity();

// Tip pose by forward kinematics at q (a fresh workspace: independent of the controller's).
Eigen::Isometry3d tip_at(const ArmModel& model, const Eigen::VectorXd& q) {
  ArmData data(model);
  forward_kinematics(model, q, data);
  return ikinqp::tip_pose(model, data);
}

// 6 x n Jacobian of the tip by central differences of forward kinematics.
Eigen::MatrixXd fd_tip_jacobian(const ArmModel& model, const Eigen::VectorXd& q) {
  Eigen::MatrixXd j(6, model.dof());
  const double h = 1e-6;
  for (int i = 0; i < model.dof(); ++i) {
    Eigen::VectorXd qp = q, qm = q;
    qp[i] += h;
    qm[i] -= h;
    const Eigen::Isometry3d tp = tip_at(model, qp), tm = tip_at(model, qm);
    j.block<3, 1>(0, i) = (tp.translation() - tm.translation()) / (2 * h);
    j.block<3, 1>(3, i) = so3_log(tp.linear() * tm.linear().transpose()) / (2 * h);
  }
  return j;
}

// The QP's objective differences equal those of the cost as the paper and DESIGN.md write it,
// evaluated directly with a finite-difference Jacobian:
//   sum_axes w (|J v - xd_dot|^2 + gamma |dt J v - e|^2) + lambda |v|^2 + mu |v - v_prev|^2
//   + nu |v - k_post (q_post - q)|^2, gamma = K / dt, halved.
TEST(Controller, CostIsThePapersObjective) {
  const config::Scenario sc = scenario("scenario1_floor");
  auto c = controller(sc);
  const ControllerSettings& s = c->settings();
  Waypoint w = sphere_waypoint(sc.waypoints.centre, 0.7, {1, 0.5, 0.3}, 3.0);
  ASSERT_EQ(c->add_waypoint(0, w), WaypointError::kNone);
  for (int k = 0; k < 700; ++k) c->update();  // mid-segment: non-zero twist, error, v_prev
  const Eigen::VectorXd q = c->q();
  const Eigen::VectorXd v_prev = c->v();
  c->build();  // the same desired motion, at the current q
  const QpProblem& qp = c->qp();
  const PoseSample& d = c->desired(0);
  const ArmModel& model = c->arm_model(0);
  const Eigen::MatrixXd J = fd_tip_jacobian(model, q);
  const Eigen::Isometry3d tip = tip_at(model, q);
  Eigen::Matrix<double, 6, 1> xd, e, wgt, gamma;
  xd << d.linear_velocity, d.angular_velocity;
  e << d.position - tip.translation(), so3_log(d.rotation * tip.linear().transpose());
  wgt << Eigen::Vector3d::Constant(s.twist_weight_position),
      Eigen::Vector3d::Constant(s.twist_weight_orientation);
  gamma << Eigen::Vector3d::Constant(s.pose_gain_position / c->dt()),
      Eigen::Vector3d::Constant(s.pose_gain_orientation / c->dt());
  const Eigen::VectorXd q_post = config::initial_configuration(sc);
  auto cost = [&](const Eigen::VectorXd& v) {
    const Eigen::Matrix<double, 6, 1> jv = J * v;
    double total = 0;
    for (int a = 0; a < 6; ++a) {
      total +=
          wgt[a] * (std::pow(jv[a] - xd[a], 2) + gamma[a] * std::pow(c->dt() * jv[a] - e[a], 2));
    }
    total += s.damping * v.squaredNorm() + s.smoothing * (v - v_prev).squaredNorm() +
             s.posture * (v - s.posture_gain * (q_post - q)).squaredNorm();
    return 0.5 * total;
  };
  auto objective = [&](const Eigen::VectorXd& v) {
    return 0.5 * v.dot(qp.H() * v) + qp.g().dot(v);
  };
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  const Eigen::VectorXd v0 = Eigen::VectorXd::Zero(7);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd v(7);
    for (int i = 0; i < 7; ++i) v[i] = u(rng);
    const double expected = cost(v) - cost(v0);
    EXPECT_NEAR(objective(v) - objective(v0), expected, 1e-6 * (1 + std::abs(expected)));
  }
  EXPECT_TRUE(qp.H().isApprox(qp.H().transpose()));
}

TEST(Controller, BoundsFromPositionVelocityAndAccelerationLimits) {
  config::Scenario sc = scenario("scenario1_floor");
  sc.controller.acceleration_limit = 50.0;  // [rad/s^2]: 0.05 rad/s per cycle
  sc.controller.jerk_limit = 0.0;           // the hard bounds (controller_smooth_test: the jerk's)
  auto c = controller(sc);
  Eigen::VectorXd q = config::initial_configuration(sc);
  q[1] = 2.41 - 2e-4;  // joint 2: 0.2 mrad below its upper limit
  c->reset(q);
  c->build();
  const QpProblem& qp = c->qp();
  const ArmModel& m = c->arm_model(0);
  EXPECT_NEAR(qp.ub()[1], 0.05, 1e-12);  // acceleration bound beats (q_max - q)/dt = 0.2
  EXPECT_NEAR(qp.lb()[1], -0.05, 1e-12);
  EXPECT_NEAR(qp.ub()[0], 0.05, 1e-12);  // continuous joint 1: acceleration, no position
  sc.controller.acceleration_limit = 0.0;
  auto c2 = controller(sc);
  c2->reset(q);
  c2->build();
  EXPECT_NEAR(c2->qp().ub()[1], 0.2, 1e-9);  // (q_max - q) / dt
  EXPECT_NEAR(c2->qp().lb()[1], -m.velocity_limit()[1], 1e-12);
  EXPECT_NEAR(c2->qp().ub()[0], m.velocity_limit()[0], 1e-12);  // continuous: velocity only
  EXPECT_NEAR(c2->qp().ub()[4], 1.2218, 1e-12);
}

// The rows' hard bound (collision_jerk off; with it a row's bound is tighter, never looser: see
// controller_smooth_test).
TEST(Controller, EveryPairWithinInfluenceGetsOneDamperRowAndNoOtherRow) {
  config::Scenario sc = scenario("scenario2_sphere");
  sc.controller.collision_jerk = 0.0;
  auto c = controller(sc);
  c->build();
  const QpProblem& qp = c->qp();
  const CollisionWorld& world = c->collision_world();
  int within = 0;
  for (int k = 0; k < world.num_pairs(); ++k) within += world.pair(k).within_influence ? 1 : 0;
  ASSERT_GT(within, 0);
  ASSERT_EQ(qp.m(), within);
  std::vector<int> rows_of_pair(static_cast<std::size_t>(world.num_pairs()), 0);
  for (int r = 0; r < qp.m(); ++r) {
    const int k = c->row_pair(r);
    ASSERT_GE(k, 0);
    ASSERT_LT(k, world.num_pairs());
    ++rows_of_pair[static_cast<std::size_t>(k)];
    const PairState& p = world.pair(k);
    ASSERT_TRUE(p.within_influence);
    // The approach speed allowed is the damper's, or less: the speed v from which braking at
    // a per cycle stops within the gap, v^2 / (2a) + v dt / 2 = gap (discrete sqrt(2 a gap)).
    const double gap = p.distance - c->settings().d_buff;
    const double damper = c->settings().xi * gap;
    const double a = c->settings().collision_deceleration;
    const double v = -qp.lbA()[r];
    if (std::abs(v - damper) > 1e-12) {
      EXPECT_LT(v, damper);
      EXPECT_NEAR(v * v / (2.0 * a) + v * c->dt() / 2.0, gap, 1e-12);
    }
    EXPECT_EQ(qp.ubA()[r], kInf);
  }
  for (int k = 0; k < world.num_pairs(); ++k) {
    EXPECT_EQ(rows_of_pair[static_cast<std::size_t>(k)], world.pair(k).within_influence ? 1 : 0)
        << c->pair_name(k);
  }
  EXPECT_EQ(within, c->stats().collision_rows);
}

// Runs waypoints one after the other and checks every cycle; returns what happened.
// Reachability oracle: damped least squares on forward kinematics alone (central differences)
// from several starts, joints clamped to their limits; a solution counts when it is within 0.1 mm
// and 1 mrad of the pose and every candidate pair (the other arms where they are now) keeps
// d_buff. It knows nothing of the path, so "reachable" here is a static statement.
bool reachable(Controller& c, int arm, const Waypoint& goal, std::mt19937& rng) {
  const ArmModel& model = c.arm_model(arm);
  const Eigen::Matrix3d r_goal = goal.orientation.toRotationMatrix();
  std::vector<ArmData> data;
  for (int a = 0; a < c.num_arms(); ++a) {
    data.emplace_back(c.arm_model(a));
    forward_kinematics(c.arm_model(a), c.q().segment(c.arm_offset(a), c.arm_dof(a)), data.back());
  }
  auto clear = [&](const Eigen::VectorXd& q) {
    forward_kinematics(model, q, data[static_cast<std::size_t>(arm)]);
    CollisionWorld& world = c.collision_world();
    world.probe(data);  // not update(): the controller's next cycle links to its own last one
    for (int k = 0; k < world.num_pairs(); ++k) {
      if (world.pair(k).within_influence && world.pair(k).distance < c.settings().d_buff)
        return false;
    }
    return true;
  };
  for (int start = 0; start < 8; ++start) {
    Eigen::VectorXd q = c.q().segment(c.arm_offset(arm), c.arm_dof(arm));
    if (start > 0) {
      for (int j = 0; j < model.dof(); ++j) {
        const double lo = std::isfinite(model.q_min()[j]) ? model.q_min()[j] : -M_PI;
        const double hi = std::isfinite(model.q_max()[j]) ? model.q_max()[j] : M_PI;
        q[j] = std::uniform_real_distribution<double>(lo, hi)(rng);
      }
    }
    for (int it = 0; it < 200; ++it) {
      const Eigen::Isometry3d tip = tip_at(model, q);
      Eigen::Matrix<double, 6, 1> e;
      e << goal.position - tip.translation(), so3_log(r_goal * tip.linear().transpose());
      if (e.head<3>().norm() < 1e-4 && e.tail<3>().norm() < 1e-3) {
        if (clear(q)) return true;
        break;
      }
      const Eigen::MatrixXd j = fd_tip_jacobian(model, q);
      const Eigen::MatrixXd jjt = j * j.transpose() + 1e-4 * Eigen::MatrixXd::Identity(6, 6);
      q += j.transpose() * jjt.ldlt().solve(e);
      for (int k = 0; k < model.dof(); ++k)
        q[k] = std::clamp(q[k], model.q_min()[k], model.q_max()[k]);
    }
  }
  return false;
}

struct LoopReport {
  int waypoints = 0;
  int reached = 0;
  int constrained = 0;       // not reached
  int missed_reachable = 0;  // not reached though the kinematic oracle reaches it
  int softened_or_held = 0;
  int relaxed = 0;               // cycles solved with the acceleration bounds widened or dropped
  int dropped = 0;               // of those, cycles solved without them
  double max_relaxed_scale = 0;  // largest finite widening used
  // Largest |dv/dt| beyond the acceleration bound of its cycle [rad/s^2].
  double worst_acceleration_excess = 0;
  double min_distance = kInf;
  double worst_limit_violation = 0;     // [rad]
  double worst_velocity_violation = 0;  // [rad/s]
  double mean_nwsr = 0, mean_nac = 0;
  long cycles = 0;
  std::array<int, 4> outcomes{};      // by WaypointOutcome
  int unreachable_but_reachable = 0;  // UNREACHABLE though the oracle found a configuration
  // |jerk| per joint and cycle, (a_k - a_{k-1}) / dt, outside relaxed cycles (either one), as
  // ikinqp-report counts it: a histogram of kJerkBin-wide bins, the last one open.
  static constexpr double kJerkBin = 0.5;  // [rad/s^3]
  std::vector<long> jerk_histogram = std::vector<long>(8000, 0);
  double jerk_max = 0;
  double jerk_quantile(double p) const {
    long total = 0;
    for (long n : jerk_histogram) total += n;
    long seen = 0;
    for (std::size_t b = 0; b < jerk_histogram.size(); ++b) {
      seen += jerk_histogram[b];
      if (static_cast<double>(seen) >= p * static_cast<double>(total))
        return kJerkBin * static_cast<double>(b + 1);
    }
    return jerk_max;
  }
  // Adds another run's counts; worst cases and extremes over both, means per cycle.
  void add(const LoopReport& r) {
    waypoints += r.waypoints;
    reached += r.reached;
    constrained += r.constrained;
    missed_reachable += r.missed_reachable;
    softened_or_held += r.softened_or_held;
    relaxed += r.relaxed;
    dropped += r.dropped;
    max_relaxed_scale = std::max(max_relaxed_scale, r.max_relaxed_scale);
    worst_acceleration_excess = std::max(worst_acceleration_excess, r.worst_acceleration_excess);
    min_distance = std::min(min_distance, r.min_distance);
    worst_limit_violation = std::max(worst_limit_violation, r.worst_limit_violation);
    worst_velocity_violation = std::max(worst_velocity_violation, r.worst_velocity_violation);
    const double total = static_cast<double>(cycles + r.cycles);
    mean_nwsr =
        (mean_nwsr * static_cast<double>(cycles) + r.mean_nwsr * static_cast<double>(r.cycles)) /
        total;
    mean_nac =
        (mean_nac * static_cast<double>(cycles) + r.mean_nac * static_cast<double>(r.cycles)) /
        total;
    cycles += r.cycles;
    for (std::size_t i = 0; i < outcomes.size(); ++i) outcomes[i] += r.outcomes[i];
    unreachable_but_reachable += r.unreachable_but_reachable;
    for (std::size_t b = 0; b < jerk_histogram.size(); ++b)
      jerk_histogram[b] += r.jerk_histogram[b];
    jerk_max = std::max(jerk_max, r.jerk_max);
  }
};

LoopReport run_waypoints(const config::Scenario& sc, double duration, int count,
                         std::uint64_t seed) {
  auto c = controller(sc);
  LoopReport r;
  std::vector<testing::SphereWaypoints> streams =
      testing::arm_waypoint_streams(sc.waypoints, seed, c->num_arms());
  const int per_segment = static_cast<int>(std::lround(duration / c->dt()));
  long cycles = 0;
  std::mt19937 rng(seed);
  Eigen::VectorXd v_before, a_before;
  bool relaxed_before = true;
  auto step = [&] {
    v_before = c->v();
    a_before = c->a();
    c->update();
    ++cycles;
    const CycleStats& s = c->stats();
    const bool relaxed = s.outcome != CycleOutcome::kOk;
    if (!relaxed && !relaxed_before) {
      for (int i = 0; i < c->dof(); ++i) {
        const double jerk = std::abs(c->a()[i] - a_before[i]) / c->dt();
        r.jerk_max = std::max(r.jerk_max, jerk);
        const auto bin = std::min<std::size_t>(
            static_cast<std::size_t>(jerk / LoopReport::kJerkBin), r.jerk_histogram.size() - 1);
        ++r.jerk_histogram[bin];
      }
    }
    relaxed_before = relaxed;
    if (s.outcome == CycleOutcome::kAccelerationRelaxed) {
      ++r.relaxed;
      if (std::isinf(s.acceleration_scale)) {
        ++r.dropped;
      } else {
        r.max_relaxed_scale = std::max(r.max_relaxed_scale, s.acceleration_scale);
      }
    }
    if (!std::isinf(s.acceleration_scale) &&
        (s.outcome == CycleOutcome::kOk || s.outcome == CycleOutcome::kAccelerationRelaxed)) {
      const double bound = s.acceleration_scale * sc.controller.acceleration_limit;
      const double a = ((c->v() - v_before) / c->dt()).lpNorm<Eigen::Infinity>();
      r.worst_acceleration_excess = std::max(r.worst_acceleration_excess, a - bound);
    }
    if (s.outcome == CycleOutcome::kSoftened || s.outcome == CycleOutcome::kHeld)
      ++r.softened_or_held;
    r.min_distance = std::min(r.min_distance, s.min_distance);
    r.mean_nwsr += s.nwsr;
    r.mean_nac += s.nac;
    for (int a = 0; a < c->num_arms(); ++a) {
      const ArmModel& m = c->arm_model(a);
      for (int j = 0; j < m.dof(); ++j) {
        const double qj = c->q()[c->arm_offset(a) + j];
        const double vj = c->v()[c->arm_offset(a) + j];
        if (!m.joint(j).continuous) {
          r.worst_limit_violation =
              std::max({r.worst_limit_violation, m.q_min()[j] - qj, qj - m.q_max()[j]});
        }
        r.worst_velocity_violation =
            std::max(r.worst_velocity_violation, std::abs(vj) - m.velocity_limit()[j]);
      }
    }
  };
  for (int i = 0; i < count; ++i) {
    std::vector<Waypoint> goals;
    for (int a = 0; a < c->num_arms(); ++a) {
      goals.push_back(streams[static_cast<std::size_t>(a)].next(duration));
      goals.back().id = 1000 * i + a;
      EXPECT_EQ(c->add_waypoint(a, goals.back()), WaypointError::kNone);
    }
    for (int k = 0; k < per_segment; ++k) step();
    for (int a = 0; a < c->num_arms(); ++a) {
      ++r.waypoints;
      auto error = [&] {
        const Eigen::Isometry3d& tip = c->tip_pose(a);
        return std::make_pair(
            (tip.translation() - goals[a].position).norm(),
            so3_log(goals[a].orientation.toRotationMatrix() * tip.linear().transpose()).norm());
      };
      const auto [ep, eo] = error();
      // The controller's outcome of the segment that ended in this last cycle.
      const WaypointProgress& p = c->waypoint_progress(a);
      EXPECT_TRUE(p.ended && p.outcome_id == goals[static_cast<std::size_t>(a)].id);
      ++r.outcomes[static_cast<std::size_t>(p.outcome)];
      EXPECT_EQ(p.outcome == WaypointOutcome::kReached, ep < 1e-3 && eo < 0.01);
      if (ep < 1e-3 && eo < 0.01) {
        ++r.reached;
      } else {
        ++r.constrained;
        if (reachable(*c, a, goals[static_cast<std::size_t>(a)], rng)) {
          ++r.missed_reachable;
          if (p.outcome == WaypointOutcome::kUnreachable) ++r.unreachable_but_reachable;
        }
      }
    }
  }
  r.mean_nwsr /= static_cast<double>(cycles);
  r.mean_nac /= static_cast<double>(cycles);
  r.cycles = cycles;
  return r;
}

struct LoopCase {
  const char* scenario;
  double duration;
  // Of the waypoints, one run each, counted together: 11 the parameters were set on, the others
  // not (see the floors below).
  std::vector<std::uint64_t> seeds;
  // Reached / (reached + not reached though statically reachable): the controller is a local
  // method (no planning), so a few reachable waypoints stay out of reach; the floor is what the
  // shipped configuration achieves (measured), so a regression fails the test.
  double min_reach_fraction;
  // The reference's |jerk| p99.9 outside relaxed cycles [rad/s^3]: issue 13's 100 for one arm
  // and two arms (follow_jerk 95, its projection within the same jerk: 95.5 in every case).
  double max_jerk_p999;
};

class ClosedLoop : public ::testing::TestWithParam<LoopCase> {};

TEST_P(ClosedLoop, LimitsAndClearanceHoldAndWaypointsAreReached) {
  const config::Scenario sc = scenario(GetParam().scenario);
  LoopReport r;
  std::string seeds;
  for (const std::uint64_t seed : GetParam().seeds) {
    r.add(run_waypoints(sc, GetParam().duration, 100, seed));
    if (!seeds.empty()) seeds += ' ';
    seeds += std::to_string(seed);
  }
  std::printf(
      "%s T=%.0f s seeds %s: %d waypoints, %d reached (1 mm, 0.01 rad), %d not (%d of them "
      "reachable "
      "by a static collision-free IK); min distance %.4f m; acceleration-relaxed cycles %d "
      "(%d without the bounds, widest %.0fx), worst excess over the cycle's acceleration bound "
      "%.3g rad/s^2; softened/held %d; mean nWSR %.2f, NAC %.2f; outcomes: %d reached, %d "
      "unreachable (%d of them statically reachable), %d blocked; |jerk| outside relaxed cycles "
      "p99.9 %.1f, max %.1f rad/s^3\n",
      GetParam().scenario, GetParam().duration, seeds.c_str(), r.waypoints, r.reached,
      r.constrained, r.missed_reachable, r.min_distance, r.relaxed, r.dropped, r.max_relaxed_scale,
      r.worst_acceleration_excess, r.softened_or_held, r.mean_nwsr, r.mean_nac, r.outcomes[1],
      r.outcomes[2], r.unreachable_but_reachable, r.outcomes[3], r.jerk_quantile(0.999),
      r.jerk_max);
  EXPECT_LE(r.worst_limit_violation, 1e-9);
  EXPECT_LE(r.worst_velocity_violation, 1e-9);
  // Every cycle keeps its acceleration bound (widened in relaxed cycles), braking before joint
  // limits included.
  EXPECT_LE(r.worst_acceleration_excess, 1e-9);
  EXPECT_GE(r.min_distance, sc.controller.d_buff - 1e-3);
  EXPECT_EQ(r.softened_or_held, 0);
  const double fraction = r.reached / static_cast<double>(r.reached + r.missed_reachable);
  EXPECT_GE(fraction, GetParam().min_reach_fraction);
  EXPECT_LE(r.jerk_quantile(0.999), GetParam().max_jerk_p999);
}

// Floors: what each seed gives (README, closed-loop table), less about 2 %. The closed loop is
// chaotic: a change that moves the motion by a rounding (such as which solver warm-starts a
// projection) moves a case's reach by up to 6 waypoints either way, so a floor guards against
// more than that. Seed 23 was not used to set any parameter (follow_jerk and collision_jerk were
// set on seed 11, the legs' profile, their settling time and the segments' on seeds 31-127; the
// legs' path check looks at the pairs between arms only because its first version, all pairs,
// cost scenario 2 two and three waypoints (seed 23 T = 15 s, seed 11 T = 5 s), README). The
// posture's pause in a segment's settle was found on prints of the misses over seeds 31-127 and
// kept for their totals; on seed 11 it cost scenario 2 at T = 5 s 4 waypoints (0.965 -> 0.919),
// hence a lower floor until the route (0.988 now). Giving way between arms (an arm with no goal
// holds while another goes to its goal and while it is near one at its goal, and searches again; a
// leg whose path crosses another's waits for it) was found on prints of the two-arm misses over
// seeds 31-127 and kept for their totals (README, "Giving way between arms"). Going back to the
// posture instead (for an arm whose goal's path is blocked, and for an earlier arm without a goal)
// was found on prints of the misses over seeds 31-127 and checked on seeds 131-173 (README). Arms
// at their goals staying there (a leg outweighs an arm without a goal; an arm that held near one at
// its goal holds on) was found on scratch traces of seeds 59, 127 and 137 and kept for the totals
// of seeds 31-173 with follow_jerk 95 (README, "Arms at their goals stay there"). A single two-arm
// seed moves by 2-4 % with any change, so the cases not tuned on count four seeds together: 23,
// and 179, 181, 191 of the ten seeds 179-229 whose totals chose follow_jerk 95 over 320 (picked
// before any of them ran alone). They give 0.963 and 0.951 at `0cde102`, floors the issue's
// 0.95; seed 11 alone gives 0.972 and 0.951. A lone arm's route (the segment's path checked
// against the environment, a leg at once when it is blocked, through a via when the straight
// leg is too) was set on seeds 31-127 and checked on 131-229; one arm counts the same four seeds
// together. With the search going on past a goal whose route is blocked (found on prints of the
// misses over seeds 31-127, checked on 131-229, README) they give 1.0, 1.0, 0.991 and 0.991,
// floors the 0.98; seed 11 alone 1.0, 1.0, 0.977 and 0.988.
INSTANTIATE_TEST_SUITE_P(
    PaperScenarios, ClosedLoop,
    ::testing::Values(LoopCase{"scenario1_floor", 15.0, {11}, 0.98, 100},
                      LoopCase{"scenario1_floor", 5.0, {11}, 0.98, 100},
                      LoopCase{"scenario2_sphere", 15.0, {11}, 0.97, 100},
                      LoopCase{"scenario2_sphere", 5.0, {11}, 0.97, 100},
                      LoopCase{"scenario3_two_arms", 15.0, {11}, 0.95, 100},
                      LoopCase{"scenario3_two_arms", 5.0, {11}, 0.92, 100},
                      LoopCase{"scenario1_floor", 15.0, {23, 179, 181, 191}, 0.98, 100},
                      LoopCase{"scenario1_floor", 5.0, {23, 179, 181, 191}, 0.98, 100},
                      LoopCase{"scenario2_sphere", 15.0, {23, 179, 181, 191}, 0.98, 100},
                      LoopCase{"scenario2_sphere", 5.0, {23, 179, 181, 191}, 0.98, 100},
                      LoopCase{"scenario3_two_arms", 15.0, {23, 179, 181, 191}, 0.95, 100},
                      LoopCase{"scenario3_two_arms", 5.0, {23, 179, 181, 191}, 0.95, 100}),
    [](const ::testing::TestParamInfo<LoopCase>& param) {
      std::string name = std::string(param.param.scenario) + "_T" +
                         std::to_string(static_cast<int>(param.param.duration)) + "_seed";
      for (std::size_t i = 0; i < param.param.seeds.size(); ++i) {
        if (i > 0) name += '_';
        name += std::to_string(param.param.seeds[i]);
      }
      return name;
    });

bool within_limits(const Controller& c) {
  for (int a = 0; a < c.num_arms(); ++a) {
    const ArmModel& m = c.arm_model(a);
    for (int j = 0; j < m.dof(); ++j) {
      const double q = c.q()[c.arm_offset(a) + j];
      const double v = c.v()[c.arm_offset(a) + j];
      if (q < m.q_min()[j] - 1e-9 || q > m.q_max()[j] + 1e-9) return false;
      if (std::abs(v) > m.velocity_limit()[j] + 1e-9) return false;
    }
  }
  return true;
}

// A 5 cm sphere crosses the end effector's path at 0.5 m/s while the arm moves between two
// waypoints; the test moves it every cycle (pose and velocity) as the daemon would.
TEST(Controller, SweepingSphereKeepsClearance) {
  const config::Scenario sc = scenario("scenario1_floor");
  auto c = controller(sc);
  const Eigen::Vector3d start = c->tip_pose(0).translation();
  Waypoint w;
  w.position = start + Eigen::Vector3d(-0.1, 0.35, 0.0);
  w.orientation = Eigen::Quaterniond(c->tip_pose(0).linear());
  w.duration = 4.0;
  ASSERT_EQ(c->add_waypoint(0, w), WaypointError::kNone);
  const Eigen::Vector3d velocity(0.0, -0.5, 0.0);  // [m/s] head-on against the arm's motion
  const Eigen::Vector3d midpoint = 0.5 * (start + w.position);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = midpoint - 1.0 * velocity;  // crosses the midpoint after 1 s
  int id = -1;
  ASSERT_EQ(c->collision_world().add_obstacle(Shape::sphere({0, 0, 0}, 0.05), pose, velocity, id),
            ObstacleStatus::kOk);
  double min_obstacle = kInf;
  for (int k = 0; k < 5000; ++k) {
    pose.translation() += velocity * c->dt();
    ASSERT_EQ(c->collision_world().move_obstacle(id, pose, velocity), ObstacleStatus::kOk);
    c->update();
    ASSERT_TRUE(within_limits(*c));
    ASSERT_NE(c->stats().outcome, CycleOutcome::kHeld)
        << "cycle " << k << ": " << c->stats().reason;
    for (int p = 0; p < c->collision_world().num_pairs(); ++p) {
      const PairState& ps = c->collision_world().pair(p);
      if (ps.within_influence && ps.body_b.kind == BodyKind::kObstacle) {
        min_obstacle = std::min(min_obstacle, ps.distance);
      }
    }
    ASSERT_GE(c->stats().min_distance, sc.controller.d_buff - 1e-3) << "cycle " << k;
  }
  std::printf("closest approach to the sweeping sphere: %.4f m\n", min_obstacle);
  EXPECT_LT(min_obstacle, 0.05);  // the sphere did come close: the test is not vacuous
}

// A sphere dropped onto the forearm: the cycle is flagged, no limit is violated and the pair's
// distance never decreases (the link moves away).
TEST(Controller, ObstacleInsertedOverlappingALink) {
  const config::Scenario sc = scenario("scenario1_floor");
  auto c = controller(sc);
  c->build();
  const ArmModel& m = c->arm_model(0);
  ArmData data(m);
  forward_kinematics(m, c->q(), data);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = data.link_pose[static_cast<std::size_t>(m.link_index("ForeArm_Link"))] *
                       Eigen::Vector3d(0, -0.1, 0);  // on the forearm's axis
  int id = -1;
  ASSERT_EQ(c->collision_world().add_obstacle(Shape::sphere({0, 0, 0}, 0.05), pose,
                                              Eigen::Vector3d::Zero(), id),
            ObstacleStatus::kOk);
  c->update();
  // Not frozen: the cycle climbs out of the buffer, and says so.
  EXPECT_GE(c->stats().pairs_inside_buffer, 1);
  EXPECT_TRUE(c->waypoint_progress(0).inside_buffer);
  const int pair = c->stats().min_pair;
  ASSERT_GE(pair, 0);
  EXPECT_NE(c->pair_name(pair).find("obstacle"), std::string::npos) << c->pair_name(pair);
  double d = c->stats().min_distance;
  EXPECT_LT(d, 0.0);
  const PairState first = c->collision_world().pair(pair);
  for (int k = 0; k < 2000; ++k) {
    c->update();
    ASSERT_TRUE(within_limits(*c)) << "cycle " << k;
    // The same pair in this cycle's list (+inf once the broad phase no longer finds it).
    double now = kInf;
    for (int p = 0; p < c->collision_world().num_pairs(); ++p) {
      const PairState& ps = c->collision_world().pair(p);
      if (ps.body_a.arm == first.body_a.arm && ps.body_a.link == first.body_a.link &&
          ps.body_b.kind == first.body_b.kind && ps.body_b.index == first.body_b.index) {
        now = ps.distance;
      }
    }
    ASSERT_GE(now, d - 1e-6) << "cycle " << k;
    d = now;
  }
  std::printf("forearm/obstacle distance after 2 s: %.4f m (outcome %s)\n", d,
              to_string(c->stats().outcome));
}

TEST(Controller, BadWaypointsAreRejectedAndMotionGoesOn) {
  const config::Scenario sc = scenario("scenario1_floor");
  auto reference = controller(sc);
  auto tested = controller(sc);
  const Waypoint good = sphere_waypoint(sc.waypoints.centre, 0.7, {1, 0.2, 0.6}, 2.0);
  reference->add_waypoint(0, good);
  tested->add_waypoint(0, good);
  for (int k = 0; k < 1500; ++k) {
    reference->update();
    tested->update();
    if (k == 500) {
      Waypoint nan = good, skew = good, negative = good;
      nan.position.x() = std::numeric_limits<double>::quiet_NaN();
      nan.replace = true;
      skew.orientation.coeffs() *= 1.1;
      skew.replace = true;
      negative.duration = -1.0;
      negative.replace = true;
      EXPECT_EQ(tested->add_waypoint(0, nan), WaypointError::kNonFinite);
      EXPECT_EQ(tested->add_waypoint(0, skew), WaypointError::kNonUnitQuaternion);
      EXPECT_EQ(tested->add_waypoint(0, negative), WaypointError::kBadDuration);
      EXPECT_EQ(tested->add_waypoint(1, good), WaypointError::kUnknownArm);
      EXPECT_EQ(tested->add_waypoint(-1, good), WaypointError::kUnknownArm);
      EXPECT_STREQ(to_string(WaypointError::kNonUnitQuaternion), "non-unit quaternion");
    }
    ASSERT_EQ(tested->q(), reference->q()) << "cycle " << k;  // bit for bit
  }
}

// Paper mode (finite-difference gradients, no broad phase, cold starts) solves the same QP.
TEST(Controller, PaperModeGivesTheSameMotion) {
  config::Scenario sc = scenario("scenario3_two_arms");
  sc.controller.acceleration_limit = 0.0;  // terms the paper does not have
  sc.controller.collision_deceleration = 0.0;
  sc.controller.jerk_limit = 0.0;
  sc.controller.follow_jerk = 0.0;  // legs are planned for it
  auto fast = controller(sc);
  sc.controller = ControllerSettings::paper_mode(sc.controller);
  auto paper = controller(sc);
  testing::SphereWaypoints left(sc.waypoints, 5), right(sc.waypoints, 6);
  const Waypoint wl = left.next(3.0), wr = right.next(3.0);
  fast->add_waypoint(0, wl);
  fast->add_waypoint(1, wr);
  paper->add_waypoint(0, wl);
  paper->add_waypoint(1, wr);
  double worst = 0;
  int rows = 0;
  for (int k = 0; k < 3000; ++k) {
    fast->update();
    paper->update();
    rows = std::max(rows, fast->stats().collision_rows);
    worst = std::max(worst, (fast->q() - paper->q()).cwiseAbs().maxCoeff());
  }
  std::printf("largest joint difference fast vs paper mode over 3 s: %.2e rad (up to %d rows)\n",
              worst, rows);
  EXPECT_GT(rows, 0);
  EXPECT_LT(worst, 1e-5);
}

TEST(Controller, CycleAllocatesNothing) {
  IKINQP_SKIP_IF_ALLOCATIONS_UNCOUNTED();
  const config::Scenario sc = scenario("scenario3_two_arms");
  auto c = controller(sc);
  testing::SphereWaypoints left(sc.waypoints, 1), right(sc.waypoints, 2);
  c->add_waypoint(0, left.next(2.0));
  c->add_waypoint(1, right.next(2.0));
  int id = -1;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = c->tip_pose(0).translation() + Eigen::Vector3d(0, 0, 0.12);
  ASSERT_EQ(c->collision_world().add_obstacle(Shape::sphere({0, 0, 0}, 0.04), pose,
                                              Eigen::Vector3d(0, 0, -0.1), id),
            ObstacleStatus::kOk);
  c->update();  // warm-up

  {
    testing::AllocationScope scope;
    const Eigen::VectorXd positive_control = Eigen::VectorXd::Zero(64);
    EXPECT_GE(scope.count(), 1) << "the counter does not count";
  }

  int not_ok = 0, rows = 0;
  long allocations = 0;
  {
    testing::AllocationScope scope;
    for (int k = 0; k < 2000; ++k) {
      pose.translation().z() -= 0.1 * c->dt();
      c->collision_world().move_obstacle(id, pose, Eigen::Vector3d(0, 0, -0.1));
      if (k % 500 == 0) c->add_waypoint(0, left.next(0.5));
      c->update();
      not_ok += c->stats().outcome != CycleOutcome::kOk;
      rows += c->stats().collision_rows;
    }
    allocations = scope.count();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(rows, 0);
  // A softened cycle allocates nothing either: an obstacle on a link forces one.
  ArmData data(c->arm_model(1));
  forward_kinematics(c->arm_model(1), c->q().tail(7), data);
  pose.translation() = data.link_pose[4].translation();
  c->collision_world().move_obstacle(id, pose, Eigen::Vector3d::Zero());
  {
    testing::AllocationScope scope;
    c->update();
    allocations = scope.count();
  }
  EXPECT_NE(c->stats().outcome, CycleOutcome::kOk);
  EXPECT_EQ(allocations, 0);
  std::printf("%d non-OK cycles in the counted run\n", not_ok);
}

// A perception-like cloud: 500 spheres (2-4 cm) in a slab that sweeps along +x at 0.3 m/s through
// both arms of scenario 3, one obstacle set moving by its velocity (as the daemon advances it).
// Spheres whose path passes within 0.35 m of a base's shoulder are left out: the base cannot
// move, so no controller could keep those clear.
std::vector<Shape> sweeping_cloud(const config::Scenario& sc, std::mt19937& rng) {
  std::uniform_real_distribution<double> x(-2.6, -1.0), y(-1.2, 1.2), z(0.0, 1.3), r(0.02, 0.04);
  std::vector<Shape> cloud;
  while (cloud.size() < 500) {
    const Eigen::Vector3d p(x(rng), y(rng), z(rng));
    bool clear = true;
    for (const config::ArmConfig& arm : sc.arms) {
      const Eigen::Vector3d shoulder = arm.base * Eigen::Vector3d(0, 0, 0.2);
      clear = clear && std::hypot(p.y() - shoulder.y(), p.z() - shoulder.z()) > 0.35;
    }
    if (clear) cloud.push_back(Shape::sphere(p, r(rng)));
  }
  return cloud;
}

TEST(Controller, SweepingCloudOfFiveHundredSpheresKeepsClearance) {
  config::Scenario sc = scenario("scenario3_two_arms");
  sc.controller.obstacle_sets = 1;
  sc.controller.obstacle_set_capacity = 500;
  auto c = controller(sc);
  std::mt19937 rng(21);
  const std::vector<Shape> cloud = sweeping_cloud(sc, rng);
  const Eigen::Vector3d velocity(0.3, 0.0, 0.0);  // [m/s]
  ASSERT_EQ(c->collision_world().set_obstacle_set(0, cloud, velocity), ObstacleStatus::kOk);
  c->update();  // warm-up
  double min_cloud = kInf;
  int max_rows = 0, not_ok = 0;
  long allocations = 0;
  {
    testing::AllocationScope scope;
    for (int k = 0; k < 9000; ++k) {  // 2.7 m of sweep: the slab passes through both arms
      c->update();
      const CollisionWorld& w = c->collision_world();
      ASSERT_TRUE(within_limits(*c)) << "cycle " << k;
      ASSERT_EQ(w.pairs_dropped(), 0) << "cycle " << k;
      ASSERT_GE(c->stats().min_distance, sc.controller.d_buff - 1e-3)
          << "cycle " << k << ": " << c->pair_name(c->stats().min_pair);
      for (int p = 0; p < w.num_pairs(); ++p) {
        if (w.pair(p).body_b.kind == BodyKind::kObstacleSet) {
          min_cloud = std::min(min_cloud, w.pair(p).distance);
        }
      }
      max_rows = std::max(max_rows, c->stats().collision_rows);
      not_ok += c->stats().outcome != CycleOutcome::kOk ? 1 : 0;
    }
    allocations = scope.count();
  }
#if !IKINQP_TEST_ASAN
  EXPECT_EQ(allocations, 0);
#endif
  std::printf("cloud of 500: closest sphere %.4f m, most rows %d, non-OK cycles %d\n", min_cloud,
              max_rows, not_ok);
  EXPECT_LT(min_cloud, sc.controller.d_infl);  // the cloud did reach the arms
}

// More pairs near than pair_capacity: the cycle keeps the nearest, says how many it left out, and
// keeps every row it has within the capacity.
TEST(Controller, PairsBeyondTheCapacityAreLeftOutAndCounted) {
  config::Scenario sc = scenario("scenario3_two_arms");
  sc.controller.pair_capacity = 8;
  auto c = controller(sc);
  c->update();
  EXPECT_EQ(c->collision_world().pair_capacity(), 8);
  EXPECT_GT(c->stats().pairs_dropped, 0);
  EXPECT_LE(c->stats().collision_rows, 8);
  EXPECT_LE(c->qp().m(), 8);
  EXPECT_GE(c->stats().min_distance, sc.controller.d_buff);
}

// The replay's contract (tools/replay): a cycle's solves stopped by qp_max_time, given back as
// CycleInput::time_caps to a controller without a time cap, stop at the same steps, so every
// cycle comes out bit-identical. Caps of 1-100 us stop solves at steps that depend on the
// machine; the replaying controller never sees the clock.
struct CapCounts {
  int cycles = 0;        // with a capped solve
  int later_steps = 0;   // caps after a solve's first step
  bool differs = false;  // an uncapped controller's motion differs
};

void replay_with_time_caps(double max_time, CapCounts& n) {
  config::Scenario sc = scenario("scenario3_two_arms");
  auto replay = controller(sc);  // a cap of 1 s, never reached
  auto uncapped = controller(sc);
  sc.controller.qp_max_time = max_time;
  auto live = config::make_controller(sc);
  live->reset(config::initial_configuration(sc));
  testing::SphereWaypoints left(sc.waypoints, 5), right(sc.waypoints, 6);
  for (int k = 0; k < 2000; ++k) {
    if (k % 500 == 0) {
      const Waypoint a = left.next(1.0), b = right.next(1.0);
      for (Controller* c : {live.get(), replay.get(), uncapped.get()}) {
        ASSERT_EQ(c->add_waypoint(0, a), WaypointError::kNone);
        ASSERT_EQ(c->add_waypoint(1, b), WaypointError::kNone);
      }
    }
    live->update();
    const CycleStats& st = live->stats();
    CycleInput input;
    input.time_caps = std::span(st.time_caps).first(static_cast<std::size_t>(st.num_time_caps));
    replay->update(input);
    uncapped->update();
    ASSERT_TRUE(replay->q() == live->q()) << "cap " << max_time << " s, cycle " << k;
    ASSERT_EQ(replay->stats().num_time_caps, st.num_time_caps) << "cycle " << k;
    ASSERT_EQ(replay->stats().outcome, st.outcome) << "cycle " << k;
    n.cycles += st.num_time_caps > 0;
    for (int i = 0; i < st.num_time_caps; ++i) n.later_steps += st.time_caps[i].step > 0;
    n.differs = n.differs || uncapped->q() != live->q();
  }
}

TEST(Controller, TimeCapsGivenBackRepeatTheCycleExactly) {
  CapCounts n;
  for (const double max_time : {1e-6, 3e-6, 1e-5, 3e-5, 1e-4}) {  // [s]
    replay_with_time_caps(max_time, n);
    if (HasFatalFailure()) return;
  }
  std::printf("cycles with a capped solve: %d; caps after a solve's first step: %d\n", n.cycles,
              n.later_steps);
  EXPECT_GT(n.cycles, 0);  // not vacuous: the caps did shape cycles
  EXPECT_GT(n.later_steps, 0);
  EXPECT_TRUE(n.differs);  // and without them the motion is another
}

}  // namespace
}  // namespace ikinqp
