// Collision world on one and two Gen3 arms: the candidate pair list, the broad phase against no
// broad phase, obstacles, the capsule model at home, gradients against central differences of
// the distance (computed here by re-running FK and the update), and heap allocations per cycle.
#include "ikinqp/collision.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "allocation_counter.h"
#include "gen3_fixture.h"

namespace ikinqp {
namespace {

using test::beam_base;
using test::gen3_home;
using test::gen3_spec;

Eigen::VectorXd random_q(const ArmModel& arm, std::mt19937& rng) {
  Eigen::VectorXd q(arm.dof());
  for (int j = 0; j < arm.dof(); ++j) {
    const double lo = arm.joint(j).continuous ? -std::numbers::pi : arm.q_min()[j];
    const double hi = arm.joint(j).continuous ? std::numbers::pi : arm.q_max()[j];
    q[j] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

CollisionWorldConfig two_arm_config(int capacity, double d_infl, bool broad) {
  CollisionWorldConfig c;
  c.arms = {gen3_spec(beam_base(0.2)), gen3_spec(beam_base(-0.2))};
  c.environment = {Shape::half_space(Eigen::Vector3d::UnitZ(), 0.0)};
  c.obstacle_capacity = capacity;
  c.influence_distance = d_infl;
  c.broad_phase = broad;
  return c;
}

struct Rig {
  explicit Rig(CollisionWorldConfig c) : world(std::move(c)) {
    for (int i = 0; i < world.num_arms(); ++i) data.emplace_back(world.arm(i));
  }
  void set(int arm, const Eigen::VectorXd& q) {
    forward_kinematics(world.arm(arm), q, data[static_cast<std::size_t>(arm)]);
  }
  CollisionWorld world;
  std::vector<ArmData> data;
};

bool fixed_body(const CollisionWorld& w, const BodyRef& b) {
  if (b.arm < 0) return true;
  return w.arm(b.arm).link_depth(b.link) == 0;
}

TEST(CollisionWorld, Gen3SelfPairs) {
  CollisionWorldConfig c;
  c.arms = {gen3_spec()};
  const CollisionWorld w(c);
  // 8 capsules: 28 pairs - 7 parent-child - 5 excluded.
  ASSERT_EQ(w.num_pairs(), 16);
  const ArmModel& m = w.arm(0);
  const auto spec = gen3_spec();
  for (int k = 0; k < w.num_pairs(); ++k) {
    const PairState& p = w.pair(k);
    EXPECT_TRUE(p.active);
    EXPECT_EQ(p.body_a.kind, BodyKind::kArmLink);
    EXPECT_EQ(p.body_b.kind, BodyKind::kArmLink);
    EXPECT_GE(std::abs(m.link_depth(p.body_a.link) - m.link_depth(p.body_b.link)), 2);
    for (const auto& [x, y] : spec.excluded) {
      const int lx = m.link_index(x), ly = m.link_index(y);
      EXPECT_FALSE((p.body_a.link == lx && p.body_b.link == ly) ||
                   (p.body_a.link == ly && p.body_b.link == lx));
    }
  }
}

TEST(CollisionWorld, TwoArmsFloorAndSlotsPairList) {
  const CollisionWorld w(two_arm_config(2, 0.1, true));
  EXPECT_EQ(w.dof(), 14);
  EXPECT_EQ(w.dof_offset(1), 7);
  // 19 objects (16 capsules, floor, 2 slots): 171 pairs - 24 same-arm skips - base-base -
  // 2 base-floor = 144, of which 35 involve a slot (inactive until obstacles exist).
  ASSERT_EQ(w.num_pairs(), 144);
  int active = 0;
  for (int k = 0; k < w.num_pairs(); ++k) {
    const PairState& p = w.pair(k);
    if (!p.active) continue;
    ++active;
    EXPECT_FALSE(fixed_body(w, p.body_a) && fixed_body(w, p.body_b)) << k;
  }
  EXPECT_EQ(active, 109);
}

TEST(CollisionWorld, BroadPhaseDropsNothingWithinInfluence) {
  Rig broad(two_arm_config(2, 0.08, true)), full(two_arm_config(2, 0.08, false));
  int id = 0;
  for (Rig* r : {&broad, &full}) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.translation() = Eigen::Vector3d(0.4, 0.0, 0.5);
    ASSERT_EQ(r->world.add_obstacle(Shape::sphere(Eigen::Vector3d::Zero(), 0.1), pose,
                                    Eigen::Vector3d::Zero(), id),
              ObstacleStatus::kOk);
    pose.translation() = Eigen::Vector3d(0.3, 0.3, 0.3);
    ASSERT_EQ(r->world.add_obstacle(
                  Shape::box(Eigen::Isometry3d::Identity(), Eigen::Vector3d(0.05, 0.1, 0.05)), pose,
                  Eigen::Vector3d::Zero(), id),
              ObstacleStatus::kOk);
  }
  std::mt19937 rng(5);
  long checked_broad = 0, checked_full = 0, within = 0;
  for (int trial = 0; trial < 300; ++trial) {
    for (int a = 0; a < 2; ++a) {
      const Eigen::VectorXd q = random_q(broad.world.arm(a), rng);
      broad.set(a, q);
      full.set(a, q);
    }
    broad.world.update(broad.data);
    full.world.update(full.data);
    checked_broad += broad.world.pairs_checked();
    checked_full += full.world.pairs_checked();
    for (int k = 0; k < full.world.num_pairs(); ++k) {
      const PairState& f = full.world.pair(k);
      const PairState& b = broad.world.pair(k);
      ASSERT_EQ(f.within_influence, b.within_influence) << k;
      if (f.within_influence) {
        ++within;
        EXPECT_DOUBLE_EQ(f.distance, b.distance);
      }
    }
  }
  EXPECT_GT(within, 100);
  EXPECT_LT(checked_broad, checked_full / 2);
  std::printf("narrow-phase pairs per update: broad %.1f, none %.1f; within d_infl %.1f\n",
              static_cast<double>(checked_broad) / 300, static_cast<double>(checked_full) / 300,
              static_cast<double>(within) / 300);
}

TEST(CollisionWorld, ObstacleLifecycle) {
  Rig r(two_arm_config(2, 10.0, true));  // large d_infl: every active pair is evaluated
  r.set(0, gen3_home());
  r.set(1, gen3_home());
  r.world.update(r.data);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(0.5, 0.2, 0.4);
  const Shape ball = Shape::sphere(Eigen::Vector3d::Zero(), 0.05);
  int a = -1, b = -1, c = -1;
  EXPECT_EQ(r.world.add_obstacle(ball, pose, Eigen::Vector3d(0.1, 0, 0), a), ObstacleStatus::kOk);
  EXPECT_EQ(r.world.add_obstacle(ball, pose, Eigen::Vector3d::Zero(), b), ObstacleStatus::kOk);
  EXPECT_EQ(r.world.add_obstacle(ball, pose, Eigen::Vector3d::Zero(), c), ObstacleStatus::kFull);
  EXPECT_EQ(r.world.num_obstacles(), 2);
  Shape bad = ball;
  bad.radius = -1;
  EXPECT_EQ(r.world.add_obstacle(bad, pose, Eigen::Vector3d::Zero(), c), ObstacleStatus::kBadShape);
  EXPECT_EQ(r.world.remove_obstacle(b), ObstacleStatus::kOk);
  EXPECT_EQ(r.world.remove_obstacle(b), ObstacleStatus::kUnknownId);
  EXPECT_EQ(r.world.move_obstacle(b, pose, Eigen::Vector3d::Zero()), ObstacleStatus::kUnknownId);
  EXPECT_EQ(r.world.move_obstacle(12345, pose, Eigen::Vector3d::Zero()),
            ObstacleStatus::kUnknownId);
  int b2 = -1;
  EXPECT_EQ(r.world.add_obstacle(ball, pose, Eigen::Vector3d::Zero(), b2), ObstacleStatus::kOk);
  EXPECT_NE(b2, b);  // same slot, new id: the stale id stays unknown
  EXPECT_EQ(r.world.remove_obstacle(b), ObstacleStatus::kUnknownId);
  EXPECT_EQ(r.world.remove_obstacle(b2), ObstacleStatus::kOk);

  // Free obstacle a: pairs with moving links are active, its velocity reported as B's.
  r.world.update(r.data);
  const ArmModel& m = r.world.arm(0);
  const int bracelet = m.link_index("Bracelet_Link");
  const int wrist2 = m.link_index("SphericalWrist2_Link");
  const int forearm = m.link_index("ForeArm_Link");
  auto find = [&](BodyKind kb, int arm, int link) {
    for (int k = 0; k < r.world.num_pairs(); ++k) {
      const PairState& p = r.world.pair(k);
      if (p.body_a.kind == BodyKind::kArmLink && p.body_a.arm == arm && p.body_a.link == link &&
          p.body_b.kind == kb && p.body_b.index == (kb == BodyKind::kObstacle ? a % 2 : 0)) {
        return k;
      }
    }
    return -1;
  };
  const int k_fore = find(BodyKind::kObstacle, 0, forearm);
  ASSERT_GE(k_fore, 0);
  EXPECT_TRUE(r.world.pair(k_fore).within_influence);
  EXPECT_TRUE(r.world.pair(k_fore).velocity_b.isApprox(Eigen::Vector3d(0.1, 0, 0)));
  // Moving changes the distance by the displacement along the normal.
  const PairState before = r.world.pair(k_fore);
  Eigen::Isometry3d moved = pose;
  moved.translation() += 0.01 * before.normal;
  EXPECT_EQ(r.world.move_obstacle(a, moved, Eigen::Vector3d::Zero()), ObstacleStatus::kOk);
  r.world.update(r.data);
  EXPECT_NEAR(r.world.pair(k_fore).distance, before.distance - 0.01, 1e-9);

  // Attach to arm 0's bracelet: pairs with the bracelet and the wrist next to it drop out; pairs
  // with the forearm (two joints away), the other arm and the floor stay.
  EXPECT_EQ(r.world.attach_obstacle(a, 2, bracelet), ObstacleStatus::kBadArm);
  EXPECT_EQ(r.world.attach_obstacle(a, 0, 99), ObstacleStatus::kBadLink);
  EXPECT_EQ(r.world.detach_obstacle(a), ObstacleStatus::kNotAttached);
  EXPECT_EQ(r.world.attach_obstacle(a, 0, bracelet), ObstacleStatus::kOk);
  EXPECT_EQ(r.world.move_obstacle(a, pose, Eigen::Vector3d::Zero()), ObstacleStatus::kAttached);
  r.world.update(r.data);
  EXPECT_FALSE(r.world.pair(find(BodyKind::kObstacle, 0, bracelet)).active);
  EXPECT_FALSE(r.world.pair(find(BodyKind::kObstacle, 0, wrist2)).active);
  EXPECT_TRUE(r.world.pair(k_fore).active);
  EXPECT_TRUE(r.world.pair(k_fore).body_b.arm == 0 && r.world.pair(k_fore).body_b.link == bracelet);
  EXPECT_NEAR(r.world.pair(k_fore).distance, before.distance - 0.01, 1e-9);  // not moved yet
  EXPECT_TRUE(r.world.pair(k_fore).velocity_b.isZero());
  EXPECT_TRUE(r.world.pair(find(BodyKind::kObstacle, 1, forearm)).active);
  bool floor_pair = false;
  for (int k = 0; k < r.world.num_pairs(); ++k) {
    const PairState& p = r.world.pair(k);
    if (p.body_a.kind == BodyKind::kWorld && p.body_b.kind == BodyKind::kObstacle &&
        p.body_b.index == a % 2) {
      floor_pair = p.active;
    }
  }
  EXPECT_TRUE(floor_pair);
  // The attached obstacle follows the flange: rotate joint 7, it keeps its place relative to it.
  const Eigen::Isometry3d rel =
      r.data[0].link_pose[static_cast<std::size_t>(bracelet)].inverse() * moved;
  Eigen::VectorXd q = gen3_home();
  q[3] += 0.3;
  r.set(0, q);
  r.world.update(r.data);
  ASSERT_EQ(r.world.detach_obstacle(a), ObstacleStatus::kOk);
  r.world.update(r.data);
  const Eigen::Vector3d expected =
      (r.data[0].link_pose[static_cast<std::size_t>(bracelet)] * rel).translation();
  // Distance from the floor to the (detached) ball is its height minus its radius.
  for (int k = 0; k < r.world.num_pairs(); ++k) {
    const PairState& p = r.world.pair(k);
    if (p.body_a.kind == BodyKind::kWorld && p.body_b.kind == BodyKind::kObstacle &&
        p.body_b.index == a % 2) {
      EXPECT_FALSE(p.active);  // free again: neither body is moved by a joint
    }
  }
  const PairState& fore = r.world.pair(k_fore);
  ASSERT_TRUE(fore.active);
  EXPECT_NEAR((fore.point_b - expected).norm(), 0.05, 1e-9);
  EXPECT_EQ(r.world.detach_obstacle(a), ObstacleStatus::kNotAttached);
  EXPECT_EQ(r.world.remove_obstacle(a), ObstacleStatus::kOk);
  EXPECT_EQ(r.world.num_obstacles(), 0);
  EXPECT_FALSE(r.world.pair(k_fore).active);
}

TEST(CollisionWorld, Gen3HomeHasNoSelfPenetration) {
  CollisionWorldConfig c;
  c.arms = {gen3_spec()};
  c.influence_distance = 10.0;
  Rig r(c);
  r.set(0, gen3_home());
  r.world.update(r.data);
  for (int k = 0; k < r.world.num_pairs(); ++k) {
    const PairState& p = r.world.pair(k);
    ASSERT_TRUE(p.within_influence);
    EXPECT_GT(p.distance, 0.0) << r.world.arm(0).link_name(p.body_a.link) << " - "
                               << r.world.arm(0).link_name(p.body_b.link);
  }
}

// Central differences of the distance, by the test: perturb joint j of the global vector,
// re-run FK and the update, read the pair's distance.
double fd_distance(Rig& r, const Eigen::VectorXd& q, int k, int j, double h) {
  auto dist = [&](double s) {
    Eigen::VectorXd qq = q;
    qq[j] += s;
    r.set(0, qq.head(7));
    if (r.world.num_arms() > 1) r.set(1, qq.tail(7));
    r.world.update(r.data);
    return r.world.pair(k).distance;
  };
  const double g = (dist(h) - dist(-h)) / (2 * h);
  return g;
}

TEST(CollisionWorld, AnalyticGradientMatchesCentralDifferences) {
  Rig r(two_arm_config(2, 0.3, true));
  int id = 0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(0.45, 0.1, 0.45);
  ASSERT_EQ(r.world.add_obstacle(Shape::sphere(Eigen::Vector3d::Zero(), 0.08), pose,
                                 Eigen::Vector3d::Zero(), id),
            ObstacleStatus::kOk);
  pose.translation() = Eigen::Vector3d(0.3, -0.3, 0.5);
  ASSERT_EQ(r.world.add_obstacle(
                Shape::box(Eigen::Isometry3d::Identity(), Eigen::Vector3d(0.05, 0.08, 0.1)), pose,
                Eigen::Vector3d::Zero(), id),
            ObstacleStatus::kOk);
  std::mt19937 rng(23);
  Eigen::RowVectorXd analytic(14), fdmode(14);
  double worst = 0, worst_mode = 0;
  int compared = 0;
  for (int trial = 0; trial < 60; ++trial) {
    Eigen::VectorXd q(14);
    q << random_q(r.world.arm(0), rng), random_q(r.world.arm(1), rng);
    r.set(0, q.head(7));
    r.set(1, q.tail(7));
    r.world.update(r.data);
    std::vector<int> pairs;
    for (int k = 0; k < r.world.num_pairs(); ++k) {
      const PairState& p = r.world.pair(k);
      if (p.within_influence && p.distance > 1e-3) pairs.push_back(k);
    }
    for (int k : pairs) {
      r.set(0, q.head(7));
      r.set(1, q.tail(7));
      r.world.update(r.data);
      r.world.gradient(k, r.data, analytic);
      r.world.gradient(k, r.data, fdmode, GradientMode::kFiniteDifference, 1e-6);
      worst_mode = std::max(worst_mode, (analytic - fdmode).cwiseAbs().maxCoeff());
      for (int j = 0; j < 14; ++j) {
        const double g1 = fd_distance(r, q, k, j, 1e-6);
        const double g2 = fd_distance(r, q, k, j, 1e-5);
        if (std::abs(g1 - g2) > 1e-6) continue;  // not smooth here (closest feature switches)
        worst = std::max(worst, std::abs(analytic[j] - g1));
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 1000);
  EXPECT_LT(worst, 1e-6);
  EXPECT_LT(worst_mode, 1e-4);
  std::printf("gradients compared %d, worst |analytic - central| %.2e, |analytic - fd mode| %.2e\n",
              compared, worst, worst_mode);
}

TEST(CollisionWorld, CycleAllocatesNothing) {
  IKINQP_SKIP_IF_ALLOCATIONS_UNCOUNTED();
  Rig r(two_arm_config(4, 0.2, true));
  int id = 0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(0.45, 0.1, 0.45);
  ASSERT_EQ(r.world.add_obstacle(Shape::sphere(Eigen::Vector3d::Zero(), 0.08), pose,
                                 Eigen::Vector3d::Zero(), id),
            ObstacleStatus::kOk);
  pose.translation() = Eigen::Vector3d(0.35, -0.2, 0.4);
  ASSERT_EQ(r.world.add_obstacle(Shape::cylinder(Eigen::Isometry3d::Identity(), 0.05, 0.1), pose,
                                 Eigen::Vector3d::Zero(), id),
            ObstacleStatus::kOk);
  Eigen::MatrixXd jac(6, 7), jp(3, 7), rows(r.world.num_pairs(), 14);
  std::mt19937 rng(3);
  std::vector<Eigen::VectorXd> qs;
  for (int i = 0; i < 50; ++i) qs.push_back(random_q(r.world.arm(0), rng));

  {
    testing::AllocationScope scope;  // positive control: the counter sees new and Eigen's malloc
    const std::vector<int> v(3);
    const Eigen::VectorXd e = Eigen::VectorXd::Zero(8);
    ASSERT_EQ(v.size() + static_cast<std::size_t>(e.size()), 11u);
    EXPECT_GE(scope.count(), 2);
  }

  testing::AllocationScope scope;
  int within = 0;
  for (const Eigen::VectorXd& q : qs) {
    r.set(0, q);
    r.set(1, q);
    compute_link_jacobians(r.world.arm(0), r.data[0]);
    tip_jacobian(r.world.arm(0), r.data[0], jac);
    point_jacobian(r.world.arm(0), r.data[0], 5, Eigen::Vector3d(0.1, 0.2, 0.3), jp);
    r.world.update(r.data);
    for (int k = 0; k < r.world.num_pairs(); ++k) {
      within += r.world.pair(k).within_influence ? 1 : 0;
      r.world.gradient(k, r.data, rows.row(k));
      r.world.gradient(k, r.data, rows.row(k), GradientMode::kFiniteDifference);
    }
    id = 0;
    r.world.move_obstacle(id, pose, Eigen::Vector3d::Zero());
  }
  EXPECT_EQ(scope.count(), 0);
  EXPECT_GT(within, 50);
}

}  // namespace
TEST(CollisionWorld, FreeObstaclesAdvanceWithTheirVelocity) {
  CollisionWorldConfig c;
  c.arms = {gen3_spec()};
  c.obstacle_capacity = 2;
  c.influence_distance = 10.0;  // every pair evaluated
  CollisionWorld w(c);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(1.5, 0.0, 0.4);
  int moving = -1, still = -1;
  ASSERT_EQ(w.add_obstacle(Shape::sphere({0, 0, 0}, 0.05), pose, {0, 0.5, 0}, moving),
            ObstacleStatus::kOk);
  ASSERT_EQ(w.add_obstacle(Shape::sphere({0, 0, 0}, 0.05), pose, {0, 0, 0}, still),
            ObstacleStatus::kOk);
  for (int k = 0; k < 100; ++k) w.advance_obstacles(1e-3);
  // The sphere centres, seen through the witnesses of their pairs with the arm.
  std::vector<ArmData> data{ArmData(w.arm(0))};
  forward_kinematics(w.arm(0), gen3_home(), data[0]);
  w.update(data);
  double moving_y = NAN, still_y = NAN;
  for (int k = 0; k < w.num_pairs(); ++k) {
    const PairState& p = w.pair(k);
    if (!p.within_influence || p.body_b.kind != BodyKind::kObstacle) continue;
    const double centre_y = p.point_b.y() - 0.05 * p.normal.y();  // witness = centre + r n
    (p.body_b.index == 0 ? moving_y : still_y) = centre_y;
  }
  EXPECT_NEAR(moving_y, 0.05, 1e-9);  // 0.5 m/s for 0.1 s
  EXPECT_NEAR(still_y, 0.0, 1e-9);
}

}  // namespace ikinqp
