#include "ikinqp/collision.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ikinqp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A fixed pair is skipped only this far beyond d_infl [m]: the distance it was found at carries
// the narrow phase's tolerance, and the travel sums their rounding.
constexpr double kCoherenceMargin = 1e-6;
// The travel sums start again from zero (every fixed pair bounded afresh) after this many updates
// or this far [m], so their rounding stays far below kCoherenceMargin: at most 2^20 additions of
// half an ulp of 1e3 m, 6e-8 m.
constexpr std::int64_t kTravelUpdates = std::int64_t{1} << 20;
constexpr double kTravelLength = 1e3;

// An upper bound of how far any point of a shape moves from its world pose `from` to `to` [m]:
// a capsule's by its segment's ends (the same ball sweeps both), a sphere's by its centre, any
// other by its centre plus its turn over its bounding radius (|(R1 - R0) x| <= |R1 - R0|_F |x|).
double travel_bound(const Shape& s, double radius, const Eigen::Isometry3d& from,
                    const Eigen::Isometry3d& to) noexcept {
  const Eigen::Vector3d dc = to.translation() - from.translation();
  if (s.type == ShapeType::kSphere) return dc.norm();
  if (s.type == ShapeType::kCapsule) {
    const Eigen::Vector3d dz = s.half_length * (to.linear().col(2) - from.linear().col(2));
    return std::sqrt(std::fmax((dc + dz).squaredNorm(), (dc - dz).squaredNorm()));
  }
  const double turn = (to.linear() - from.linear()).norm();
  return dc.norm() + (turn > 0.0 ? turn * radius : 0.0);  // a half-space's radius is infinite
}

bool valid_shape(const Shape& s) {
  return s.pose.matrix().allFinite() && s.radius >= 0.0 && s.half_length >= 0.0 &&
         (s.half_extents.array() >= 0.0).all();
}

}  // namespace

const char* obstacle_status_name(ObstacleStatus status) noexcept {
  switch (status) {
    case ObstacleStatus::kOk:
      return "ok";
    case ObstacleStatus::kUnknownId:
      return "unknown id";
    case ObstacleStatus::kFull:
      return "full";
    case ObstacleStatus::kBadArm:
      return "bad arm";
    case ObstacleStatus::kBadLink:
      return "bad link";
    case ObstacleStatus::kNotAttached:
      return "not attached";
    case ObstacleStatus::kAttached:
      return "attached";
    case ObstacleStatus::kBadShape:
      return "bad shape";
    case ObstacleStatus::kBadSet:
      return "bad set";
  }
  return "unknown";
}

CollisionWorld::CollisionWorld(CollisionWorldConfig config)
    : cell_(config.grid_cell),
      inv_cell_(1.0 / config.grid_cell),
      grid_radius_(config.grid_obstacle_radius),
      set_capacity_(config.obstacle_set_capacity),
      d_infl_(config.influence_distance),
      broad_phase_(config.broad_phase) {
  if (config.obstacle_capacity < 0 || config.obstacle_sets < 0 ||
      config.obstacle_set_capacity < 0 || config.pair_capacity < 0) {
    throw std::invalid_argument("CollisionWorld: negative obstacle, set or pair capacity");
  }
  if (!(config.influence_distance >= 0.0)) {
    throw std::invalid_argument("CollisionWorld: influence distance must be >= 0 [m]");
  }
  if (!(config.grid_cell > 0.0) || !std::isfinite(config.grid_cell) ||
      !(config.grid_obstacle_radius >= 0.0) || !std::isfinite(config.grid_obstacle_radius)) {
    throw std::invalid_argument(
        "CollisionWorld: grid cell must be > 0, its obstacle radius >= 0 [m]");
  }
  // Excluded link pairs per arm, as indices.
  std::vector<std::vector<std::pair<int, int>>> excluded(config.arms.size());
  for (std::size_t i = 0; i < config.arms.size(); ++i) {
    ArmCollisionSpec& spec = config.arms[i];
    const ArmModel& m = spec.model;
    auto link = [&](const std::string& name) {
      const int l = m.link_index(name);
      if (l < 0) {
        throw std::invalid_argument("CollisionWorld: arm " + std::to_string(i) + " has no link '" +
                                    name + "'");
      }
      return l;
    };
    for (const auto& [name, shape] : spec.shapes) {
      if (!valid_shape(shape)) {
        throw std::invalid_argument("CollisionWorld: arm " + std::to_string(i) + " link '" + name +
                                    "': invalid shape");
      }
      Object o;
      o.body = {BodyKind::kArmLink, static_cast<int>(i), link(name), -1};
      o.local = shape;
      o.radius = bounding_radius(shape);
      if (m.link_depth(o.body.link) > 0) link_objects_.push_back(static_cast<int>(objects_.size()));
      objects_.push_back(o);
    }
    for (const auto& [x, y] : spec.excluded) excluded[i].emplace_back(link(x), link(y));
    Arm arm{spec.model, dof_, {}, ArmData(spec.model), Eigen::VectorXd::Zero(spec.model.dof())};
    // Link poses at q = 0 until the first update (used by attach).
    forward_kinematics(arm.model, arm.q_scratch, arm.scratch);
    arm.last_pose = arm.scratch.link_pose;
    dof_ += spec.model.dof();
    arms_.push_back(std::move(arm));
  }
  for (std::size_t e = 0; e < config.environment.size(); ++e) {
    if (!valid_shape(config.environment[e])) {
      throw std::invalid_argument("CollisionWorld: environment shape " + std::to_string(e) +
                                  " is invalid");
    }
    Object o;
    o.body = {BodyKind::kWorld, -1, -1, static_cast<int>(e)};
    o.local = config.environment[e];
    o.world = o.local;
    o.radius = bounding_radius(o.local);
    objects_.push_back(o);
  }
  first_slot_object_ = static_cast<int>(objects_.size());
  slots_.resize(static_cast<std::size_t>(config.obstacle_capacity));
  for (int s = 0; s < config.obstacle_capacity; ++s) {
    Object o;
    o.body = {BodyKind::kObstacle, -1, -1, s};
    objects_.push_back(o);
  }
  sets_.resize(static_cast<std::size_t>(config.obstacle_sets));
  const auto set_slots = static_cast<std::size_t>(config.obstacle_sets) *
                         static_cast<std::size_t>(config.obstacle_set_capacity);
  set_shapes_.resize(set_slots);
  set_bounds_.assign(set_slots, Eigen::Vector4d::Zero());

  // Link-link and link-world pairs that can exist; obstacle pairs are decided at run time.
  auto is_excluded = [&](int arm, int la, int lb) {
    for (const auto& [x, y] : excluded[static_cast<std::size_t>(arm)]) {
      if ((x == la && y == lb) || (x == lb && y == la)) return true;
    }
    return false;
  };
  for (int a = 0; a < first_slot_object_; ++a) {
    for (int b = a + 1; b < first_slot_object_; ++b) {
      const Object& oa = objects_[static_cast<std::size_t>(a)];
      const Object& ob = objects_[static_cast<std::size_t>(b)];
      if (oa.body.kind == BodyKind::kWorld) continue;  // world-world: nothing moves
      const ArmModel& ma = arms_[static_cast<std::size_t>(oa.body.arm)].model;
      const int da = ma.link_depth(oa.body.link);
      if (ob.body.kind == BodyKind::kWorld) {
        if (da == 0) continue;  // a base link against the world: both fixed
      } else if (oa.body.arm == ob.body.arm) {
        const int db = ma.link_depth(ob.body.link);
        // Same rigid body or across one joint (parent-child): they meet at the joint.
        if (std::abs(da - db) <= 1) continue;
        if (is_excluded(oa.body.arm, oa.body.link, ob.body.link)) continue;
      } else {
        const int db = arms_[static_cast<std::size_t>(ob.body.arm)].model.link_depth(ob.body.link);
        if (da == 0 && db == 0) continue;  // two bases, both fixed in the world
      }
      fixed_pairs_.push_back({a, b});
    }
  }
  movers_.resize(link_objects_.size());

  // Every pair that can exist, for the paper's mode: the fixed ones, links against every
  // obstacle, single obstacles (attached) against everything.
  const long long links = first_slot_object_ - static_cast<long long>(config.environment.size());
  const long long singles = config.obstacle_capacity;
  const long long all =
      static_cast<long long>(fixed_pairs_.size()) +
      links * (singles + static_cast<long long>(set_slots)) +
      singles * (static_cast<long long>(objects_.size()) + static_cast<long long>(set_slots));
  const long long capacity = config.pair_capacity == 0 ? all : config.pair_capacity;
  if (capacity > 1 << 22) {
    throw std::invalid_argument("CollisionWorld: " + std::to_string(capacity) +
                                " pairs: too many to preallocate (lower the obstacle capacities)");
  }
  candidates_.resize(static_cast<std::size_t>(capacity));
  state_.resize(static_cast<std::size_t>(capacity));
  std::size_t table = 16;
  while (table < 2 * static_cast<std::size_t>(capacity)) table *= 2;
  key_.assign(table, 0);
  key_index_.assign(table, -1);
  key_distance_.assign(table, kInf);
  key_stamp_.assign(table, 0);

  // The grid holds obstacles up to grid_radius_ in bounding radius; each link goes into every cell
  // its segment's box, widened by its radius, d_infl and that radius, touches.
  grid_margin_ = d_infl_ + grid_radius_;
  if (broad_phase_ && std::isfinite(d_infl_)) {
    std::size_t entries = 0;
    for (int o : link_objects_) {
      const double reach = 2.0 * (objects_[static_cast<std::size_t>(o)].radius + grid_margin_);
      const auto per_axis = static_cast<std::size_t>(std::floor(reach / cell_)) + 2;
      entries += per_axis * per_axis * per_axis;
    }
    std::size_t buckets = 64;
    while (buckets < 8 * entries) buckets *= 2;  // few far cells share a bucket with a link's
    grid_head_.assign(buckets, -1);
    grid_stamp_.assign(buckets, 0);
    grid_next_.assign(entries, -1);
    grid_mover_.assign(entries, 0);
    grid_cell_key_.assign(entries, 0);
    if (set_slots > 0) {
      set_buckets_ = 16;
      while (set_buckets_ < 2 * set_capacity_) set_buckets_ *= 2;
      set_head_.assign(
          static_cast<std::size_t>(config.obstacle_sets) * static_cast<std::size_t>(set_buckets_),
          -1);
      set_next_.assign(set_slots, -1);
      set_cell_key_.assign(set_slots, 0);
      set_large_.assign(set_slots, 0);
    }
  }
}

int CollisionWorld::slot_of(int id) const noexcept {
  const int cap = static_cast<int>(slots_.size());
  if (cap == 0 || id < 0) return -1;
  const int s = id % cap;
  const Slot& slot = slots_[static_cast<std::size_t>(s)];
  return slot.used && slot.generation == id / cap ? s : -1;
}

int CollisionWorld::num_obstacles() const noexcept {
  int n = 0;
  for (const Slot& s : slots_) n += s.used ? 1 : 0;
  return n;
}

int CollisionWorld::obstacle_set_size(int set) const noexcept {
  if (set < 0 || set >= num_obstacle_sets()) return 0;
  return sets_[static_cast<std::size_t>(set)].count;
}

Shape CollisionWorld::obstacle_set_shape(int set, int element) const noexcept {
  return shape_of(set_object(set, element));
}

void CollisionWorld::mover(int object, int& arm, int& link, int& depth) const noexcept {
  if (object >= static_cast<int>(objects_.size())) {  // a set primitive: fixed in the world
    arm = link = -1;
    depth = 0;
    return;
  }
  const BodyRef& b = objects_[static_cast<std::size_t>(object)].body;
  arm = b.arm;
  link = b.link;
  depth = arm >= 0 ? arms_[static_cast<std::size_t>(arm)].model.link_depth(link) : 0;
}

// A pair with a single obstacle exists while its slot is used, some joint moves one body, and
// the two are not on one link or across one joint of the same arm.
bool CollisionWorld::pair_exists(int a, int b) const noexcept {
  for (int o : {a, b}) {
    if (o >= static_cast<int>(objects_.size())) continue;
    const BodyRef& body = objects_[static_cast<std::size_t>(o)].body;
    if (body.kind == BodyKind::kObstacle && !slots_[static_cast<std::size_t>(body.index)].used) {
      return false;
    }
  }
  int arm_a = 0, link_a = 0, depth_a = 0, arm_b = 0, link_b = 0, depth_b = 0;
  mover(a, arm_a, link_a, depth_a);
  mover(b, arm_b, link_b, depth_b);
  if (depth_a == 0 && depth_b == 0) return false;  // zero gradient: nothing can change d
  return !(arm_a >= 0 && arm_a == arm_b && std::abs(depth_a - depth_b) <= 1);
}

void CollisionWorld::place_object(Object& o, const Eigen::Isometry3d& body) const noexcept {
  o.world = world_shape(o.local, body);
}

Shape CollisionWorld::shape_of(int object) const noexcept {
  const int first_set = static_cast<int>(objects_.size());
  if (object < first_set) return objects_[static_cast<std::size_t>(object)].world;
  const int set = (object - first_set) / set_capacity_;
  Shape s = set_shapes_[static_cast<std::size_t>(object - first_set)];
  s.pose.translation() += sets_[static_cast<std::size_t>(set)].offset;
  return s;
}

BodyRef CollisionWorld::body_of(int object) const noexcept {
  const int first_set = static_cast<int>(objects_.size());
  if (object < first_set) return objects_[static_cast<std::size_t>(object)].body;
  const int i = object - first_set;
  return {BodyKind::kObstacleSet, -1, -1, i / set_capacity_, i % set_capacity_};
}

ObstacleStatus CollisionWorld::add_obstacle(const Shape& shape, const Eigen::Isometry3d& pose,
                                            const Eigen::Vector3d& velocity, int& id) noexcept {
  if (!valid_shape(shape) || !pose.matrix().allFinite() || !velocity.allFinite()) {
    return ObstacleStatus::kBadShape;
  }
  for (std::size_t s = 0; s < slots_.size(); ++s) {
    Slot& slot = slots_[s];
    if (slot.used) continue;
    slot.used = true;
    ++slot.generation;
    slot.pose = pose;
    slot.velocity = velocity;
    Object& o = objects_[static_cast<std::size_t>(slot_object(static_cast<int>(s)))];
    o.body = {BodyKind::kObstacle, -1, -1, static_cast<int>(s)};
    o.local = shape;
    o.radius = bounding_radius(shape);
    place_object(o, pose);
    id = slot.generation * static_cast<int>(slots_.size()) + static_cast<int>(s);
    return ObstacleStatus::kOk;
  }
  return ObstacleStatus::kFull;
}

ObstacleStatus CollisionWorld::move_obstacle(int id, const Eigen::Isometry3d& pose,
                                             const Eigen::Vector3d& velocity) noexcept {
  const int s = slot_of(id);
  if (s < 0) return ObstacleStatus::kUnknownId;
  if (!pose.matrix().allFinite() || !velocity.allFinite()) return ObstacleStatus::kBadShape;
  Object& o = objects_[static_cast<std::size_t>(slot_object(s))];
  if (o.body.arm >= 0) return ObstacleStatus::kAttached;
  Slot& slot = slots_[static_cast<std::size_t>(s)];
  slot.pose = pose;
  slot.velocity = velocity;
  place_object(o, pose);
  return ObstacleStatus::kOk;
}

ObstacleStatus CollisionWorld::set_obstacle_set(int set, std::span<const Shape> shapes,
                                                const Eigen::Vector3d& velocity) noexcept {
  if (set < 0 || set >= num_obstacle_sets() ||
      shapes.size() > static_cast<std::size_t>(set_capacity_)) {
    return ObstacleStatus::kBadSet;
  }
  if (!velocity.allFinite()) return ObstacleStatus::kBadShape;
  for (const Shape& s : shapes) {
    if (!valid_shape(s)) return ObstacleStatus::kBadShape;
  }
  ObstacleSet& os = sets_[static_cast<std::size_t>(set)];
  const auto first = static_cast<std::size_t>(set) * static_cast<std::size_t>(set_capacity_);
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    set_shapes_[first + i] = shapes[i];
    set_bounds_[first + i] << shapes[i].pose.translation(), bounding_radius(shapes[i]);
  }
  os.count = static_cast<int>(shapes.size());
  os.velocity = velocity;
  os.offset.setZero();
  index_set(set);
  return ObstacleStatus::kOk;
}

void CollisionWorld::advance_obstacles(double dt) noexcept {
  for (int s = 0; s < static_cast<int>(slots_.size()); ++s) {
    Slot& slot = slots_[static_cast<std::size_t>(s)];
    Object& o = objects_[static_cast<std::size_t>(slot_object(s))];
    if (!slot.used || o.body.arm >= 0 || slot.velocity.isZero(0.0)) continue;
    slot.pose.translation() += slot.velocity * dt;
    place_object(o, slot.pose);
  }
  for (ObstacleSet& os : sets_) os.offset += os.velocity * dt;
}

ObstacleStatus CollisionWorld::remove_obstacle(int id) noexcept {
  const int s = slot_of(id);
  if (s < 0) return ObstacleStatus::kUnknownId;
  slots_[static_cast<std::size_t>(s)].used = false;
  objects_[static_cast<std::size_t>(slot_object(s))].body = {BodyKind::kObstacle, -1, -1, s};
  return ObstacleStatus::kOk;
}

ObstacleStatus CollisionWorld::attach_obstacle(int id, int arm, int link) noexcept {
  const int s = slot_of(id);
  if (s < 0) return ObstacleStatus::kUnknownId;
  if (arm < 0 || arm >= num_arms()) return ObstacleStatus::kBadArm;
  const Arm& a = arms_[static_cast<std::size_t>(arm)];
  if (link < 0 || link >= a.model.num_links()) return ObstacleStatus::kBadLink;
  Object& o = objects_[static_cast<std::size_t>(slot_object(s))];
  Slot& slot = slots_[static_cast<std::size_t>(s)];
  if (o.body.arm >= 0) {  // re-attach: back to the world first
    const Arm& old = arms_[static_cast<std::size_t>(o.body.arm)];
    slot.pose = old.last_pose[static_cast<std::size_t>(o.body.link)] * slot.pose;
  }
  slot.pose = a.last_pose[static_cast<std::size_t>(link)].inverse(Eigen::Isometry) * slot.pose;
  slot.velocity.setZero();  // it moves with the link: the Jacobian carries its velocity
  o.body.arm = arm;
  o.body.link = link;
  return ObstacleStatus::kOk;
}

ObstacleStatus CollisionWorld::detach_obstacle(int id) noexcept {
  const int s = slot_of(id);
  if (s < 0) return ObstacleStatus::kUnknownId;
  Object& o = objects_[static_cast<std::size_t>(slot_object(s))];
  if (o.body.arm < 0) return ObstacleStatus::kNotAttached;
  Slot& slot = slots_[static_cast<std::size_t>(s)];
  slot.pose =
      arms_[static_cast<std::size_t>(o.body.arm)].last_pose[static_cast<std::size_t>(o.body.link)] *
      slot.pose;
  slot.velocity.setZero();
  o.body.arm = -1;
  o.body.link = -1;
  place_object(o, slot.pose);
  return ObstacleStatus::kOk;
}

void CollisionWorld::update(std::span<const ArmData> data) noexcept {
  collect(data, true);
  link_previous();
}

void CollisionWorld::probe(std::span<const ArmData> data) noexcept {
  collect(data, false);
}

void CollisionWorld::add_travel() noexcept {
  double longest = 0.0;
  for (const int i : link_objects_) {
    Object& o = objects_[static_cast<std::size_t>(i)];
    o.travel += travel_bound(o.world, o.radius, o.travel_pose, o.world.pose);
    o.travel_pose = o.world.pose;
    longest = std::fmax(longest, o.travel);
  }
  if (++travel_updates_ < kTravelUpdates && longest < kTravelLength) return;
  travel_updates_ = 0;
  for (const int i : link_objects_) objects_[static_cast<std::size_t>(i)].travel = 0.0;
  for (Pair& p : fixed_pairs_) p.lower = -kInf;  // bounded again in this update
}

void CollisionWorld::collect(std::span<const ArmData> data, bool coherent) noexcept {
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    std::vector<Eigen::Isometry3d>& last = arms_[i].last_pose;
    const std::vector<Eigen::Isometry3d>& now = data[i].link_pose;
    for (std::size_t l = 0; l < last.size(); ++l) last[l] = now[l];
  }
  for (Object& o : objects_) {
    if (o.body.arm < 0) continue;  // world and free obstacles are placed when they change
    const Eigen::Isometry3d& link = arms_[static_cast<std::size_t>(o.body.arm)]
                                        .last_pose[static_cast<std::size_t>(o.body.link)];
    if (o.body.kind == BodyKind::kObstacle) {
      place_object(o, link * slots_[static_cast<std::size_t>(o.body.index)].pose);
    } else {
      place_object(o, link);
    }
  }
  const bool skip = coherent && broad_phase_;
  if (skip) add_travel();
  for (std::size_t m = 0; m < link_objects_.size(); ++m) {
    const Object& o = objects_[static_cast<std::size_t>(link_objects_[m])];
    Mover& mv = movers_[m];
    mv.object = link_objects_[m];
    if (o.world.type == ShapeType::kCapsule) {
      const Eigen::Vector3d half = o.world.pose.linear().col(2) * o.world.half_length;
      mv.p0 = o.world.pose.translation() - half;
      mv.axis = 2.0 * half;
      mv.radius = o.world.radius;
    } else {
      mv.p0 = o.world.pose.translation();
      mv.axis.setZero();
      mv.radius = o.radius;
    }
  }
  num_candidates_ = 0;
  heap_ = false;
  dropped_ = 0;
  collect_fixed_pairs(skip);
  collect_attached_pairs();
  collect_obstacle_pairs();
  num_state_ = num_candidates_;
  for (int k = 0; k < num_state_; ++k) {
    const Candidate& c = candidates_[static_cast<std::size_t>(k)];
    PairState& st = state_[static_cast<std::size_t>(k)];
    evaluate(c, st);
    if (skip && c.fixed >= 0 && std::isfinite(st.distance)) {
      double& lower = fixed_pairs_[static_cast<std::size_t>(c.fixed)].lower;
      lower = std::fmax(lower, st.distance);
    }
  }
}

void CollisionWorld::offer(int a, int b, double lower, int fixed) noexcept {
  const auto farther = [](const Candidate& x, const Candidate& y) { return x.lower < y.lower; };
  if (num_candidates_ < static_cast<int>(candidates_.size())) {
    candidates_[static_cast<std::size_t>(num_candidates_++)] = {lower, a, b, fixed};
    return;
  }
  ++dropped_;
  if (candidates_.empty()) return;
  if (!heap_) {
    std::make_heap(candidates_.begin(), candidates_.end(), farther);
    heap_ = true;
  }
  if (!(lower < candidates_.front().lower)) return;
  std::pop_heap(candidates_.begin(), candidates_.end(), farther);
  candidates_.back() = {lower, a, b, fixed};
  std::push_heap(candidates_.begin(), candidates_.end(), farther);
}

namespace {

// Lower bound of the distance [m] between a shape and a sphere (centre c, radius r) enclosing
// the other: exact for a half-space and a box, bounding spheres otherwise.
double sphere_bound(const Shape& s, double s_radius, const Eigen::Vector3d& c, double r) noexcept {
  const Eigen::Vector3d d = c - s.pose.translation();
  switch (s.type) {
    case ShapeType::kHalfSpace:
      return s.pose.linear().col(2).dot(d) - r;
    case ShapeType::kBox: {
      const Eigen::Vector3d local = s.pose.linear().transpose() * d;
      return (local.cwiseAbs() - s.half_extents).cwiseMax(0.0).norm() - r;
    }
    default:
      return d.norm() - s_radius - r;
  }
}

}  // namespace

const Shape& CollisionWorld::shape_ref(int object, Shape& scratch) const noexcept {
  if (object < static_cast<int>(objects_.size())) {
    return objects_[static_cast<std::size_t>(object)].world;
  }
  scratch = shape_of(object);
  return scratch;
}

double CollisionWorld::radius_of(int object) const noexcept {
  const int first_set = static_cast<int>(objects_.size());
  if (object < first_set) return objects_[static_cast<std::size_t>(object)].radius;
  return set_bounds_[static_cast<std::size_t>(object - first_set)][3];
}

double CollisionWorld::lower_bound(int ia, int ib) const noexcept {
  if (!broad_phase_) return -kInf;
  const int first_set = static_cast<int>(objects_.size());
  if (ia < first_set && ib < first_set) {
    return lower_bound(objects_[static_cast<std::size_t>(ia)].world, radius_of(ia),
                       objects_[static_cast<std::size_t>(ib)].world, radius_of(ib));
  }
  return lower_bound(shape_of(ia), radius_of(ia), shape_of(ib), radius_of(ib));
}

double CollisionWorld::lower_bound(const Shape& a, double ra, const Shape& b, double rb) noexcept {
  if (a.type == ShapeType::kHalfSpace && b.type == ShapeType::kHalfSpace) return -kInf;
  // The exact side on the shape that has one, the other by its bounding sphere.
  const bool a_exact = a.type == ShapeType::kHalfSpace || a.type == ShapeType::kBox;
  if (b.type == ShapeType::kHalfSpace || (!a_exact && b.type == ShapeType::kBox)) {
    return sphere_bound(b, rb, a.pose.translation(), ra);
  }
  return sphere_bound(a, ra, b.pose.translation(), rb);
}

// With `skip`, a pair whose bodies have not travelled, together, from its last bound to within
// d_infl is not bounded again; the others keep their new bound.
void CollisionWorld::collect_fixed_pairs(bool skip) noexcept {
  for (std::size_t i = 0; i < fixed_pairs_.size(); ++i) {
    Pair& p = fixed_pairs_[i];
    const double ta = objects_[static_cast<std::size_t>(p.a)].travel;
    const double tb = objects_[static_cast<std::size_t>(p.b)].travel;
    if (skip && p.lower - ((ta - p.travel_a) + (tb - p.travel_b)) >= d_infl_ + kCoherenceMargin) {
      continue;
    }
    const double lower = lower_bound(p.a, p.b);
    if (skip) {
      p.lower = lower;
      p.travel_a = ta;
      p.travel_b = tb;
    }
    if (lower < d_infl_) offer(p.a, p.b, lower, static_cast<int>(i));
  }
}

// Attached single obstacles move with a link: against every other object that can pair with them.
void CollisionWorld::collect_attached_pairs() noexcept {
  const int first_set = static_cast<int>(objects_.size());
  const int set_objects = static_cast<int>(set_shapes_.size());
  for (int s = 0; s < static_cast<int>(slots_.size()); ++s) {
    const int o = slot_object(s);
    if (!slots_[static_cast<std::size_t>(s)].used ||
        objects_[static_cast<std::size_t>(o)].body.arm < 0) {
      continue;
    }
    for (int other = 0; other < first_set + set_objects; ++other) {
      if (other == o) continue;
      if (other >= first_set) {
        const int set = (other - first_set) / set_capacity_;
        if ((other - first_set) % set_capacity_ >= sets_[static_cast<std::size_t>(set)].count) {
          continue;
        }
      }
      // A pair of two attached obstacles is offered once, by the lower slot.
      const BodyRef& ob = body_of(other).kind == BodyKind::kObstacle
                              ? objects_[static_cast<std::size_t>(other)].body
                              : BodyRef{};
      if (ob.kind == BodyKind::kObstacle && ob.arm >= 0 && other < o) continue;
      if (!pair_exists(o, other)) continue;
      const double lower = lower_bound(o, other);
      if (lower < d_infl_) offer(std::min(o, other), std::max(o, other), lower);
    }
  }
}

namespace {

// Distance from c to the segment p0 + t axis, t in [0, 1] [m].
double segment_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& axis,
                        const Eigen::Vector3d& c) noexcept {
  const double len2 = axis.squaredNorm();
  const Eigen::Vector3d d = c - p0;
  const double t = len2 > 0.0 ? std::clamp(d.dot(axis) / len2, 0.0, 1.0) : 0.0;
  return (d - t * axis).norm();
}

std::uint64_t cell_key(std::int64_t x, std::int64_t y, std::int64_t z) noexcept {
  constexpr std::uint64_t kMask = (std::uint64_t{1} << 21) - 1;
  return (static_cast<std::uint64_t>(x) & kMask) | ((static_cast<std::uint64_t>(y) & kMask) << 21) |
         ((static_cast<std::uint64_t>(z) & kMask) << 42);
}

// floor() to an integer without libm's call (the baseline x86-64 target has no rounding
// instruction); v is finite and within +-2^62.
std::int64_t floor_int(double v) noexcept {
  const auto i = static_cast<std::int64_t>(v);
  return i - (v < static_cast<double>(i) ? 1 : 0);
}

std::size_t cell_hash(std::uint64_t key) noexcept {
  return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ULL) >> 32);
}

// Below this many free obstacles, testing each against every link is cheaper than the grid.
constexpr int kGridMinObstacles = 32;

// Points farther out than this [m] (any coordinate) are kept out of the grids: a cell index must
// fit an integer.
constexpr double kGridExtent = 1e6;

bool in_grid_extent(const Eigen::Vector3d& p) noexcept {
  return p.cwiseAbs().maxCoeff() < kGridExtent;  // false for NaN too
}

}  // namespace

std::int64_t CollisionWorld::cell_box(const Mover& mv, const Eigen::Vector3d& shift,
                                      std::int64_t lo[3], std::int64_t hi[3]) const noexcept {
  const Eigen::Vector3d widen = Eigen::Vector3d::Constant(mv.radius + grid_margin_);
  const Eigen::Vector3d l = (mv.p0.cwiseMin(mv.p0 + mv.axis) - widen - shift) * inv_cell_;
  const Eigen::Vector3d h = (mv.p0.cwiseMax(mv.p0 + mv.axis) + widen - shift) * inv_cell_;
  std::int64_t cells = 1;
  for (int i = 0; i < 3; ++i) {
    lo[i] = floor_int(l[i]);
    hi[i] = floor_int(h[i]);
    cells *= hi[i] - lo[i] + 1;
  }
  return cells;
}

std::uint64_t CollisionWorld::cell_of(const Eigen::Vector3d& p) const noexcept {
  const Eigen::Vector3d c = p * inv_cell_;
  return cell_key(floor_int(c.x()), floor_int(c.y()), floor_int(c.z()));
}

int* CollisionWorld::set_heads(int set) noexcept {
  return set_head_.data() + static_cast<std::size_t>(set) * static_cast<std::size_t>(set_buckets_);
}

void CollisionWorld::build_grid() noexcept {
  ++grid_epoch_;
  grid_entries_ = 0;
  const std::size_t mask = grid_head_.size() - 1;
  for (int m = 0; m < static_cast<int>(movers_.size()); ++m) {
    std::int64_t lo[3], hi[3];
    cell_box(movers_[static_cast<std::size_t>(m)], Eigen::Vector3d::Zero(), lo, hi);
    for (std::int64_t x = lo[0]; x <= hi[0]; ++x) {
      for (std::int64_t y = lo[1]; y <= hi[1]; ++y) {
        for (std::int64_t z = lo[2]; z <= hi[2]; ++z) {
          if (grid_entries_ >= static_cast<int>(grid_next_.size())) return;  // sized not to
          const std::uint64_t key = cell_key(x, y, z);
          const std::size_t b = cell_hash(key) & mask;
          if (grid_stamp_[b] != grid_epoch_) {
            grid_stamp_[b] = grid_epoch_;
            grid_head_[b] = -1;
          }
          const auto e = static_cast<std::size_t>(grid_entries_++);
          grid_next_[e] = grid_head_[b];
          grid_mover_[e] = m;
          grid_cell_key_[e] = key;
          grid_head_[b] = static_cast<int>(e);
        }
      }
    }
  }
}

// The links in the obstacle's cell: each link is there once if the obstacle can be within d_infl.
void CollisionWorld::query_grid(int object, const Eigen::Vector3d& centre, double radius) noexcept {
  const std::uint64_t key = cell_of(centre);
  const std::size_t b = cell_hash(key) & (grid_head_.size() - 1);
  if (grid_stamp_[b] != grid_epoch_) return;
  for (int e = grid_head_[b]; e >= 0; e = grid_next_[static_cast<std::size_t>(e)]) {
    if (grid_cell_key_[static_cast<std::size_t>(e)] != key) continue;  // another cell, same bucket
    const Mover& mv = movers_[static_cast<std::size_t>(grid_mover_[static_cast<std::size_t>(e)])];
    const double lower = segment_distance(mv.p0, mv.axis, centre) - mv.radius - radius;
    if (lower < d_infl_) offer(mv.object, object, lower);
  }
}

void CollisionWorld::test_movers(int object, const Eigen::Vector3d& centre,
                                 double radius) noexcept {
  for (const Mover& mv : movers_) {
    const double lower = !broad_phase_ ? -kInf
                         : std::isinf(radius)
                             ? lower_bound(mv.object, object)
                             : segment_distance(mv.p0, mv.axis, centre) - mv.radius - radius;
    if (lower < d_infl_) offer(mv.object, object, lower);
  }
}

// A primitive goes into the cell of its centre, unless it is larger than the grid's obstacle
// radius or far out: those are listed apart and tested against every link.
void CollisionWorld::index_set(int set) noexcept {
  if (set_head_.empty()) return;
  ObstacleSet& os = sets_[static_cast<std::size_t>(set)];
  const auto first = static_cast<std::size_t>(set) * static_cast<std::size_t>(set_capacity_);
  int* head = set_heads(set);
  std::fill(head, head + set_buckets_, -1);
  const std::size_t mask = static_cast<std::size_t>(set_buckets_) - 1;
  os.large = 0;
  for (int i = 0; i < os.count; ++i) {
    const std::size_t e = first + static_cast<std::size_t>(i);
    const Eigen::Vector3d centre = set_bounds_[e].head<3>();
    if (set_bounds_[e][3] > grid_radius_ || !in_grid_extent(centre)) {
      set_large_[first + static_cast<std::size_t>(os.large++)] = i;
      continue;
    }
    const std::uint64_t key = cell_of(centre);
    const std::size_t b = cell_hash(key) & mask;
    set_cell_key_[e] = key;
    set_next_[e] = head[b];
    head[b] = i;
  }
}

// The primitives of a set in the cells each link's box touches (in the set's frame as given:
// the set has moved by its offset since): every primitive within d_infl of a link is found once
// by it, and the far ones are never read.
void CollisionWorld::query_set(int set) noexcept {
  const ObstacleSet& os = sets_[static_cast<std::size_t>(set)];
  const auto first = static_cast<std::size_t>(set) * static_cast<std::size_t>(set_capacity_);
  const int* head = set_heads(set);
  const std::size_t mask = static_cast<std::size_t>(set_buckets_) - 1;
  for (const Mover& mv : movers_) {
    std::int64_t lo[3], hi[3];
    cell_box(mv, os.offset, lo, hi);
    for (std::int64_t x = lo[0]; x <= hi[0]; ++x) {
      for (std::int64_t y = lo[1]; y <= hi[1]; ++y) {
        for (std::int64_t z = lo[2]; z <= hi[2]; ++z) {
          const std::uint64_t key = cell_key(x, y, z);
          for (int i = head[cell_hash(key) & mask]; i >= 0;
               i = set_next_[first + static_cast<std::size_t>(i)]) {
            const std::size_t e = first + static_cast<std::size_t>(i);
            if (set_cell_key_[e] != key) continue;  // another cell, same bucket
            const Eigen::Vector4d& b = set_bounds_[e];
            const double lower =
                segment_distance(mv.p0, mv.axis, b.head<3>() + os.offset) - mv.radius - b[3];
            if (lower < d_infl_) offer(mv.object, set_object(set, i), lower);
          }
        }
      }
    }
  }
  for (int k = 0; k < os.large; ++k) {
    const int i = set_large_[first + static_cast<std::size_t>(k)];
    const Eigen::Vector4d& b = set_bounds_[first + static_cast<std::size_t>(i)];
    test_movers(set_object(set, i), b.head<3>() + os.offset, b[3]);
  }
}

// Free obstacles (single ones and set primitives) against the links moved by a joint. A set
// with more primitives than the cells the links touch is looked up from the links (query_set);
// the other obstacles look up the links' grid, one cell each, when there are enough of them.
void CollisionWorld::collect_obstacle_pairs() noexcept {
  std::int64_t link_cells = 0;
  const bool set_grids =
      !set_head_.empty() &&
      std::any_of(sets_.begin(), sets_.end(), [](const ObstacleSet& os) { return os.count > 0; });
  if (set_grids) {
    std::int64_t lo[3], hi[3];
    for (const Mover& mv : movers_) link_cells += cell_box(mv, Eigen::Vector3d::Zero(), lo, hi);
  }
  const auto by_set_grid = [&](const ObstacleSet& os) {
    return set_grids && os.count > link_cells && in_grid_extent(os.offset);
  };
  int free = 0;
  for (int s = 0; s < static_cast<int>(slots_.size()); ++s) {
    free += slots_[static_cast<std::size_t>(s)].used &&
                    objects_[static_cast<std::size_t>(slot_object(s))].body.arm < 0
                ? 1
                : 0;
  }
  for (const ObstacleSet& os : sets_) free += by_set_grid(os) ? 0 : os.count;
  const bool grid = !grid_head_.empty() && free >= kGridMinObstacles;
  if (grid) build_grid();
  const auto visit = [&](int object, const Eigen::Vector3d& centre, double radius) {
    if (grid && radius <= grid_radius_ && in_grid_extent(centre)) {
      query_grid(object, centre, radius);
    } else {
      test_movers(object, centre, radius);
    }
  };
  for (int s = 0; s < static_cast<int>(slots_.size()); ++s) {
    const Object& o = objects_[static_cast<std::size_t>(slot_object(s))];
    if (!slots_[static_cast<std::size_t>(s)].used || o.body.arm >= 0) continue;
    visit(slot_object(s), o.world.pose.translation(), o.radius);
  }
  for (int set = 0; set < num_obstacle_sets(); ++set) {
    const ObstacleSet& os = sets_[static_cast<std::size_t>(set)];
    if (by_set_grid(os)) {
      query_set(set);
      continue;
    }
    const auto first = static_cast<std::size_t>(set) * static_cast<std::size_t>(set_capacity_);
    for (int i = 0; i < os.count; ++i) {
      const Eigen::Vector4d& bound = set_bounds_[first + static_cast<std::size_t>(i)];
      visit(set_object(set, i), bound.head<3>() + os.offset, bound[3]);
    }
  }
}

void CollisionWorld::evaluate(const Candidate& c, PairState& st) noexcept {
  st.body_a = body_of(c.a);
  st.body_b = body_of(c.b);
  st.active = true;
  st.within_influence = false;
  st.distance = kInf;
  Shape scratch_a, scratch_b;
  const Shape& a = shape_ref(c.a, scratch_a);
  const Shape& b = shape_ref(c.b, scratch_b);
  DistanceResult r;
  if (signed_distance(a, b, r) == DistanceStatus::kUnsupported) return;
  st.distance = r.distance;
  st.point_a = r.point_a;
  st.point_b = r.point_b;
  st.normal = r.normal;
  st.within_influence = r.distance < d_infl_;
  auto velocity = [this](const BodyRef& body) -> Eigen::Vector3d {
    if (body.kind == BodyKind::kObstacle && body.arm < 0) {
      return slots_[static_cast<std::size_t>(body.index)].velocity;
    }
    if (body.kind == BodyKind::kObstacleSet) {
      return sets_[static_cast<std::size_t>(body.index)].velocity;
    }
    return Eigen::Vector3d::Zero();
  };
  st.velocity_a = velocity(st.body_a);
  st.velocity_b = velocity(st.body_b);
}

// Finds each pair in the table of the previous update's keys, then stores this update's.
void CollisionWorld::link_previous() noexcept {
  const std::size_t mask = key_.size() - 1;
  const auto key_of = [](const Candidate& c) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(c.a)) << 32) |
           static_cast<std::uint32_t>(c.b);
  };
  for (int k = 0; k < num_state_; ++k) {
    const std::uint64_t key = key_of(candidates_[static_cast<std::size_t>(k)]);
    PairState& st = state_[static_cast<std::size_t>(k)];
    st.previous = -1;
    st.previous_distance = kInf;
    for (std::size_t i = cell_hash(key) & mask; key_stamp_[i] == key_epoch_ && key_epoch_ != 0;
         i = (i + 1) & mask) {
      if (key_[i] == key) {
        st.previous = key_index_[i];
        st.previous_distance = key_distance_[i];
        break;
      }
    }
  }
  ++key_epoch_;
  for (int k = 0; k < num_state_; ++k) {
    const std::uint64_t key = key_of(candidates_[static_cast<std::size_t>(k)]);
    std::size_t i = cell_hash(key) & mask;
    while (key_stamp_[i] == key_epoch_) i = (i + 1) & mask;
    key_stamp_[i] = key_epoch_;
    key_[i] = key;
    key_index_[i] = k;
    key_distance_[i] = state_[static_cast<std::size_t>(k)].distance;
  }
}

Shape CollisionWorld::shape_at(int object, int arm, const ArmData& data) const noexcept {
  if (object >= static_cast<int>(objects_.size())) return shape_of(object);
  const Object& o = objects_[static_cast<std::size_t>(object)];
  if (o.body.arm != arm) return o.world;
  const Eigen::Isometry3d& link = data.link_pose[static_cast<std::size_t>(o.body.link)];
  if (o.body.kind == BodyKind::kObstacle) {
    return world_shape(o.local, link * slots_[static_cast<std::size_t>(o.body.index)].pose);
  }
  return world_shape(o.local, link);
}

void CollisionWorld::gradient(int k, std::span<const ArmData> data, GradientRow row,
                              GradientMode mode, double delta_q) noexcept {
  row.setZero();
  const PairState& st = state_[static_cast<std::size_t>(k)];
  if (!st.within_influence) return;
  const Candidate& p = candidates_[static_cast<std::size_t>(k)];
  const BodyRef& ba = st.body_a;
  const BodyRef& bb = st.body_b;
  if (mode == GradientMode::kAnalytic) {
    // d grows along n for A and against n for B: grad = n^T (Jp_A(p_a) - Jp_B(p_b)).
    auto add = [&](const BodyRef& body, const Eigen::Vector3d& point, double sign) {
      if (body.arm < 0) return;
      const Arm& arm = arms_[static_cast<std::size_t>(body.arm)];
      add_directional_jacobian(arm.model, data[static_cast<std::size_t>(body.arm)], body.link,
                               point, st.normal, sign, row.segment(arm.offset, arm.model.dof()));
    };
    add(ba, st.point_a, 1.0);
    add(bb, st.point_b, -1.0);
    return;
  }
  // Symmetric differences: perturb each joint of each arm involved, re-run FK on the scratch
  // workspace and re-query the distance.
  for (int arm_index : {ba.arm, bb.arm}) {
    if (arm_index < 0) continue;
    Arm& arm = arms_[static_cast<std::size_t>(arm_index)];
    const ArmData& now = data[static_cast<std::size_t>(arm_index)];
    for (int j = 0; j < arm.model.dof(); ++j) {
      double d[2] = {0.0, 0.0};
      for (int side = 0; side < 2; ++side) {
        arm.q_scratch = now.q;
        arm.q_scratch[j] += side == 0 ? delta_q : -delta_q;
        forward_kinematics(arm.model, arm.q_scratch, arm.scratch);
        DistanceResult r;
        signed_distance(shape_at(p.a, arm_index, arm.scratch),
                        shape_at(p.b, arm_index, arm.scratch), r);
        d[side] = r.distance;
      }
      row[arm.offset + j] = (d[0] - d[1]) / (2.0 * delta_q);
    }
    if (ba.arm == bb.arm) break;  // both bodies on this arm: every joint done
  }
}

}  // namespace ikinqp
