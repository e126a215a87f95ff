// Collision world on one and two Gen3 arms: the candidate pair list, the broad phase against no
// broad phase, obstacles, the capsule model at home, gradients against central differences of
// the distance (computed here by re-running FK and the update), and heap allocations per cycle.
#include "ikinqp/collision.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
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
  c.obstacle_sets = 1;
  c.obstacle_set_capacity = 450;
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

bool same_body(const BodyRef& x, const BodyRef& y) {
  return x.kind == y.kind && x.arm == y.arm && x.link == y.link && x.index == y.index &&
         x.element == y.element;
}

// Index of the pair of bodies a and b in the world's last update, -1 when absent.
int find_pair(const CollisionWorld& w, const BodyRef& a, const BodyRef& b) {
  for (int k = 0; k < w.num_pairs(); ++k) {
    const PairState& p = w.pair(k);
    if ((same_body(p.body_a, a) && same_body(p.body_b, b)) ||
        (same_body(p.body_a, b) && same_body(p.body_b, a))) {
      return k;
    }
  }
  return -1;
}

// Every pair `full` (no broad phase) finds within d_infl is in `w` within d_infl, at the same
// distance (`exact`: to the bit, else to 4 ulp); returns how many, or -1 at the first one `w`
// lacks or has beyond d_infl.
int expect_pairs_within_influence(const CollisionWorld& full, const CollisionWorld& w, bool exact) {
  int within = 0;
  for (int k = 0; k < full.num_pairs(); ++k) {
    const PairState& f = full.pair(k);
    if (!f.within_influence) continue;
    ++within;
    const int kw = find_pair(w, f.body_a, f.body_b);
    if (kw < 0 || !w.pair(kw).within_influence) {
      ADD_FAILURE() << "pair " << k << (kw < 0 ? " missing" : " beyond d_infl");
      return -1;
    }
    if (exact) {
      EXPECT_EQ(w.pair(kw).distance, f.distance) << "pair " << k;
    } else {
      EXPECT_DOUBLE_EQ(w.pair(kw).distance, f.distance) << "pair " << k;
    }
  }
  return within;
}

TEST(CollisionWorld, Gen3SelfPairs) {
  CollisionWorldConfig c;
  c.arms = {gen3_spec()};
  c.influence_distance = 10.0;  // every pair that can exist is near
  Rig r(c);
  r.set(0, gen3_home());
  r.world.update(r.data);
  const CollisionWorld& w = r.world;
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
  Rig r(two_arm_config(2, 10.0, true));
  const CollisionWorld& w = r.world;
  EXPECT_EQ(w.dof(), 14);
  EXPECT_EQ(w.dof_offset(1), 7);
  r.set(0, gen3_home());
  r.set(1, gen3_home());
  r.world.update(r.data);
  // 17 objects without obstacles (16 capsules, floor): 136 pairs - 24 same-arm skips -
  // base-base - 2 base-floor = 109.
  ASSERT_EQ(w.num_pairs(), 109);
  // Each free obstacle pairs with the 14 links a joint moves.
  int id = 0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(0.5, 0.0, 0.5);
  ASSERT_EQ(r.world.add_obstacle(Shape::sphere({0, 0, 0}, 0.05), pose, {0, 0, 0}, id),
            ObstacleStatus::kOk);
  ASSERT_EQ(r.world.add_obstacle(Shape::sphere({0, 0, 0}, 0.05), pose, {0, 0, 0}, id),
            ObstacleStatus::kOk);
  r.world.update(r.data);
  ASSERT_EQ(w.num_pairs(), 109 + 28);
  for (int k = 0; k < w.num_pairs(); ++k) {
    const PairState& p = w.pair(k);
    EXPECT_TRUE(p.active);
    EXPECT_FALSE(fixed_body(w, p.body_a) && fixed_body(w, p.body_b)) << k;
  }
  EXPECT_EQ(w.pairs_dropped(), 0);
}

// Random spheres and boxes around the arms, some larger than the grid takes.
std::vector<Shape> random_obstacles(std::mt19937& rng, int count) {
  std::uniform_real_distribution<double> x(-0.9, 0.9), z(-0.1, 1.2), size(0.01, 0.08);
  std::vector<Shape> out;
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d p(x(rng), x(rng), z(rng));
    const double s = i % 17 == 0 ? 4.0 * size(rng) : size(rng);  // some beyond grid_obstacle_radius
    if (i % 3 == 0) {
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.translation() = p;
      pose.linear() =
          Eigen::AngleAxisd(x(rng) * 3.0, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
      out.push_back(Shape::box(pose, Eigen::Vector3d(s, 0.5 * s, 0.8 * s)));
    } else {
      out.push_back(Shape::sphere(p, s));
    }
  }
  return out;
}

// The broad phase (grid, bounds, capacity large enough) against brute force: the same world
// without a broad phase, and the test's own signed distances of every link against every set
// primitive, while obstacle sets are replaced (appear, vanish, change size) and move. Set 0 holds
// up to 1500 primitives, more than the cells the links touch, so it is also looked up from the
// links through its own grid; the others go through the links' grid.
TEST(CollisionWorld, BroadPhaseNeverDropsAPairWithinInfluence) {
  constexpr double kInfl = 0.15;
  auto config = [&](bool broad) {
    CollisionWorldConfig c = two_arm_config(3, kInfl, broad);
    c.obstacle_sets = 3;
    c.obstacle_set_capacity = 1500;
    c.pair_capacity = broad ? 2048 : 0;
    return c;
  };
  Rig broad(config(true)), full(config(false));
  std::mt19937 rng(5);
  int id = 0;
  for (Rig* r : {&broad, &full}) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.translation() = Eigen::Vector3d(0.4, 0.0, 0.5);
    ASSERT_EQ(r->world.add_obstacle(Shape::sphere(Eigen::Vector3d::Zero(), 0.1), pose,
                                    Eigen::Vector3d(0, 0.2, 0), id),
              ObstacleStatus::kOk);
    pose.translation() = Eigen::Vector3d(0.3, 0.3, 0.3);
    ASSERT_EQ(r->world.add_obstacle(
                  Shape::box(Eigen::Isometry3d::Identity(), Eigen::Vector3d(0.05, 0.1, 0.05)), pose,
                  Eigen::Vector3d::Zero(), id),
              ObstacleStatus::kOk);
  }
  std::vector<std::vector<Shape>> sets(3);
  std::vector<Eigen::Vector3d> velocity(3, Eigen::Vector3d::Zero());
  std::vector<Eigen::Vector3d> moved(3, Eigen::Vector3d::Zero());
  const CollisionWorldConfig spec = config(true);
  long within = 0, checked_broad = 0, checked_full = 0, set_pairs = 0;
  for (int trial = 0; trial < 120; ++trial) {
    if (trial % 4 == 0) {  // a new frame for one set: appears, changes size or vanishes
      const int s = static_cast<int>(rng() % 3);
      const int count = trial % 24 == 8 ? 0 : static_cast<int>(rng() % (s == 0 ? 1501 : 201));
      sets[static_cast<std::size_t>(s)] = random_obstacles(rng, count);
      velocity[static_cast<std::size_t>(s)] =
          trial % 8 == 0 ? Eigen::Vector3d(0.3, -0.2, 0.1) : Eigen::Vector3d::Zero();
      moved[static_cast<std::size_t>(s)].setZero();
      for (Rig* r : {&broad, &full}) {
        ASSERT_EQ(r->world.set_obstacle_set(s, sets[static_cast<std::size_t>(s)],
                                            velocity[static_cast<std::size_t>(s)]),
                  ObstacleStatus::kOk);
      }
    }
    for (int a = 0; a < 2; ++a) {
      const Eigen::VectorXd q = random_q(broad.world.arm(a), rng);
      broad.set(a, q);
      full.set(a, q);
    }
    broad.world.update(broad.data);
    full.world.update(full.data);
    ASSERT_EQ(broad.world.pairs_dropped(), 0);
    checked_broad += broad.world.pairs_checked();
    checked_full += full.world.pairs_checked();
    const int near = expect_pairs_within_influence(full.world, broad.world, false);
    ASSERT_GE(near, 0) << "trial " << trial;
    within += near;
    // The test's own distances: every link a joint moves against every set primitive.
    for (int a = 0; a < 2; ++a) {
      const ArmModel& m = broad.world.arm(a);
      for (const auto& [link_name, shape] : spec.arms[static_cast<std::size_t>(a)].shapes) {
        const int link = m.link_index(link_name);
        if (m.link_depth(link) == 0) continue;
        const Shape ls = world_shape(
            shape,
            broad.data[static_cast<std::size_t>(a)].link_pose[static_cast<std::size_t>(link)]);
        for (int s = 0; s < 3; ++s) {
          for (std::size_t e = 0; e < sets[static_cast<std::size_t>(s)].size(); ++e) {
            Shape os = sets[static_cast<std::size_t>(s)][e];
            os.pose.translation() += moved[static_cast<std::size_t>(s)];
            DistanceResult r;
            signed_distance(ls, os, r);
            if (!(r.distance < kInfl)) continue;
            ++set_pairs;
            const int kb = find_pair(broad.world, {BodyKind::kArmLink, a, link, -1, -1},
                                     {BodyKind::kObstacleSet, -1, -1, s, static_cast<int>(e)});
            ASSERT_GE(kb, 0) << "trial " << trial << " set " << s << " element " << e;
            EXPECT_NEAR(broad.world.pair(kb).distance, r.distance, 1e-12);
          }
        }
      }
    }
    // The sets move on by their velocity, in both worlds and in the test's copy.
    for (int step = 0; step < 10; ++step) {
      broad.world.advance_obstacles(1e-2);
      full.world.advance_obstacles(1e-2);
      for (int s = 0; s < 3; ++s) {
        moved[static_cast<std::size_t>(s)] += velocity[static_cast<std::size_t>(s)] * 1e-2;
      }
    }
  }
  EXPECT_GT(within, 1000);
  EXPECT_GT(set_pairs, 200);
  EXPECT_LT(checked_broad, checked_full / 10);
  std::printf(
      "narrow-phase pairs per update: broad %.1f, none %.1f; within d_infl %.1f (%.1f "
      "with set primitives)\n",
      static_cast<double>(checked_broad) / 120, static_cast<double>(checked_full) / 120,
      static_cast<double>(within) / 120, static_cast<double>(set_pairs) / 120);
}

// Between updates a fixed pair (links, the floor) is skipped while its bodies cannot have come
// within d_infl since it was last found apart. Two arms sweep their joints at up to 1.5 rad/s
// for 1 ms steps, with a jump to a random configuration every 700 steps (a resync) and probes of
// other configurations in between (a goal check), and for 1400 steps they shake by 2 rad a step,
// far enough for the travel sums to start again from zero (1 km): every pair a world without a
// broad phase finds within d_infl is there with the same distance, and the skip saves work.
TEST(CollisionWorld, FarFixedPairsAreSkippedWithoutLosingAPairWithinInfluence) {
  constexpr double kInfl = 0.15;
  Rig coherent(two_arm_config(0, kInfl, true)), full(two_arm_config(0, kInfl, false));
  Rig fresh(two_arm_config(0, kInfl, true));  // probed only: bounds every fixed pair each time
  std::mt19937 rng(17);
  std::array<Eigen::VectorXd, 2> centre, phase;
  auto jump = [&] {
    for (std::size_t a = 0; a < 2; ++a) {
      centre[a] = random_q(coherent.world.arm(static_cast<int>(a)), rng);
      phase[a] = Eigen::VectorXd::NullaryExpr(7, [&] {
        return std::uniform_real_distribution<double>(0.0, 2.0 * std::numbers::pi)(rng);
      });
    }
  };
  constexpr int kSteps = 5600;
  long within = 0, checked_coherent = 0, checked_fresh = 0;
  for (int step = 0; step < kSteps; ++step) {
    if (step % 700 == 0) jump();
    const double t = 1e-3 * step;
    const bool shake = step >= 3500 && step < 4900;
    for (int a = 0; a < 2; ++a) {
      const ArmModel& m = coherent.world.arm(a);
      Eigen::VectorXd q = centre[static_cast<std::size_t>(a)];
      for (int j = 0; j < m.dof(); ++j) {  // amplitude 1 rad at 1.5 rad/s: speed up to 1.5 rad/s
        q[j] +=
            shake ? 2.0 * (step % 2) : std::sin(1.5 * t + phase[static_cast<std::size_t>(a)][j]);
        if (!m.joint(j).continuous) q[j] = std::clamp(q[j], m.q_min()[j], m.q_max()[j]);
      }
      for (Rig* r : {&coherent, &full, &fresh}) r->set(a, q);
    }
    if (step % 50 == 25) {  // a probe elsewhere must not disturb what the next update skips
      Rig other(two_arm_config(0, kInfl, true));
      for (int a = 0; a < 2; ++a) {
        forward_kinematics(coherent.world.arm(a), random_q(coherent.world.arm(a), rng),
                           other.data[static_cast<std::size_t>(a)]);
      }
      coherent.world.probe(other.data);
    }
    coherent.world.update(coherent.data);
    full.world.update(full.data);
    fresh.world.probe(fresh.data);
    checked_coherent += coherent.world.pairs_checked();
    checked_fresh += fresh.world.pairs_checked();
    const int near = expect_pairs_within_influence(full.world, coherent.world, true);
    ASSERT_GE(near, 0) << "step " << step;
    within += near;
  }
  std::printf("narrow-phase pairs per update: skipping %.1f, bounding all %.1f; within %.1f\n",
              static_cast<double>(checked_coherent) / kSteps,
              static_cast<double>(checked_fresh) / kSteps, static_cast<double>(within) / kSteps);
  EXPECT_GT(within, kSteps);
  EXPECT_LT(checked_coherent, checked_fresh * 9 / 10);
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

  // Free obstacle a: pairs with moving links exist, its velocity reported as B's.
  r.world.update(r.data);
  const ArmModel& m = r.world.arm(0);
  const int bracelet = m.link_index("Bracelet_Link");
  const int wrist2 = m.link_index("SphericalWrist2_Link");
  const int forearm = m.link_index("ForeArm_Link");
  const BodyRef ball_free{BodyKind::kObstacle, -1, -1, a % 2};
  const BodyRef ball_on_bracelet{BodyKind::kObstacle, 0, bracelet, a % 2};
  const BodyRef floor{BodyKind::kWorld, -1, -1, 0};
  auto link = [](int arm, int l) { return BodyRef{BodyKind::kArmLink, arm, l, -1}; };
  int k_fore = find_pair(r.world, link(0, forearm), ball_free);
  ASSERT_GE(k_fore, 0);
  EXPECT_TRUE(r.world.pair(k_fore).within_influence);
  EXPECT_TRUE(r.world.pair(k_fore).velocity_b.isApprox(Eigen::Vector3d(0.1, 0, 0)));
  EXPECT_EQ(find_pair(r.world, floor, ball_free), -1);  // neither moved by a joint
  // Moving changes the distance by the displacement along the normal.
  const PairState before = r.world.pair(k_fore);
  Eigen::Isometry3d moved = pose;
  moved.translation() += 0.01 * before.normal;
  EXPECT_EQ(r.world.move_obstacle(a, moved, Eigen::Vector3d::Zero()), ObstacleStatus::kOk);
  r.world.update(r.data);
  k_fore = find_pair(r.world, link(0, forearm), ball_free);
  ASSERT_GE(k_fore, 0);
  EXPECT_NEAR(r.world.pair(k_fore).distance, before.distance - 0.01, 1e-9);
  EXPECT_EQ(r.world.pair(k_fore).previous_distance, before.distance);

  // Attach to arm 0's bracelet: pairs with the bracelet and the wrist next to it drop out; pairs
  // with the forearm (two joints away), the other arm and the floor stay.
  EXPECT_EQ(r.world.attach_obstacle(a, 2, bracelet), ObstacleStatus::kBadArm);
  EXPECT_EQ(r.world.attach_obstacle(a, 0, 99), ObstacleStatus::kBadLink);
  EXPECT_EQ(r.world.detach_obstacle(a), ObstacleStatus::kNotAttached);
  EXPECT_EQ(r.world.attach_obstacle(a, 0, bracelet), ObstacleStatus::kOk);
  EXPECT_EQ(r.world.move_obstacle(a, pose, Eigen::Vector3d::Zero()), ObstacleStatus::kAttached);
  r.world.update(r.data);
  EXPECT_EQ(find_pair(r.world, link(0, bracelet), ball_on_bracelet), -1);
  EXPECT_EQ(find_pair(r.world, link(0, wrist2), ball_on_bracelet), -1);
  k_fore = find_pair(r.world, link(0, forearm), ball_on_bracelet);
  ASSERT_GE(k_fore, 0);
  EXPECT_NEAR(r.world.pair(k_fore).distance, before.distance - 0.01, 1e-9);  // not moved yet
  EXPECT_TRUE(r.world.pair(k_fore).velocity_b.isZero());
  EXPECT_GE(find_pair(r.world, link(1, forearm), ball_on_bracelet), 0);
  EXPECT_GE(find_pair(r.world, floor, ball_on_bracelet), 0);
  // The attached obstacle follows the flange: rotate joint 4, it keeps its place relative to it.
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
  EXPECT_EQ(find_pair(r.world, floor, ball_free), -1);  // free again: nothing moves either
  k_fore = find_pair(r.world, link(0, forearm), ball_free);
  ASSERT_GE(k_fore, 0);
  EXPECT_NEAR((r.world.pair(k_fore).point_b - expected).norm(), 0.05, 1e-9);
  EXPECT_EQ(r.world.detach_obstacle(a), ObstacleStatus::kNotAttached);
  EXPECT_EQ(r.world.remove_obstacle(a), ObstacleStatus::kOk);
  EXPECT_EQ(r.world.num_obstacles(), 0);
  r.world.update(r.data);
  EXPECT_EQ(find_pair(r.world, link(0, forearm), ball_free), -1);
}

// More near pairs than pair_capacity: the list is full, the rest are counted as dropped, and no
// dropped pair is nearer than a kept one (for spheres against capsules the broad phase's bound is
// the distance itself, so the oracle is the brute-force list of all sphere pairs).
TEST(CollisionWorld, PairCapacityKeepsTheNearestAndSaysSo) {
  CollisionWorldConfig c = two_arm_config(0, 0.15, true);
  c.pair_capacity = 30;
  c.environment.clear();
  c.arms.pop_back();
  Rig r(c);
  r.set(0, gen3_home());
  std::mt19937 rng(11);
  std::vector<Shape> cloud;
  for (const Shape& s : random_obstacles(rng, 450)) {
    if (s.type == ShapeType::kSphere) cloud.push_back(Shape::sphere(s.pose.translation(), 0.03));
  }
  ASSERT_EQ(r.world.set_obstacle_set(0, cloud, Eigen::Vector3d::Zero()), ObstacleStatus::kOk);
  r.world.update(r.data);
  ASSERT_EQ(r.world.num_pairs(), 30);
  // The oracle: every link a joint moves against every sphere.
  const ArmModel& m = r.world.arm(0);
  std::vector<double> all;
  for (const auto& [name, shape] : c.arms[0].shapes) {
    const int link = m.link_index(name);
    if (m.link_depth(link) == 0) continue;
    const Shape ls = world_shape(shape, r.data[0].link_pose[static_cast<std::size_t>(link)]);
    for (const Shape& s : cloud) {
      DistanceResult d;
      signed_distance(ls, s, d);
      if (d.distance < 0.15) all.push_back(d.distance);
    }
  }
  double kept_sphere_max = -1.0;
  int kept_spheres = 0;
  for (int k = 0; k < r.world.num_pairs(); ++k) {
    const PairState& p = r.world.pair(k);
    if (p.body_b.kind != BodyKind::kObstacleSet) continue;
    ++kept_spheres;
    kept_sphere_max = std::max(kept_sphere_max, p.distance);
  }
  ASSERT_GT(static_cast<int>(all.size()), 30);
  ASSERT_GT(kept_spheres, 0);
  EXPECT_GE(r.world.pairs_dropped(), static_cast<int>(all.size()) - kept_spheres);
  std::sort(all.begin(), all.end());
  // The kept sphere pairs are the nearest ones: the farthest kept is the kept_spheres-th nearest.
  EXPECT_NEAR(kept_sphere_max, all[static_cast<std::size_t>(kept_spheres) - 1], 1e-12);
}

TEST(CollisionWorld, ObstacleSetsAreReplacedAtOnceAndMoveWithTheirVelocity) {
  CollisionWorldConfig c;
  c.arms = {gen3_spec()};
  c.obstacle_sets = 2;
  c.obstacle_set_capacity = 3;
  c.influence_distance = 10.0;
  Rig r(c);
  r.set(0, gen3_home());
  const std::vector<Shape> frame = {Shape::sphere({0.5, 0, 0.4}, 0.05),
                                    Shape::sphere({0.6, 0, 0.4}, 0.05)};
  ASSERT_EQ(r.world.set_obstacle_set(0, frame, {0, 0.5, 0}), ObstacleStatus::kOk);
  EXPECT_EQ(r.world.obstacle_set_size(0), 2);
  // Errors change nothing: a bad set index, too many primitives, a bad shape, a bad velocity.
  const std::vector<Shape> four(4, Shape::sphere({0, 0, 1}, 0.1));
  std::vector<Shape> bad = frame;
  bad[1].radius = -1.0;
  EXPECT_EQ(r.world.set_obstacle_set(2, frame, {0, 0, 0}), ObstacleStatus::kBadSet);
  EXPECT_EQ(r.world.set_obstacle_set(-1, frame, {0, 0, 0}), ObstacleStatus::kBadSet);
  EXPECT_EQ(r.world.set_obstacle_set(0, four, {0, 0, 0}), ObstacleStatus::kBadSet);
  EXPECT_EQ(r.world.set_obstacle_set(0, bad, {0, 0, 0}), ObstacleStatus::kBadShape);
  EXPECT_EQ(r.world.set_obstacle_set(0, frame, {0, NAN, 0}), ObstacleStatus::kBadShape);
  EXPECT_EQ(r.world.obstacle_set_size(0), 2);
  for (int k = 0; k < 100; ++k) r.world.advance_obstacles(1e-3);  // 0.05 m along y
  EXPECT_NEAR(r.world.obstacle_set_shape(0, 1).pose.translation().y(), 0.05, 1e-12);
  r.world.update(r.data);
  int in_set = 0;
  for (int k = 0; k < r.world.num_pairs(); ++k) {
    const PairState& p = r.world.pair(k);
    if (p.body_b.kind != BodyKind::kObstacleSet) continue;
    ++in_set;
    EXPECT_TRUE(p.velocity_b.isApprox(Eigen::Vector3d(0, 0.5, 0)));
    const double centre_y = p.point_b.y() - 0.05 * p.normal.y();  // witness = centre + r n
    EXPECT_NEAR(centre_y, 0.05, 1e-9);
  }
  EXPECT_EQ(in_set, 2 * 7);  // each primitive against the 7 links a joint moves
  // A new frame replaces the old one at once, at rest where it is given; an empty one clears.
  ASSERT_EQ(r.world.set_obstacle_set(0, std::vector<Shape>{Shape::sphere({0.5, 0.3, 0.4}, 0.05)},
                                     {0, 0, 0}),
            ObstacleStatus::kOk);
  r.world.advance_obstacles(0.1);
  EXPECT_NEAR(r.world.obstacle_set_shape(0, 0).pose.translation().y(), 0.3, 1e-12);
  ASSERT_EQ(r.world.set_obstacle_set(1, frame, {0, 0, 0}), ObstacleStatus::kOk);
  r.world.update(r.data);
  EXPECT_EQ(r.world.num_pairs(), 16 + 3 * 7);
  ASSERT_EQ(r.world.set_obstacle_set(0, std::span<const Shape>{}, {0, 0, 0}), ObstacleStatus::kOk);
  ASSERT_EQ(r.world.set_obstacle_set(1, std::span<const Shape>{}, {0, 0, 0}), ObstacleStatus::kOk);
  r.world.update(r.data);
  EXPECT_EQ(r.world.num_pairs(), 16);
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
// re-run FK and probe the world there, read the pair's distance.
double fd_distance(Rig& r, const Eigen::VectorXd& q, const PairState& pair, int j, double h) {
  auto dist = [&](double s) {
    Eigen::VectorXd qq = q;
    qq[j] += s;
    r.set(0, qq.head(7));
    if (r.world.num_arms() > 1) r.set(1, qq.tail(7));
    r.world.probe(r.data);
    const int now = find_pair(r.world, pair.body_a, pair.body_b);
    return now < 0 ? std::numeric_limits<double>::infinity() : r.world.pair(now).distance;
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
    std::vector<PairState> pairs;  // by bodies: which pairs an update lists depends on the last
    for (int k = 0; k < r.world.num_pairs(); ++k) {
      const PairState& p = r.world.pair(k);
      if (p.within_influence && p.distance > 1e-3) pairs.push_back(p);
    }
    for (const PairState& pair : pairs) {
      r.set(0, q.head(7));
      r.set(1, q.tail(7));
      r.world.update(r.data);
      const int k = find_pair(r.world, pair.body_a, pair.body_b);
      ASSERT_GE(k, 0);
      r.world.gradient(k, r.data, analytic);
      r.world.gradient(k, r.data, fdmode, GradientMode::kFiniteDifference, 1e-6);
      worst_mode = std::max(worst_mode, (analytic - fdmode).cwiseAbs().maxCoeff());
      for (int j = 0; j < 14; ++j) {
        const double g1 = fd_distance(r, q, pair, j, 1e-6);
        const double g2 = fd_distance(r, q, pair, j, 1e-5);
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
  std::mt19937 cloud_rng(9);
  ASSERT_EQ(r.world.set_obstacle_set(0, random_obstacles(cloud_rng, 300), {0.1, 0, 0}),
            ObstacleStatus::kOk);
  Eigen::MatrixXd jac(6, 7), jp(3, 7), rows(r.world.pair_capacity(), 14);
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
    r.world.advance_obstacles(1e-3);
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
