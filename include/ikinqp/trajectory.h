// Task-space waypoint trajectories of one end effector: a fixed-capacity queue of waypoints,
// each a segment from the pose held when it starts to its goal, with zero terminal velocity.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>

namespace ikinqp {

// Time-scaling s(tau), tau = t / T in [0, 1]:
//   versine (the paper):  s = (1 - cos(pi tau)) / 2; zero velocity, non-zero acceleration at both
//                         ends (a jerk spike at every switch)
//   quintic:              s = 10 tau^3 - 15 tau^4 + 6 tau^5; zero velocity and acceleration at both
//   ends
enum class Profile : std::uint8_t { kVersine, kQuintic };

const char* to_string(Profile profile) noexcept;

struct Waypoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();               // world [m]
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // world, unit
  double duration = 1.0;                                            // [s], > 0
  bool replace = false;  // true: drop the queue and start from the current pose now
  std::int64_t id = 0;   // the sender's number, for reporting
};

enum class WaypointError : std::uint8_t {
  kNone,
  kNonFinite,          // NaN or inf in position, orientation or duration
  kNonUnitQuaternion,  // | |q| - 1 | > 1e-3
  kBadDuration,        // duration <= 0 or above kMaxDuration
  kQueueFull,
  kUnknownArm,  // used by the controller
};

const char* to_string(WaypointError error) noexcept;

// Checks a waypoint without changing anything.
WaypointError validate(const Waypoint& waypoint) noexcept;

// Desired end-effector motion at one instant (world frame).
struct PoseSample {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // [m]
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d linear_velocity = Eigen::Vector3d::Zero();   // [m/s]
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  // [rad/s]
};

class PoseTrajectory {
 public:
  static constexpr int kCapacity = 64;         // queued waypoints, including the active one
  static constexpr double kMaxDuration = 1e6;  // [s]

  // The motion of a segment of duration T ends min(settle, T / 10) [s] before T, and the goal pose
  // is held from then on: the arm, which lags its desired pose, gets that long to settle onto it.
  explicit PoseTrajectory(Profile profile = Profile::kQuintic, double settle = 0.0) noexcept
      : profile_(profile), settle_(settle) {}

  // Holds `pose` with zero velocity and forgets every waypoint.
  void reset(const Eigen::Isometry3d& pose) noexcept;

  // Holds `pose` with zero velocity, keeping the queue: the active segment starts again from the
  // pose it is given at the next step, with its whole duration.
  void restart(const Eigen::Isometry3d& pose) noexcept;

  // Queues (or, with replace, starts at once) a waypoint. Nothing changes on error.
  WaypointError push(const Waypoint& waypoint) noexcept;

  // Advances by dt [s] and writes the desired motion. `current` is the pose a segment starts from
  // when it becomes active (the arm's reference pose: where the arm really is, even if it could
  // not reach the previous goal).
  void step(double dt, const Eigen::Isometry3d& current, PoseSample& out) noexcept;

  int queued() const noexcept { return count_; }  // waypoints held, including the active one
  bool active() const noexcept { return segment_started_; }
  Profile profile() const noexcept { return profile_; }
  const PoseSample& last() const noexcept { return last_; }

  // The active segment (while active()): its waypoint and the time into it [s].
  const Waypoint& current() const noexcept { return queue_[static_cast<std::size_t>(head_)]; }
  double segment_time() const noexcept { return t_; }
  // The active segment's path at s in [0, 1]: 0 its start pose, 1 its waypoint's.
  Eigen::Isometry3d path_pose(double s) const noexcept;
  // Segments started so far: a change tells a caller a new waypoint became active.
  std::int64_t segments_started() const noexcept { return segments_started_; }
  // The last step() ended a segment at its goal time; its waypoint (until the next step).
  bool ended() const noexcept { return ended_; }
  const Waypoint& ended_waypoint() const noexcept { return ended_waypoint_; }

 private:
  void start_segment(const Eigen::Isometry3d& from) noexcept;
  void pop() noexcept;

  std::array<Waypoint, kCapacity> queue_{};  // ring buffer
  Waypoint ended_waypoint_;
  Eigen::Vector3d p0_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d r0_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d dp_ = Eigen::Vector3d::Zero();  // goal - start [m]
  Eigen::Vector3d dw_ = Eigen::Vector3d::Zero();  // log(R0' R1), in the start frame [rad]
  PoseSample last_;
  double t_ = 0.0;  // time into the active segment [s]
  std::int64_t segments_started_ = 0;
  int head_ = 0;
  int count_ = 0;
  Profile profile_;
  double settle_ = 0.0;  // [s]
  bool segment_started_ = false;
  bool ended_ = false;
};

// The paper's waypoints: on a sphere (centre [m], radius [m]) in `direction` (need not be unit),
// the end effector's z axis along the outward normal; its x axis is the direction's component
// orthogonal to z of world -z (world x at the poles), so the orientation is a function of the
// point.
Waypoint sphere_waypoint(const Eigen::Vector3d& centre, double radius,
                         const Eigen::Vector3d& direction, double duration) noexcept;

// s(tau) and ds/dtau of a profile, tau clamped to [0, 1].
void time_scaling(Profile profile, double tau, double& s, double& ds) noexcept;

// A cruise between two ramps: ds/dtau rises along a smoothstep over the first `ramp` of tau
// (in (0, 0.5]), holds at its peak 1 / (1 - ramp), and falls over the last `ramp`; s(0) = 0,
// s(1) = 1, the acceleration continuous. Per unit move and duration its peaks are the speed
// 1 / (1 - ramp), the acceleration 1.5 / (ramp (1 - ramp)) and the jerk 6 / (ramp^2 (1 - ramp)).
// A short ramp nears the time-optimal move of a speed limit (the quintic peaks at 1.875).
void cruise_scaling(double ramp, double tau, double& s, double& ds) noexcept;

}  // namespace ikinqp
