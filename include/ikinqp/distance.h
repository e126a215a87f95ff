// Signed distance between two primitives, with witness points and the normal.
//
// Conventions (all in the world frame): d > 0 separated, d < 0 penetrating (d = -depth);
// normal n is a unit vector from B to A (moving A along n increases d); witness points satisfy
// p_a = p_b + d n. When penetrating, p_a is the deepest point of A inside B and p_b that of B
// inside A.
//
// Methods: swept-sphere pairs (sphere, capsule) are closed forms on their core point/segment;
// half-space vs anything uses the support point along the plane normal; other convex pairs run GJK
// (witness points from the simplex) while separated and EPA (fixed buffers, no heap) when they
// overlap, with libccd's MPR as the fallback should EPA degenerate. Sphere and
// capsule against box or cylinder run GJK on the core point or segment and subtract the radius, so
// they need EPA only when the core itself touches the other shape.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

#include "ikinqp/shape.h"

namespace ikinqp {

enum class DistanceStatus : std::uint8_t {
  kOk,
  kUnsupported,  // half-space vs half-space
  kFailed,       // the iterative method did not converge (result is the last estimate)
};

const char* distance_status_name(DistanceStatus status) noexcept;

struct DistanceResult {
  double distance = 0.0;                              // [m] signed
  Eigen::Vector3d point_a = Eigen::Vector3d::Zero();  // [m] witness on A (world)
  Eigen::Vector3d point_b = Eigen::Vector3d::Zero();  // [m] witness on B (world)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit, from B to A
  DistanceStatus status = DistanceStatus::kOk;
};

// Signed distance of two shapes whose poses are already in the world frame.
DistanceStatus signed_distance(const Shape& a, const Shape& b, DistanceResult& out) noexcept;

// Same, with each shape given in the frame of its carrying body (world pose body_a, body_b [m]).
DistanceStatus signed_distance(const Shape& a, const Eigen::Isometry3d& body_a, const Shape& b,
                               const Eigen::Isometry3d& body_b, DistanceResult& out) noexcept;

// The shape with its pose composed into the world frame: body * shape.pose.
Shape world_shape(const Shape& shape, const Eigen::Isometry3d& body) noexcept;

// Radius [m] of a sphere about shape.pose.translation() that encloses the shape; +inf for a
// half-space.
double bounding_radius(const Shape& shape) noexcept;

// Support point [m] of the shape (world pose) in direction dir (need not be unit): a point of the
// shape maximising dir . x. For a half-space the result is undefined unless dir is along -normal.
Eigen::Vector3d support_point(const Shape& shape, const Eigen::Vector3d& dir) noexcept;

// Closest points of segments [p0, p1] and [q0, q1] [m]: parameters s, t in [0, 1] such that
// p0 + s (p1 - p0) and q0 + t (q1 - q0) are closest. Handles parallel and zero-length segments.
void closest_segment_segment(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                             const Eigen::Vector3d& q0, const Eigen::Vector3d& q1, double& s,
                             double& t) noexcept;

}  // namespace ikinqp
