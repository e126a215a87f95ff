// Kinematics of one Kinova Gen3 (config/gen3/gen3.urdf): FK + end-effector Jacobian, FK + every
// link Jacobian, and one cycle's goal search (GoalIk, the controller's budget of 20 iterations).
#include <benchmark/benchmark.h>

#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "ikinqp/goal_ik.h"
#include "ikinqp/kinematics.h"

namespace {

ikinqp::ArmModel gen3() {
  std::ifstream in(std::string(IKINQP_SOURCE_DIR) + "/config/gen3/gen3.urdf");
  std::stringstream ss;
  ss << in.rdbuf();
  return ikinqp::ArmModel::from_urdf(ss.str(), "base_link", "EndEffector_Link");
}

std::vector<Eigen::VectorXd> configurations(int n) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  std::vector<Eigen::VectorXd> qs;
  for (int i = 0; i < n; ++i) qs.push_back(Eigen::VectorXd::NullaryExpr(7, [&] { return u(rng); }));
  return qs;
}

void BM_FkTipJacobian(benchmark::State& state) {
  const ikinqp::ArmModel arm = gen3();
  ikinqp::ArmData data(arm);
  const auto qs = configurations(64);
  Eigen::Matrix<double, 6, 7> jac;
  std::size_t i = 0;
  for (auto _ : state) {
    ikinqp::forward_kinematics(arm, qs[i++ & 63], data);
    ikinqp::tip_jacobian(arm, data, jac);
    benchmark::DoNotOptimize(jac.data());
  }
}
BENCHMARK(BM_FkTipJacobian);

void BM_FkAllJacobians(benchmark::State& state) {
  const ikinqp::ArmModel arm = gen3();
  ikinqp::ArmData data(arm);
  const auto qs = configurations(64);
  std::size_t i = 0;
  for (auto _ : state) {
    ikinqp::forward_kinematics(arm, qs[i++ & 63], data);
    ikinqp::compute_link_jacobians(arm, data);
    benchmark::DoNotOptimize(data.link_jacobian.back().data());
  }
}
BENCHMARK(BM_FkAllJacobians);

void BM_FkOnly(benchmark::State& state) {
  const ikinqp::ArmModel arm = gen3();
  ikinqp::ArmData data(arm);
  const auto qs = configurations(64);
  std::size_t i = 0;
  for (auto _ : state) {
    ikinqp::forward_kinematics(arm, qs[i++ & 63], data);
    benchmark::DoNotOptimize(data.link_pose.back().data());
  }
}
BENCHMARK(BM_FkOnly);

// A goal 2 m out: no seed converges, so every iteration runs in full, as in the cycles of a search
// for an unreachable waypoint (the controller's costliest kind).
void BM_GoalIk20Iterations(benchmark::State& state) {
  const ikinqp::ArmModel arm = gen3();
  ikinqp::GoalIk ik(arm, ikinqp::GoalIkSettings{});
  Eigen::Isometry3d goal = Eigen::Isometry3d::Identity();
  goal.translation() = Eigen::Vector3d(2.0, 0.0, 0.5);
  const Eigen::VectorXd q0 = Eigen::VectorXd::Zero(7);
  ik.start(goal, q0, q0);
  for (auto _ : state) {
    int budget = 20;
    if (ik.step(budget) == ikinqp::GoalIkEvent::kExhausted) ik.start(goal, q0, q0);
    benchmark::DoNotOptimize(ik.candidate().data());
  }
}
BENCHMARK(BM_GoalIk20Iterations);

}  // namespace

BENCHMARK_MAIN();
