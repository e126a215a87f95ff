#include "ikinqp/trajectory.h"

#include <cmath>
#include <numbers>

#include "ikinqp/so3.h"

namespace ikinqp {

const char* to_string(Profile profile) noexcept {
  return profile == Profile::kVersine ? "versine" : "quintic";
}

const char* to_string(WaypointError error) noexcept {
  switch (error) {
    case WaypointError::kNone:
      return "ok";
    case WaypointError::kNonFinite:
      return "non-finite number";
    case WaypointError::kNonUnitQuaternion:
      return "non-unit quaternion";
    case WaypointError::kBadDuration:
      return "duration not in (0, 1e6] s";
    case WaypointError::kQueueFull:
      return "waypoint queue full";
    case WaypointError::kUnknownArm:
      return "unknown arm";
  }
  return "unknown error";
}

WaypointError validate(const Waypoint& w) noexcept {
  if (!w.position.allFinite() || !w.orientation.coeffs().allFinite() ||
      !std::isfinite(w.duration)) {
    return WaypointError::kNonFinite;
  }
  if (std::abs(w.orientation.norm() - 1.0) > 1e-3) return WaypointError::kNonUnitQuaternion;
  if (!(w.duration > 0.0) || w.duration > PoseTrajectory::kMaxDuration) {
    return WaypointError::kBadDuration;
  }
  return WaypointError::kNone;
}

void time_scaling(Profile profile, double tau, double& s, double& ds) noexcept {
  tau = std::fmin(1.0, std::fmax(0.0, tau));
  if (profile == Profile::kVersine) {
    s = 0.5 * (1.0 - std::cos(std::numbers::pi * tau));
    ds = 0.5 * std::numbers::pi * std::sin(std::numbers::pi * tau);
  } else {
    const double t2 = tau * tau;
    s = t2 * tau * (10.0 - 15.0 * tau + 6.0 * t2);
    ds = 30.0 * t2 * (1.0 - 2.0 * tau + t2);
  }
}

void cruise_scaling(double ramp, double tau, double& s, double& ds) noexcept {
  tau = std::fmin(1.0, std::fmax(0.0, tau));
  const double peak = 1.0 / (1.0 - ramp);
  const bool falling = tau > 0.5;
  const double t = falling ? 1.0 - tau : tau;  // the fall mirrors the rise
  if (t < ramp) {
    const double x = t / ramp;
    ds = peak * x * x * (3.0 - 2.0 * x);
    s = peak * ramp * x * x * x * (1.0 - 0.5 * x);
  } else {
    ds = peak;
    s = peak * (t - 0.5 * ramp);
  }
  if (falling) s = 1.0 - s;
}

Waypoint sphere_waypoint(const Eigen::Vector3d& centre, double radius,
                         const Eigen::Vector3d& direction, double duration) noexcept {
  const Eigen::Vector3d z = direction.normalized();
  Eigen::Vector3d x = -Eigen::Vector3d::UnitZ() - z * (-z.z());
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX() - z * z.x();
  x.normalize();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  Waypoint w;
  w.position = centre + radius * z;
  w.orientation = Eigen::Quaterniond(r);
  w.duration = duration;
  return w;
}

void PoseTrajectory::reset(const Eigen::Isometry3d& pose) noexcept {
  head_ = 0;
  count_ = 0;
  segment_started_ = false;
  t_ = 0.0;
  last_ = PoseSample{};
  last_.position = pose.translation();
  last_.rotation = pose.linear();
}

void PoseTrajectory::restart(const Eigen::Isometry3d& pose) noexcept {
  segment_started_ = false;
  t_ = 0.0;
  last_ = PoseSample{};
  last_.position = pose.translation();
  last_.rotation = pose.linear();
}

WaypointError PoseTrajectory::push(const Waypoint& waypoint) noexcept {
  const WaypointError error = validate(waypoint);
  if (error != WaypointError::kNone) return error;
  if (waypoint.replace) {
    head_ = 0;
    count_ = 0;
    segment_started_ = false;  // the new segment starts from the current pose at the next step
  } else if (count_ == kCapacity) {
    return WaypointError::kQueueFull;
  }
  Waypoint& slot = queue_[static_cast<std::size_t>((head_ + count_) % kCapacity)];
  slot = waypoint;
  slot.orientation.normalize();
  ++count_;
  return WaypointError::kNone;
}

void PoseTrajectory::pop() noexcept {
  head_ = (head_ + 1) % kCapacity;
  --count_;
  segment_started_ = false;
}

void PoseTrajectory::start_segment(const Eigen::Isometry3d& from) noexcept {
  const Waypoint& w = queue_[static_cast<std::size_t>(head_)];
  p0_ = from.translation();
  r0_ = from.linear();
  dp_ = w.position - p0_;
  dw_ = so3_log(r0_.transpose() * w.orientation.toRotationMatrix());
  t_ = 0.0;
  segment_started_ = true;
  ++segments_started_;
}

Eigen::Isometry3d PoseTrajectory::path_pose(double s) const noexcept {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = p0_ + s * dp_;
  pose.linear() = r0_ * so3_exp(s * dw_);
  return pose;
}

void PoseTrajectory::step(double dt, const Eigen::Isometry3d& current, PoseSample& out) noexcept {
  ended_ = false;
  if (count_ > 0 && !segment_started_) start_segment(current);
  if (!segment_started_) {  // nothing to do: hold the last desired pose
    last_.linear_velocity.setZero();
    last_.angular_velocity.setZero();
    out = last_;
    return;
  }
  const double duration = queue_[static_cast<std::size_t>(head_)].duration;
  t_ += dt;
  // Snap to the goal within half a step: summing dt drifts, and a segment must end on a cycle.
  const bool done = t_ > duration - 0.5 * dt;
  if (done) t_ = duration;
  double s = 0.0;
  double ds = 0.0;
  const double motion = duration - std::fmin(settle_, 0.1 * duration);  // then the goal holds
  time_scaling(profile_, t_ / motion, s, ds);
  const Eigen::Isometry3d pose = path_pose(s);
  last_.position = pose.translation();
  last_.rotation = pose.linear();
  last_.linear_velocity = (ds / motion) * dp_;
  // The rotation turns about the fixed axis dw_ of the start frame: world rate R0 dw s'.
  last_.angular_velocity = r0_ * dw_ * (ds / motion);
  if (done) {  // goal reached: zero terminal velocity, next waypoint at the next step
    last_.linear_velocity.setZero();
    last_.angular_velocity.setZero();
    ended_waypoint_ = queue_[static_cast<std::size_t>(head_)];
    ended_ = true;
    pop();
  }
  out = last_;
}

}  // namespace ikinqp
