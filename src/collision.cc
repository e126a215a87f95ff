#include "ikinqp/collision.h"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace ikinqp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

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
  }
  return "unknown";
}

CollisionWorld::CollisionWorld(CollisionWorldConfig config)
    : d_infl_(config.influence_distance), broad_phase_(config.broad_phase) {
  if (config.obstacle_capacity < 0) {
    throw std::invalid_argument("CollisionWorld: negative obstacle capacity");
  }
  if (!(config.influence_distance >= 0.0)) {
    throw std::invalid_argument("CollisionWorld: influence distance must be >= 0 [m]");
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
      objects_.push_back(o);
    }
    for (const auto& [x, y] : spec.excluded) excluded[i].emplace_back(link(x), link(y));
    Arm arm{spec.model,
            dof_,
            {},
            ArmData(spec.model),
            Eigen::VectorXd::Zero(spec.model.dof()),
            Eigen::Matrix3Xd::Zero(3, spec.model.dof())};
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

  // Static skip rules between arm/world objects; every pair with a slot is kept and decided at
  // run time.
  auto is_excluded = [&](int arm, int la, int lb) {
    for (const auto& [x, y] : excluded[static_cast<std::size_t>(arm)]) {
      if ((x == la && y == lb) || (x == lb && y == la)) return true;
    }
    return false;
  };
  const int n = static_cast<int>(objects_.size());
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      const Object& oa = objects_[static_cast<std::size_t>(a)];
      const Object& ob = objects_[static_cast<std::size_t>(b)];
      Pair p{a, b, b >= first_slot_object_, false};
      if (!p.dynamic) {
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
          const int db =
              arms_[static_cast<std::size_t>(ob.body.arm)].model.link_depth(ob.body.link);
          if (da == 0 && db == 0) continue;  // two bases, both fixed in the world
        }
        p.active = true;
      }
      pairs_.push_back(p);
    }
  }
  state_.resize(pairs_.size());
  for (std::size_t k = 0; k < pairs_.size(); ++k) {
    state_[k].body_a = objects_[static_cast<std::size_t>(pairs_[k].a)].body;
    state_[k].body_b = objects_[static_cast<std::size_t>(pairs_[k].b)].body;
    state_[k].active = pairs_[k].active;
    state_[k].distance = kInf;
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

void CollisionWorld::mover(int object, int& arm, int& link, int& depth) const noexcept {
  const BodyRef& b = objects_[static_cast<std::size_t>(object)].body;
  arm = b.arm;
  link = b.link;
  depth = arm >= 0 ? arms_[static_cast<std::size_t>(arm)].model.link_depth(link) : 0;
}

void CollisionWorld::refresh_activity() noexcept {
  for (std::size_t k = 0; k < pairs_.size(); ++k) {
    Pair& p = pairs_[k];
    if (!p.dynamic) continue;
    bool active = true;
    for (int o : {p.a, p.b}) {
      const BodyRef& b = objects_[static_cast<std::size_t>(o)].body;
      if (b.kind == BodyKind::kObstacle && !slots_[static_cast<std::size_t>(b.index)].used) {
        active = false;
      }
    }
    int arm_a = 0, link_a = 0, depth_a = 0, arm_b = 0, link_b = 0, depth_b = 0;
    mover(p.a, arm_a, link_a, depth_a);
    mover(p.b, arm_b, link_b, depth_b);
    // No joint moves either body: the distance cannot be influenced (zero gradient).
    if (depth_a == 0 && depth_b == 0) active = false;
    // Same arm: skip the carrying link and its neighbours.
    if (arm_a >= 0 && arm_a == arm_b && std::abs(depth_a - depth_b) <= 1) active = false;
    p.active = active;
    state_[k].active = active;
    state_[k].body_a = objects_[static_cast<std::size_t>(p.a)].body;
    state_[k].body_b = objects_[static_cast<std::size_t>(p.b)].body;
    if (!active) {
      state_[k].within_influence = false;
      state_[k].distance = kInf;
    }
  }
}

void CollisionWorld::place_object(Object& o, const Eigen::Isometry3d& body) const noexcept {
  o.world = world_shape(o.local, body);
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
    refresh_activity();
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

void CollisionWorld::advance_obstacles(double dt) noexcept {
  for (int s = 0; s < static_cast<int>(slots_.size()); ++s) {
    Slot& slot = slots_[static_cast<std::size_t>(s)];
    Object& o = objects_[static_cast<std::size_t>(slot_object(s))];
    if (!slot.used || o.body.arm >= 0 || slot.velocity.isZero(0.0)) continue;
    slot.pose.translation() += slot.velocity * dt;
    place_object(o, slot.pose);
  }
}

ObstacleStatus CollisionWorld::remove_obstacle(int id) noexcept {
  const int s = slot_of(id);
  if (s < 0) return ObstacleStatus::kUnknownId;
  slots_[static_cast<std::size_t>(s)].used = false;
  objects_[static_cast<std::size_t>(slot_object(s))].body = {BodyKind::kObstacle, -1, -1, s};
  refresh_activity();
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
  refresh_activity();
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
  refresh_activity();
  return ObstacleStatus::kOk;
}

void CollisionWorld::update(std::span<const ArmData> data) noexcept {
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
  checked_ = 0;
  for (int k = 0; k < num_pairs(); ++k) evaluate(k);
}

void CollisionWorld::evaluate(int k) noexcept {
  const Pair& p = pairs_[static_cast<std::size_t>(k)];
  PairState& st = state_[static_cast<std::size_t>(k)];
  st.within_influence = false;
  st.distance = kInf;
  if (!p.active) return;
  const Object& a = objects_[static_cast<std::size_t>(p.a)];
  const Object& b = objects_[static_cast<std::size_t>(p.b)];
  if (broad_phase_) {
    // Lower bound of the distance from bounding spheres (a plane: exact for the sphere).
    double lower = 0.0;
    if (a.world.type == ShapeType::kHalfSpace || b.world.type == ShapeType::kHalfSpace) {
      const Object& h = a.world.type == ShapeType::kHalfSpace ? a : b;
      const Object& x = a.world.type == ShapeType::kHalfSpace ? b : a;
      lower = h.world.type == x.world.type
                  ? -kInf
                  : h.world.pose.linear().col(2).dot(x.world.pose.translation() -
                                                     h.world.pose.translation()) -
                        x.radius;
    } else {
      lower =
          (a.world.pose.translation() - b.world.pose.translation()).norm() - a.radius - b.radius;
    }
    if (lower >= d_infl_) return;
  }
  DistanceResult r;
  ++checked_;
  if (signed_distance(a.world, b.world, r) == DistanceStatus::kUnsupported) return;
  st.distance = r.distance;
  st.point_a = r.point_a;
  st.point_b = r.point_b;
  st.normal = r.normal;
  st.within_influence = r.distance < d_infl_;
  auto velocity = [this](const Object& o) -> Eigen::Vector3d {
    if (o.body.kind == BodyKind::kObstacle && o.body.arm < 0) {
      return slots_[static_cast<std::size_t>(o.body.index)].velocity;
    }
    return Eigen::Vector3d::Zero();
  };
  st.velocity_a = velocity(a);
  st.velocity_b = velocity(b);
}

Shape CollisionWorld::shape_at(int object, int arm, const ArmData& data) const noexcept {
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
  const Pair& p = pairs_[static_cast<std::size_t>(k)];
  const BodyRef& ba = objects_[static_cast<std::size_t>(p.a)].body;
  const BodyRef& bb = objects_[static_cast<std::size_t>(p.b)].body;
  if (mode == GradientMode::kAnalytic) {
    // d grows along n for A and against n for B: grad = n^T (Jp_A(p_a) - Jp_B(p_b)).
    auto add = [&](const BodyRef& body, const Eigen::Vector3d& point, double sign) {
      if (body.arm < 0) return;
      Arm& arm = arms_[static_cast<std::size_t>(body.arm)];
      point_jacobian(arm.model, data[static_cast<std::size_t>(body.arm)], body.link, point,
                     arm.jac);
      row.segment(arm.offset, arm.model.dof()).noalias() +=
          sign * (st.normal.transpose() * arm.jac);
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
