// Collision world: primitives on arm links and on the world, runtime obstacles in preallocated
// slots, a fixed list of candidate pairs with a bounding-sphere broad phase, and the distance
// gradient over the global joint vector (arms concatenated in order).
//
// The candidate list is fixed at set-up, obstacle slots included: pair k is always the same pair
// of objects, so a controller can keep one QP row per pair. A pair is `active` when it currently
// exists (its obstacle slots are occupied and it is not skipped); only active pairs within the
// influence distance are evaluated and reported `within_influence`.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "ikinqp/distance.h"
#include "ikinqp/kinematics.h"
#include "ikinqp/shape.h"

namespace ikinqp {

struct ArmCollisionSpec {
  ArmModel model;
  // (link name, shape in that link's frame) [m].
  std::vector<std::pair<std::string, Shape>> shapes;
  // Link pairs never checked against each other (beyond parent-child, always skipped).
  std::vector<std::pair<std::string, std::string>> excluded;
};

struct CollisionWorldConfig {
  std::vector<ArmCollisionSpec> arms;
  std::vector<Shape> environment;   // fixed in the world, poses in the world frame [m]
  int obstacle_capacity = 0;        // runtime obstacle slots (one shape each)
  double influence_distance = 0.1;  // [m] d_infl: pairs farther apart are not evaluated
  bool broad_phase = true;          // false: every active pair goes to the narrow phase
};

enum class BodyKind : std::uint8_t { kArmLink, kWorld, kObstacle };

// What carries a collision object. Arm links: arm, link. World: index = environment shape.
// Obstacle: index = slot; arm and link are the carrying link while attached, else -1.
struct BodyRef {
  BodyKind kind = BodyKind::kWorld;
  int arm = -1;
  int link = -1;
  int index = -1;
};

enum class ObstacleStatus : std::uint8_t {
  kOk,
  kUnknownId,    // no obstacle with this id (never added, removed, or stale)
  kFull,         // every slot is taken
  kBadArm,       // arm index out of range
  kBadLink,      // link index out of range for that arm
  kNotAttached,  // detach of an obstacle that is free
  kAttached,     // move of an obstacle that is attached (it follows its link)
  kBadShape,     // non-finite pose or negative size
};

const char* obstacle_status_name(ObstacleStatus status) noexcept;

enum class GradientMode : std::uint8_t {
  kAnalytic,          // n^T (Jp_A(p_a) - Jp_B(p_b)): one distance query (done by update)
  kFiniteDifference,  // symmetric differences over every joint of the arms involved
};

// Per candidate pair, after update().
struct PairState {
  BodyRef body_a, body_b;         // current carriers (attachments change obstacle entries)
  bool active = false;            // the pair exists now
  bool within_influence = false;  // evaluated and d < d_infl
  double distance = 0.0;          // [m] signed; +inf when not evaluated
  Eigen::Vector3d point_a = Eigen::Vector3d::Zero();     // [m] witness on A (world)
  Eigen::Vector3d point_b = Eigen::Vector3d::Zero();     // [m] witness on B (world)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();     // unit, from B to A
  Eigen::Vector3d velocity_a = Eigen::Vector3d::Zero();  // [m/s] of A if a free obstacle
  Eigen::Vector3d velocity_b = Eigen::Vector3d::Zero();  // [m/s] of B if a free obstacle
};

using GradientRow = Eigen::Ref<Eigen::RowVectorXd, 0, Eigen::InnerStride<>>;

class CollisionWorld {
 public:
  // Throws std::invalid_argument on unknown link names (says which arm and link), a negative
  // capacity or influence distance, or an invalid shape.
  explicit CollisionWorld(CollisionWorldConfig config);

  int num_arms() const noexcept { return static_cast<int>(arms_.size()); }
  const ArmModel& arm(int i) const { return arms_[static_cast<std::size_t>(i)].model; }
  int dof() const noexcept { return dof_; }  // size of the global joint vector
  int dof_offset(int arm) const { return arms_[static_cast<std::size_t>(arm)].offset; }
  double influence_distance() const noexcept { return d_infl_; }

  // Fixed for the lifetime of the world: the QP can size its collision rows with it.
  int num_pairs() const noexcept { return static_cast<int>(pairs_.size()); }
  const PairState& pair(int k) const { return state_[static_cast<std::size_t>(k)]; }
  int pairs_checked() const noexcept { return checked_; }  // narrow-phase queries, last update

  // Obstacles: pose of the obstacle body in the world [m], shape.pose relative to it; linear
  // velocity [m/s]. id is set on kOk.
  ObstacleStatus add_obstacle(const Shape& shape, const Eigen::Isometry3d& pose,
                              const Eigen::Vector3d& velocity, int& id) noexcept;
  ObstacleStatus move_obstacle(int id, const Eigen::Isometry3d& pose,
                               const Eigen::Vector3d& velocity) noexcept;
  ObstacleStatus remove_obstacle(int id) noexcept;
  // Moves every free obstacle by its velocity for dt [s], as the sim moves its mocap bodies, so
  // the world stays in step between MOVE updates.
  void advance_obstacles(double dt) noexcept;
  // Attaches at the current relative pose (link pose from the last update); the obstacle then
  // moves with the link, and its pairs with that link and the links next to it are skipped.
  ObstacleStatus attach_obstacle(int id, int arm, int link) noexcept;
  // Leaves the obstacle fixed in the world where it is (velocity zero).
  ObstacleStatus detach_obstacle(int id) noexcept;
  int num_obstacles() const noexcept;

  // data[i] is arm i after forward_kinematics. Runs the broad and narrow phases.
  void update(std::span<const ArmData> data) noexcept;

  // Fills row (size dof(), may be a row of a column-major matrix) with the gradient of pair k's
  // distance over the global joint vector [m/rad or m/m]; zero if the pair is not within the
  // influence distance. Finite differences perturb each joint by delta_q [rad or m].
  void gradient(int k, std::span<const ArmData> data, GradientRow row,
                GradientMode mode = GradientMode::kAnalytic, double delta_q = 1e-6) noexcept;

 private:
  struct Arm {
    ArmModel model;
    int offset = 0;
    std::vector<Eigen::Isometry3d> last_pose;  // link poses of the last update
    ArmData scratch;                           // finite differences
    Eigen::VectorXd q_scratch;
    Eigen::Matrix3Xd jac;  // point Jacobian scratch
  };
  struct Object {
    BodyRef body;
    Shape local;  // in the body frame (free obstacles: in the obstacle frame)
    Shape world;
    double radius = 0.0;  // bounding sphere about world.pose.translation()
  };
  struct Slot {
    bool used = false;
    int generation = 0;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // world, or link-relative
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  };
  struct Pair {
    int a = 0, b = 0;      // object indices, a < b
    bool dynamic = false;  // involves an obstacle slot: activity changes at run time
    bool active = false;
  };

  int slot_object(int slot) const noexcept { return first_slot_object_ + slot; }
  int slot_of(int id) const noexcept;
  // Arm and link depth moving the object; arm -1 when nothing moves it by a joint.
  void mover(int object, int& arm, int& link, int& depth) const noexcept;
  void refresh_activity() noexcept;
  void place_object(Object& o, const Eigen::Isometry3d& body) const noexcept;
  Shape shape_at(int object, int arm, const ArmData& data) const noexcept;
  void evaluate(int k) noexcept;

  std::vector<Arm> arms_;
  std::vector<Object> objects_;
  std::vector<Slot> slots_;
  std::vector<Pair> pairs_;
  std::vector<PairState> state_;
  int first_slot_object_ = 0;
  int dof_ = 0;
  int checked_ = 0;
  double d_infl_ = 0.1;
  bool broad_phase_ = true;
};

}  // namespace ikinqp
