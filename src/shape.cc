#include "ikinqp/shape.h"

namespace ikinqp {

const char* shape_type_name(ShapeType type) noexcept {
  switch (type) {
    case ShapeType::kSphere:
      return "sphere";
    case ShapeType::kCapsule:
      return "capsule";
    case ShapeType::kBox:
      return "box";
    case ShapeType::kCylinder:
      return "cylinder";
    case ShapeType::kHalfSpace:
      return "halfspace";
  }
  return "unknown";
}

Shape Shape::sphere(const Eigen::Vector3d& centre, double radius) {
  Shape s;
  s.type = ShapeType::kSphere;
  s.pose.translation() = centre;
  s.radius = radius;
  return s;
}

Shape Shape::capsule(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double radius) {
  Shape s;
  s.type = ShapeType::kCapsule;
  s.radius = radius;
  const Eigen::Vector3d axis = p1 - p0;
  s.half_length = 0.5 * axis.norm();
  s.pose.translation() = 0.5 * (p0 + p1);
  if (s.half_length > 0.0) {
    s.pose.linear() =
        Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis).toRotationMatrix();
  }
  return s;
}

Shape Shape::box(const Eigen::Isometry3d& pose, const Eigen::Vector3d& half_extents) {
  Shape s;
  s.type = ShapeType::kBox;
  s.pose = pose;
  s.half_extents = half_extents;
  return s;
}

Shape Shape::cylinder(const Eigen::Isometry3d& pose, double radius, double half_length) {
  Shape s;
  s.type = ShapeType::kCylinder;
  s.pose = pose;
  s.radius = radius;
  s.half_length = half_length;
  return s;
}

Shape Shape::half_space(const Eigen::Vector3d& normal, double offset) {
  Shape s;
  s.type = ShapeType::kHalfSpace;
  const Eigen::Vector3d n = normal.normalized();
  s.pose.linear() =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), n).toRotationMatrix();
  s.pose.translation() = n * (offset / normal.norm());
  return s;
}

}  // namespace ikinqp
