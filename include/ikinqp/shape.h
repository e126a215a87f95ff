// Collision primitives: plain data, placed in the frame of the body that carries them.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>

namespace ikinqp {

enum class ShapeType : std::uint8_t {
  kSphere,     // centre at pose.translation()
  kCapsule,    // segment along local z from -half_length to +half_length, swept by radius
  kBox,        // centred at pose, half_extents along local x, y, z
  kCylinder,   // axis along local z, from -half_length to +half_length
  kHalfSpace,  // the solid side is local z <= 0: the plane's outward normal is local +z
};

const char* shape_type_name(ShapeType type) noexcept;

struct Shape {
  ShapeType type = ShapeType::kSphere;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // in the carrying body's frame
  double radius = 0.0;                                     // [m] sphere, capsule, cylinder
  double half_length = 0.0;                                // [m] capsule, cylinder
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();  // [m] box

  static Shape sphere(const Eigen::Vector3d& centre, double radius);
  // Capsule around the segment from p0 to p1 [m]; p0 == p1 gives a sphere-like capsule.
  static Shape capsule(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double radius);
  static Shape box(const Eigen::Isometry3d& pose, const Eigen::Vector3d& half_extents);
  static Shape cylinder(const Eigen::Isometry3d& pose, double radius, double half_length);
  // Solid side {x : normal . x <= offset}; normal need not be unit on input.
  static Shape half_space(const Eigen::Vector3d& normal, double offset);
};

}  // namespace ikinqp
