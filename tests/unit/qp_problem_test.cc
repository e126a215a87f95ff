#include "ikinqp/qp_problem.h"

#include <gtest/gtest.h>

#include <limits>

namespace ikinqp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(QpProblem, StartsAtCapacityWithNoConstraints) {
  const QpProblem p(4, 6);
  EXPECT_EQ(p.n(), 4);
  EXPECT_EQ(p.m(), 6);
  EXPECT_EQ(p.max_n(), 4);
  EXPECT_EQ(p.max_m(), 6);
  EXPECT_TRUE(p.H().isIdentity());
  EXPECT_TRUE(p.g().isZero());
  EXPECT_TRUE((p.lb().array() == -kInf).all());
  EXPECT_TRUE((p.ubA().array() == kInf).all());
}

TEST(QpProblem, ResizeKeepsStorageAndViewsHaveActiveSize) {
  QpProblem p(5, 8);
  p.A()(1, 2) = 3.0;
  p.lbA()[1] = -2.0;
  const double* storage = p.A().data();
  p.resize(3, 2);
  EXPECT_EQ(p.A().rows(), 2);
  EXPECT_EQ(p.A().cols(), 3);
  EXPECT_EQ(p.H().rows(), 3);
  EXPECT_EQ(p.g().size(), 3);
  EXPECT_EQ(p.ubA().size(), 2);
  EXPECT_EQ(p.A().data(), storage);
  EXPECT_EQ(p.A()(1, 2), 3.0);
  EXPECT_EQ(p.lbA()[1], -2.0);
  p.resize(5, 8);
  EXPECT_EQ(p.A()(1, 2), 3.0);
  const QpProblem& view = p;
  EXPECT_EQ(view.A().rows(), 8);
  p.lb().setZero();
  p.clear_bounds();
  EXPECT_TRUE((view.lb().array() == -kInf).all());
}

}  // namespace
}  // namespace ikinqp
