// Distance query per primitive pair type (random poses, about half overlapping), and the full
// collision update + analytic gradients of one and two Gen3 arms (two on a beam at y = +-0.2 m)
// with a floor and two obstacles.
#include <benchmark/benchmark.h>

#include <array>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "ikinqp/collision.h"
#include "ikinqp/distance.h"

namespace {

using ikinqp::Shape;
using ikinqp::ShapeType;

Shape random_shape(ShapeType type, std::mt19937& rng) {
  std::uniform_real_distribution<double> size(0.03, 0.2), pos(-0.25, 0.25);
  std::normal_distribution<double> g;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() =
      Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
  pose.translation() = Eigen::Vector3d(pos(rng), pos(rng), pos(rng));
  switch (type) {
    case ShapeType::kSphere:
      return Shape::sphere(pose.translation(), size(rng));
    case ShapeType::kCapsule: {
      Shape s = Shape::cylinder(pose, size(rng), size(rng));
      s.type = ShapeType::kCapsule;
      return s;
    }
    case ShapeType::kBox:
      return Shape::box(pose, Eigen::Vector3d(size(rng), size(rng), size(rng)));
    case ShapeType::kCylinder:
      return Shape::cylinder(pose, size(rng), size(rng));
    case ShapeType::kHalfSpace:
      return Shape::half_space(pose.linear().col(2), pos(rng));
  }
  return Shape{};
}

// range(0), range(1): shape types of A and B; range(2): 1 = separated poses only.
void BM_Distance(benchmark::State& state) {
  const auto ta = static_cast<ShapeType>(state.range(0));
  const auto tb = static_cast<ShapeType>(state.range(1));
  const bool separated = state.range(2) != 0;
  std::mt19937 rng(2);
  std::vector<std::pair<Shape, Shape>> cases;
  while (cases.size() < 256) {
    Shape a = random_shape(ta, rng), b = random_shape(tb, rng);
    ikinqp::DistanceResult r;
    ikinqp::signed_distance(a, b, r);
    if (separated && r.distance <= 0.0) continue;
    cases.emplace_back(a, b);
  }
  ikinqp::DistanceResult r;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& c = cases[i++ & 255];
    ikinqp::signed_distance(c.first, c.second, r);
    benchmark::DoNotOptimize(r.distance);
  }
  state.SetLabel(std::string(ikinqp::shape_type_name(ta)) + "-" + ikinqp::shape_type_name(tb) +
                 (separated ? " separated" : " mixed"));
}

void pair_args(benchmark::internal::Benchmark* b) {
  for (int sep : {1, 0}) {
    for (int ta = 0; ta < 5; ++ta) {
      for (int tb = ta; tb < 5; ++tb) {
        if (ta == 4 && tb == 4) continue;
        b->Args({ta, tb, sep});
      }
    }
  }
}
BENCHMARK(BM_Distance)->Apply(pair_args);

std::string gen3_urdf() {
  std::ifstream in(std::string(IKINQP_SOURCE_DIR) + "/config/gen3/gen3.urdf");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The capsules of config/gen3/gen3_collision.yaml.
ikinqp::ArmCollisionSpec gen3_spec(double y) {
  using V = Eigen::Vector3d;
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  base.translation() = V(0, y, 0);
  ikinqp::ArmCollisionSpec spec{
      ikinqp::ArmModel::from_urdf(gen3_urdf(), "base_link", "EndEffector_Link", base), {}, {}};
  spec.shapes = {
      {"base_link", Shape::capsule(V(0, 0, 0.06), V(0, 0, 0.15643), 0.06)},
      {"Shoulder_Link", Shape::capsule(V(0, 0, 0), V(0, 0.005375, -0.12838), 0.06)},
      {"HalfArm1_Link", Shape::capsule(V(0, 0, 0), V(0, -0.21038, -0.006375), 0.06)},
      {"HalfArm2_Link", Shape::capsule(V(0, 0, 0), V(0, 0.006375, -0.21038), 0.06)},
      {"ForeArm_Link", Shape::capsule(V(0, 0, 0), V(0, -0.20843, -0.006375), 0.055)},
      {"SphericalWrist1_Link", Shape::capsule(V(0, 0, 0), V(0, 0.00017505, -0.10593), 0.045)},
      {"SphericalWrist2_Link", Shape::capsule(V(0, 0, 0), V(0, -0.10593, -0.00017505), 0.045)},
      {"Bracelet_Link", Shape::capsule(V(0, 0, 0), V(0, 0, -0.025), 0.045)},
  };
  spec.excluded = {{"base_link", "HalfArm1_Link"},
                   {"HalfArm1_Link", "ForeArm_Link"},
                   {"HalfArm2_Link", "SphericalWrist1_Link"},
                   {"SphericalWrist1_Link", "Bracelet_Link"}};
  return spec;
}

// range(0): number of arms; range(1): 1 = analytic gradients, 2 = finite differences.
void BM_CollisionCycle(benchmark::State& state) {
  const int n_arms = static_cast<int>(state.range(0));
  ikinqp::CollisionWorldConfig c;
  if (n_arms == 1) {
    c.arms = {gen3_spec(0.0)};
  } else {
    c.arms = {gen3_spec(0.2), gen3_spec(-0.2)};
  }
  c.environment = {Shape::half_space(Eigen::Vector3d::UnitZ(), 0.0)};
  c.obstacle_capacity = 4;
  c.influence_distance = 0.1;
  ikinqp::CollisionWorld world(c);
  int id = 0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(0.45, 0.0, 0.45);
  world.add_obstacle(Shape::sphere(Eigen::Vector3d::Zero(), 0.08), pose, Eigen::Vector3d::Zero(),
                     id);
  pose.translation() = Eigen::Vector3d(0.35, -0.2, 0.3);
  world.add_obstacle(Shape::box(Eigen::Isometry3d::Identity(), Eigen::Vector3d(0.05, 0.05, 0.1)),
                     pose, Eigen::Vector3d::Zero(), id);
  std::vector<ikinqp::ArmData> data;
  for (int i = 0; i < n_arms; ++i) data.emplace_back(world.arm(i));
  Eigen::VectorXd q(7);
  q << 0, 0.2618, 3.1416, -2.2689, 0, 0.9599, 1.5708;
  Eigen::MatrixXd rows(world.num_pairs(), world.dof());
  const auto mode = state.range(1) == 1 ? ikinqp::GradientMode::kAnalytic
                                        : ikinqp::GradientMode::kFiniteDifference;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  std::vector<Eigen::VectorXd> qs;
  for (int i = 0; i < 64; ++i)
    qs.push_back(q + Eigen::VectorXd::NullaryExpr(7, [&] { return u(rng); }));
  std::size_t i = 0;
  long checked = 0, within = 0;
  for (auto _ : state) {
    const Eigen::VectorXd& qi = qs[i++ & 63];
    for (int a = 0; a < n_arms; ++a)
      ikinqp::forward_kinematics(world.arm(a), qi, data[static_cast<std::size_t>(a)]);
    world.update(data);
    for (int k = 0; k < world.num_pairs(); ++k) {
      if (!world.pair(k).within_influence) continue;
      world.gradient(k, data, rows.row(k), mode);
      ++within;
    }
    checked += world.pairs_checked();
    benchmark::DoNotOptimize(rows.data());
  }
  state.counters["pairs"] = world.num_pairs();
  state.counters["checked"] =
      benchmark::Counter(static_cast<double>(checked), benchmark::Counter::kAvgIterations);
  state.counters["within"] =
      benchmark::Counter(static_cast<double>(within), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_CollisionCycle)->Args({1, 1})->Args({2, 1})->Args({1, 2})->Args({2, 2});

}  // namespace

BENCHMARK_MAIN();
