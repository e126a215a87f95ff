// Collision world: primitives on arm links and on the world, runtime obstacles (single ones in
// preallocated slots, and obstacle sets: whole perception frames replaced at once), a broad phase
// and the distance gradient over the global joint vector (arms concatenated in order).
//
// The pairs of an update are the ones the broad phase found possibly within the influence
// distance: link-link and link-world pairs from a list fixed at set-up (bounding spheres), and
// links against runtime obstacles through a hash grid of the links rebuilt every update, so a far
// obstacle costs one cell look-up; a set with more primitives than the links have cells is
// looked up from the links instead, in a grid of its own built when it is set, so its far
// primitives cost nothing at all. A pair of the fixed list is not even bounded while its bodies
// have not moved, since it was last found apart, by enough to come within the influence distance
// (each body sums how far any of its points can have moved), so a far link costs a subtraction.
// Their number varies per update within pair_capacity; when more are near, the ones with the
// smallest distance bounds are kept and the update is flagged (pairs_dropped). Each pair carries
// its index and distance in the previous update, so a controller can carry its QP rows over and see
// what changed.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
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
  std::vector<Shape> environment;  // fixed in the world, poses in the world frame [m]
  int obstacle_capacity = 0;       // runtime obstacle slots (one shape each)
  int obstacle_sets = 0;           // obstacle sets (perception frames)
  int obstacle_set_capacity = 0;   // primitives per set
  // Pairs evaluated per update, at most; 0: every pair that can exist (the paper's mode).
  int pair_capacity = 256;
  double influence_distance = 0.1;  // [m] d_infl: pairs farther apart are not evaluated
  bool broad_phase = true;          // false: every existing pair goes to the narrow phase
  double grid_cell = 0.3;           // hash-grid cell [m]
  // Runtime obstacles up to this bounding radius go through the grid [m]; larger ones are checked
  // against every link (perception primitives are small: a larger bound widens every link's
  // region of cells).
  double grid_obstacle_radius = 0.1;
};

enum class BodyKind : std::uint8_t { kArmLink, kWorld, kObstacle, kObstacleSet };

// What carries a collision object. Arm links: arm, link. World: index = environment shape.
// Obstacle: index = slot; arm and link are the carrying link while attached, else -1.
// Obstacle set: index = set, element = primitive in it.
struct BodyRef {
  BodyKind kind = BodyKind::kWorld;
  int arm = -1;
  int link = -1;
  int index = -1;
  int element = -1;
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
  kBadSet,       // set index out of range, or more primitives than a set holds
};

const char* obstacle_status_name(ObstacleStatus status) noexcept;

enum class GradientMode : std::uint8_t {
  kAnalytic,          // n^T (Jp_A(p_a) - Jp_B(p_b)): one distance query (done by update)
  kFiniteDifference,  // symmetric differences over every joint of the arms involved
};

// Per pair of the last update().
struct PairState {
  BodyRef body_a, body_b;          // current carriers (attachments change obstacle entries)
  bool active = true;              // the pair exists now (always, for a pair of the list)
  bool within_influence = false;   // d < d_infl
  double distance = 0.0;           // [m] signed; +inf when the query was unsupported
  int previous = -1;               // index of the same pair in the previous update, -1: absent
  double previous_distance = 0.0;  // [m] its distance then; +inf when absent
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

  // The pairs of the last update (at most pair_capacity()).
  int num_pairs() const noexcept { return num_state_; }
  const PairState& pair(int k) const { return state_[static_cast<std::size_t>(k)]; }
  int pair_capacity() const noexcept { return static_cast<int>(state_.size()); }
  int pairs_checked() const noexcept { return num_state_; }  // narrow-phase queries, last update
  // Pairs the broad phase found but pair_capacity left out, last update (their distance bounds
  // are at least those of every pair kept).
  int pairs_dropped() const noexcept { return dropped_; }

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

  // Obstacle sets: set `set` to `shapes` (world frame [m]; count 0 empties it) moving with
  // velocity [m/s], replacing what it held, all at once; nothing changes on an error.
  ObstacleStatus set_obstacle_set(int set, std::span<const Shape> shapes,
                                  const Eigen::Vector3d& velocity) noexcept;
  int num_obstacle_sets() const noexcept { return static_cast<int>(sets_.size()); }
  int obstacle_set_capacity() const noexcept { return set_capacity_; }
  int obstacle_set_size(int set) const noexcept;
  // A primitive of a set as it is now (moved by the set's velocity since it was set).
  Shape obstacle_set_shape(int set, int element) const noexcept;

  // data[i] is arm i after forward_kinematics. Runs the broad and narrow phases.
  void update(std::span<const ArmData> data) noexcept;
  // The same for a configuration that is only asked about (a goal check): the pairs are this
  // probe's, but the next update() links its pairs to the last update()'s, not to the probe's.
  void probe(std::span<const ArmData> data) noexcept;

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
  };
  struct Object {
    BodyRef body;
    Shape local;  // in the body frame (free obstacles: in the obstacle frame)
    Shape world;
    double radius = 0.0;  // bounding sphere about world.pose.translation()
    // How far any point of it can have moved, summed over the updates [m], and its world pose at
    // the last update (probes leave both alone).
    double travel = 0.0;
    Eigen::Isometry3d travel_pose = Eigen::Isometry3d::Identity();
  };
  struct Slot {
    bool used = false;
    int generation = 0;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // world, or link-relative
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  };
  struct Pair {        // of the fixed list
    int a = 0, b = 0;  // objects_ indices, a < b
    // A lower bound of the distance [m] when the bodies had travelled travel_a, travel_b.
    double lower = -std::numeric_limits<double>::infinity();
    double travel_a = 0.0, travel_b = 0.0;
  };
  struct Candidate {
    double lower = 0.0;  // lower bound of the distance [m]
    int a = 0, b = 0;
    int fixed = -1;  // index into fixed_pairs_, -1: a runtime pair
  };
  // What the broad phase tests a runtime obstacle against: a link's core segment p0 + t axis
  // (t in [0, 1]) swept by radius, in the world.
  struct Mover {
    int object = 0;
    Eigen::Vector3d p0 = Eigen::Vector3d::Zero();
    Eigen::Vector3d axis = Eigen::Vector3d::Zero();
    double radius = 0.0;
  };
  struct ObstacleSet {
    int count = 0;
    int large = 0;  // primitives above grid_obstacle_radius (or far out): not in its grid
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // [m/s]
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();    // moved since set [m]
  };

  int slot_object(int slot) const noexcept { return first_slot_object_ + slot; }
  int slot_of(int id) const noexcept;
  int set_object(int set, int element) const noexcept {
    return static_cast<int>(objects_.size()) + set * set_capacity_ + element;
  }
  // Arm and link depth moving the object; arm -1 when nothing moves it by a joint.
  void mover(int object, int& arm, int& link, int& depth) const noexcept;
  bool pair_exists(int a, int b) const noexcept;  // skip rules of obstacle pairs
  void place_object(Object& o, const Eigen::Isometry3d& body) const noexcept;
  Shape shape_of(int object) const noexcept;  // world shape of any object id
  // The same without a copy for objects_ (scratch holds a set primitive's).
  const Shape& shape_ref(int object, Shape& scratch) const noexcept;
  double radius_of(int object) const noexcept;  // bounding radius
  BodyRef body_of(int object) const noexcept;
  Shape shape_at(int object, int arm, const ArmData& data) const noexcept;
  // Places the objects on the links and runs the broad and narrow phases; `coherent` (update, not
  // probe) sums each object's travel and keeps the fixed pairs' bounds for the next update.
  void collect(std::span<const ArmData> data, bool coherent) noexcept;
  void add_travel() noexcept;
  // Broad phase: the candidates of this update.
  void collect_fixed_pairs(bool coherent) noexcept;
  void collect_attached_pairs() noexcept;
  void collect_obstacle_pairs() noexcept;
  void build_grid() noexcept;
  // Cells [lo, hi] a mover's segment box, widened by its radius and grid_margin_, touches, in a
  // frame shifted by `shift` [m]; returns their number.
  std::int64_t cell_box(const Mover& mv, const Eigen::Vector3d& shift, std::int64_t lo[3],
                        std::int64_t hi[3]) const noexcept;
  std::uint64_t cell_of(const Eigen::Vector3d& p) const noexcept;  // the grid cell holding p [m]
  int* set_heads(int set) noexcept;  // the chain heads of a set's grid
  void index_set(int set) noexcept;  // its grid, at set time
  void query_set(int set) noexcept;  // its primitives near the movers
  void query_grid(int object, const Eigen::Vector3d& centre, double radius) noexcept;
  void test_movers(int object, const Eigen::Vector3d& centre, double radius) noexcept;
  // Keeps the pair_capacity smallest bounds.
  void offer(int a, int b, double lower, int fixed = -1) noexcept;
  double lower_bound(int a, int b) const noexcept;  // bounding spheres (half-spaces exact)
  static double lower_bound(const Shape& a, double ra, const Shape& b, double rb) noexcept;
  void evaluate(const Candidate& c, PairState& st) noexcept;
  void link_previous() noexcept;  // PairState::previous from last update's keys

  std::vector<Arm> arms_;
  std::vector<Object> objects_;
  std::vector<Slot> slots_;
  std::vector<Pair> fixed_pairs_;  // link-link and link-world pairs that can exist
  std::vector<int> link_objects_;  // arm-link objects moved by a joint (depth > 0)
  std::vector<Mover> movers_;      // their segments this update
  std::vector<ObstacleSet> sets_;
  std::vector<Shape> set_shapes_;            // sets_ x set_capacity_, as given
  std::vector<Eigen::Vector4d> set_bounds_;  // centre [m] and bounding radius, as given
  // Per set, a hash grid of its primitives' centres as given (cell_ wide): set_buckets_ chain
  // heads each, then per primitive its chain link and cell key; the large ones listed apart.
  int set_buckets_ = 0;
  std::vector<int> set_head_;
  std::vector<int> set_next_;
  std::vector<std::uint64_t> set_cell_key_;
  std::vector<int> set_large_;
  std::vector<Candidate> candidates_;  // capacity pair_capacity
  int num_candidates_ = 0;
  bool heap_ = false;  // candidates_ is a max-heap of bounds (the list overflowed)
  std::vector<PairState> state_;
  int num_state_ = 0;
  // Keys (a, b) of the previous update's pairs, open addressing; stamps mark live entries.
  std::vector<std::uint64_t> key_;
  std::vector<int> key_index_;
  std::vector<double> key_distance_;
  std::vector<std::uint32_t> key_stamp_;
  std::uint32_t key_epoch_ = 0;
  // Hash grid of the movers: chains per bucket, stamps mark buckets used this update.
  std::vector<int> grid_head_;
  std::vector<std::uint32_t> grid_stamp_;
  std::vector<int> grid_next_;
  std::vector<int> grid_mover_;
  std::vector<std::uint64_t> grid_cell_key_;
  int grid_entries_ = 0;
  std::uint32_t grid_epoch_ = 0;
  double cell_ = 0.4;
  double inv_cell_ = 2.5;            // 1 / cell_: a cell index is a product, not a division [1/m]
  double grid_margin_ = 0.0;         // d_infl + the largest radius of an obstacle in the grid
  double grid_radius_ = 0.1;         // that radius [m]
  std::int64_t travel_updates_ = 0;  // updates since the travel sums started from zero
  int set_capacity_ = 0;
  int first_slot_object_ = 0;
  int dof_ = 0;
  int dropped_ = 0;
  double d_infl_ = 0.1;
  bool broad_phase_ = true;
};

}  // namespace ikinqp
