#include "sphere_waypoints.h"

#include <gtest/gtest.h>

namespace ikinqp::tools {
namespace {

config::WaypointConfig sphere() {
  config::WaypointConfig c;
  c.centre = Eigen::Vector3d(0.0, 0.0, 0.28481);
  c.radius = 0.9;
  c.min_height = 0.1;
  return c;
}

TEST(SphereSampler, PointsOnTheSphereAboveMinHeightFacingOutward) {
  const config::WaypointConfig c = sphere();
  SphereSampler s(c, 1, 0);
  for (int i = 0; i < 2000; ++i) {
    const Pose p = s.next();
    EXPECT_NEAR((p.position - c.centre).norm(), c.radius, 1e-12);
    EXPECT_GE(p.position.z(), c.min_height);
    EXPECT_NEAR(p.orientation.norm(), 1.0, 1e-12);
    const Eigen::Matrix3d r = p.orientation.toRotationMatrix();
    const Eigen::Vector3d outward = (p.position - c.centre).normalized();
    EXPECT_NEAR(r.col(2).dot(outward), 1.0, 1e-12);  // end-effector z along the normal
    EXPECT_LE(r.col(0).z(), 1e-12);                  // x points downward (or level)
  }
}

TEST(SphereSampler, ReproducibleBySeedAndIndependentPerStream) {
  const config::WaypointConfig c = sphere();
  SphereSampler a(c, 7, 0), b(c, 7, 0), other_seed(c, 8, 0), other_arm(c, 7, 1);
  for (int i = 0; i < 100; ++i) {
    const Pose pa = a.next();
    const Pose pb = b.next();
    EXPECT_EQ(pa.position, pb.position);
    EXPECT_EQ(pa.orientation.coeffs(), pb.orientation.coeffs());
    EXPECT_GT((pa.position - other_seed.next().position).norm(), 1e-9);
    EXPECT_GT((pa.position - other_arm.next().position).norm(), 1e-9);
  }
}

TEST(SphereSampler, CoversTheCapUniformly) {
  config::WaypointConfig c = sphere();
  c.min_height = c.centre.z();  // upper hemisphere: mean height is centre + r/2
  SphereSampler s(c, 3, 0);
  double mean_z = 0.0, mean_x = 0.0;
  constexpr int kN = 20000;
  for (int i = 0; i < kN; ++i) {
    const Pose p = s.next();
    mean_z += p.position.z() / kN;
    mean_x += p.position.x() / kN;
  }
  EXPECT_NEAR(mean_z, c.centre.z() + 0.5 * c.radius, 0.01);
  EXPECT_NEAR(mean_x, 0.0, 0.01);
}

TEST(SphereSampler, PolesHaveAWellDefinedOrientation) {
  const Eigen::Vector3d centre(0.0, 0.0, 0.0);
  const Eigen::Matrix3d top =
      normal_orientation(centre, Eigen::Vector3d(0, 0, 1)).toRotationMatrix();
  EXPECT_TRUE(top.col(2).isApprox(Eigen::Vector3d::UnitZ()));
  EXPECT_TRUE(top.col(0).isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_NEAR(top.determinant(), 1.0, 1e-12);
}

TEST(SphereSampler, RefusesImpossibleSpheres) {
  config::WaypointConfig c = sphere();
  c.min_height = 2.0;
  EXPECT_THROW(SphereSampler(c, 1, 0), std::invalid_argument);
  c = sphere();
  c.radius = 0.0;
  EXPECT_THROW(SphereSampler(c, 1, 0), std::invalid_argument);
}

}  // namespace
}  // namespace ikinqp::tools
