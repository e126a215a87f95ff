#include "obstacle_pool.h"

#include <cstddef>

#include <cmath>

#include "collision_bits.h"
#include "ikinqp_protocol/rules.h"
#include "mjcf_builder.h"

namespace ikinqp::sim {
namespace {

bool finite(const Eigen::Vector3d& v) {
  return v.allFinite();
}

// The protocol's tolerance (ikinqp_protocol/rules.h): what the daemon takes, the sim takes too.
bool unit(const Eigen::Quaterniond& q) {
  return q.coeffs().allFinite() && std::abs(q.norm() - 1.0) <= protocol::kUnitQuaternionTolerance;
}

}  // namespace

ObstaclePool::ObstaclePool(mjModel* m, mjData* d, std::vector<std::string> arms)
    : m_(m), d_(d), arms_(std::move(arms)) {
  for (int i = 0;; ++i) {
    const std::string name = obstacle_slot_name(i);
    const int body = mj_name2id(m_, mjOBJ_BODY, name.c_str());
    if (body < 0) break;
    slots_.push_back(slot_of(body, mj_name2id(m_, mjOBJ_GEOM, name.c_str())));
  }
  for (int set = 0;; ++set) {
    const int body = mj_name2id(m_, mjOBJ_BODY, obstacle_set_body_name(set).c_str());
    if (body < 0) break;
    SetPool pool;
    pool.mocap = m_->body_mocapid[body];
    for (int e = 0;; ++e) {
      const int geom = mj_name2id(m_, mjOBJ_GEOM, obstacle_set_slot_name(set, e).c_str());
      if (geom < 0) break;
      const mjtNum* p = m_->geom_pos + 3 * std::ptrdiff_t{geom};
      pool.slots.push_back({geom, false, Eigen::Vector3d(p[0], p[1], p[2])});
    }
    sets_.push_back(std::move(pool));
  }
}

ObstaclePool::Slot ObstaclePool::slot_of(int body, int geom) const {
  Slot s;
  s.body = body;
  s.mocap = m_->body_mocapid[body];
  s.geom = geom;
  const mjtNum* p = d_->mocap_pos + 3 * std::ptrdiff_t{s.mocap};
  s.parked = Eigen::Vector3d(p[0], p[1], p[2]);
  return s;
}

ObstaclePool::Slot* ObstaclePool::find(int id) {
  for (Slot& s : slots_) {
    if (s.id == id) return &s;
  }
  return nullptr;
}

const ObstaclePool::Slot* ObstaclePool::find_geom(int geom) const {
  for (const Slot& s : slots_) {
    if (s.geom == geom && s.id >= 0) return &s;
  }
  return nullptr;
}

int ObstaclePool::active() const {
  int n = 0;
  for (const Slot& s : slots_) n += s.id >= 0 ? 1 : 0;
  return n;
}

int ObstaclePool::obstacle_id(int geom) const {
  const Slot* s = find_geom(geom);
  return s != nullptr ? s->id : -1;
}

int ObstaclePool::attached_arm(int geom) const {
  const Slot* s = find_geom(geom);
  return s != nullptr ? s->carrier_arm : -1;
}

Eigen::Isometry3d ObstaclePool::body_pose(int body) const {
  const mjtNum* p = d_->xpos + 3 * std::ptrdiff_t{body};
  const mjtNum* q = d_->xquat + 4 * std::ptrdiff_t{body};
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  t.linear() = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
  return t;
}

Eigen::Isometry3d ObstaclePool::pose(const Slot& s) const {
  const mjtNum* p = d_->mocap_pos + 3 * std::ptrdiff_t{s.mocap};
  const mjtNum* q = d_->mocap_quat + 4 * std::ptrdiff_t{s.mocap};
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  t.linear() = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
  return t;
}

void ObstaclePool::set_pose(const Slot& s, const Eigen::Isometry3d& pose) {
  mjtNum* p = d_->mocap_pos + 3 * std::ptrdiff_t{s.mocap};
  mjtNum* q = d_->mocap_quat + 4 * std::ptrdiff_t{s.mocap};
  const Eigen::Quaterniond r(pose.rotation());
  p[0] = pose.translation().x();
  p[1] = pose.translation().y();
  p[2] = pose.translation().z();
  q[0] = r.w();
  q[1] = r.x();
  q[2] = r.y();
  q[3] = r.z();
}

void ObstaclePool::park(Slot& s) {
  s.id = -1;
  s.carrier = s.carrier_arm = -1;
  s.velocity.setZero();
  m_->geom_contype[s.geom] = 0;
  m_->geom_conaffinity[s.geom] = 0;
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() = s.parked;
  set_pose(s, p);
}

ObstacleSpec obstacle_spec(const Shape& shape, const Eigen::Vector3d& velocity) {
  ObstacleSpec spec;
  spec.type = shape.type;
  switch (shape.type) {
    case ShapeType::kSphere:
      spec.size = Eigen::Vector3d(shape.radius, 0.0, 0.0);
      break;
    case ShapeType::kCapsule:
    case ShapeType::kCylinder:
      spec.size = Eigen::Vector3d(shape.radius, shape.half_length, 0.0);
      break;
    default:
      spec.size = shape.half_extents;
      break;
  }
  spec.position = shape.pose.translation();
  spec.orientation = Eigen::Quaterniond(shape.pose.linear());
  spec.velocity = velocity;
  return spec;
}

std::string ObstaclePool::geom_of(const ObstacleSpec& spec, Geom& out) {
  if (!finite(spec.position) || !finite(spec.velocity)) return "non-finite position or velocity";
  if (!unit(spec.orientation)) return "orientation is not a unit quaternion";
  const Eigen::Vector3d& z = spec.size;
  switch (spec.type) {
    case ShapeType::kSphere:
      if (!(z.x() > 0.0) || !std::isfinite(z.x())) return "sphere radius must be > 0";
      out = {mjGEOM_SPHERE, {z.x(), 0.0, 0.0}, z.x()};
      break;
    case ShapeType::kCapsule:
      // A capsule of zero length is a sphere (as in the daemon's distance code).
      if (!(z.x() > 0.0 && z.y() >= 0.0) || !std::isfinite(z.x()) || !std::isfinite(z.y())) {
        return "capsule radius must be > 0, half length >= 0";
      }
      out = {z.y() > 0.0 ? mjGEOM_CAPSULE : mjGEOM_SPHERE, {z.x(), z.y(), 0.0}, z.x() + z.y()};
      break;
    case ShapeType::kCylinder:
      if (!(z.x() > 0.0 && z.y() > 0.0) || !std::isfinite(z.x()) || !std::isfinite(z.y())) {
        return "radius and half length must be > 0";
      }
      out = {mjGEOM_CYLINDER, {z.x(), z.y(), 0.0}, std::hypot(z.x(), z.y())};
      break;
    case ShapeType::kBox:
      if (!(z.minCoeff() > 0.0) || !z.allFinite()) return "box half extents must be > 0";
      out = {mjGEOM_BOX, z, z.norm()};
      break;
    case ShapeType::kHalfSpace:
      return "a half-space cannot be a runtime obstacle";
  }
  return {};
}

void ObstaclePool::shape_geom(int geom, const Geom& g) {
  mjtNum* size = m_->geom_size + 3 * std::ptrdiff_t{geom};
  m_->geom_type[geom] = g.type;
  for (int k = 0; k < 3; ++k) size[k] = g.size[k];
  m_->geom_rbound[geom] = g.rbound;
  m_->geom_contype[geom] = collision_bits::kWorldType;
  m_->geom_conaffinity[geom] = collision_bits::kWorldAffinity;
}

void ObstaclePool::take(Slot& s, int id, const Geom& g, const ObstacleSpec& spec) {
  s.id = id;
  s.carrier = s.carrier_arm = -1;
  s.velocity = spec.velocity;
  shape_geom(s.geom, g);
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() = spec.position;
  p.linear() = spec.orientation.normalized().toRotationMatrix();
  set_pose(s, p);
}

std::string ObstaclePool::add(int id, const ObstacleSpec& spec) {
  if (id < 0) return "negative obstacle id " + std::to_string(id);
  Geom g;
  if (std::string why = geom_of(spec, g); !why.empty()) return why;
  Slot* s = find(id);
  if (s == nullptr) s = find(-1);
  if (s == nullptr) return "obstacle pool full (" + std::to_string(capacity()) + " slots)";
  take(*s, id, g, spec);
  return {};
}

std::string ObstaclePool::set(int set, std::span<const Shape> shapes,
                              const Eigen::Vector3d& velocity) {
  if (set < 0 || set >= num_sets()) return "unknown obstacle set " + std::to_string(set);
  SetPool& pool = sets_[static_cast<std::size_t>(set)];
  if (shapes.size() > pool.slots.size()) {
    return "obstacle set " + std::to_string(set) + ": " + std::to_string(shapes.size()) +
           " primitives, the pool holds " + std::to_string(pool.slots.size());
  }
  if (!finite(velocity)) return "obstacle set " + std::to_string(set) + ": non-finite velocity";
  // Every primitive checked before any slot changes: a refused set leaves the old one.
  geoms_.resize(shapes.size());
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    const std::string why = geom_of(obstacle_spec(shapes[i], velocity), geoms_[i]);
    if (!why.empty()) return "obstacle set primitive " + std::to_string(i) + ": " + why;
  }
  // The set's body back at the origin: each primitive's geom at its world pose in it; the body
  // then carries them all with the set's velocity.
  mjtNum* body = d_->mocap_pos + 3 * std::ptrdiff_t{pool.mocap};
  mjtNum* body_q = d_->mocap_quat + 4 * std::ptrdiff_t{pool.mocap};
  for (int k = 0; k < 3; ++k) body[k] = 0.0;
  body_q[0] = 1.0, body_q[1] = body_q[2] = body_q[3] = 0.0;
  pool.velocity = velocity;
  for (std::size_t i = 0; i < pool.slots.size(); ++i) {
    SetSlot& slot = pool.slots[i];
    if (i < shapes.size()) {
      shape_geom(slot.geom, geoms_[i]);
      const Eigen::Quaterniond q(shapes[i].pose.linear());
      set_geom_pose(slot.geom, shapes[i].pose.translation(), q.normalized());
      slot.used = true;
    } else if (slot.used) {
      park(slot);
    }
  }
  return {};
}

void ObstaclePool::set_geom_pose(int geom, const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  mjtNum* pos = m_->geom_pos + 3 * std::ptrdiff_t{geom};
  mjtNum* quat = m_->geom_quat + 4 * std::ptrdiff_t{geom};
  for (int k = 0; k < 3; ++k) pos[k] = p[k];
  quat[0] = q.w(), quat[1] = q.x(), quat[2] = q.y(), quat[3] = q.z();
}

void ObstaclePool::park(SetSlot& s) {
  s.used = false;
  m_->geom_contype[s.geom] = 0;
  m_->geom_conaffinity[s.geom] = 0;
  set_geom_pose(s.geom, s.parked, Eigen::Quaterniond::Identity());
}

int ObstaclePool::set_size(int set) const {
  int n = 0;
  for (const SetSlot& s : sets_[static_cast<std::size_t>(set)].slots) n += s.used ? 1 : 0;
  return n;
}

std::string ObstaclePool::move(int id, const Eigen::Vector3d& position,
                               const Eigen::Quaterniond& orientation,
                               const Eigen::Vector3d& velocity) {
  Slot* s = find(id);
  if (id < 0 || s == nullptr) return "unknown obstacle id " + std::to_string(id);
  if (s->carrier >= 0) return "obstacle " + std::to_string(id) + " is attached";
  if (!finite(position) || !finite(velocity)) return "non-finite position or velocity";
  if (!unit(orientation)) return "orientation is not a unit quaternion";
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() = position;
  p.linear() = orientation.normalized().toRotationMatrix();
  set_pose(*s, p);
  s->velocity = velocity;
  return {};
}

std::string ObstaclePool::remove(int id) {
  Slot* s = find(id);
  if (id < 0 || s == nullptr) return "unknown obstacle id " + std::to_string(id);
  park(*s);
  return {};
}

std::string ObstaclePool::attach(int id, const std::string& arm, const std::string& link) {
  Slot* s = find(id);
  if (id < 0 || s == nullptr) return "unknown obstacle id " + std::to_string(id);
  int arm_index = -1;
  for (std::size_t k = 0; k < arms_.size(); ++k) {
    if (arms_[k] == arm) arm_index = static_cast<int>(k);
  }
  if (arm_index < 0) return "unknown arm '" + arm + "'";
  const int body = mj_name2id(m_, mjOBJ_BODY, arm_item_name(arm, link).c_str());
  if (body < 0) return "arm '" + arm + "' has no link '" + link + "'";
  s->relative = body_pose(body).inverse() * pose(*s);
  s->carrier = body;
  s->carrier_arm = arm_index;
  s->velocity.setZero();
  m_->geom_contype[s->geom] = 0;
  m_->geom_conaffinity[s->geom] =
      collision_bits::attached_affinity(arm_index, static_cast<int>(arms_.size()));
  return {};
}

std::string ObstaclePool::detach(int id) {
  Slot* s = find(id);
  if (id < 0 || s == nullptr) return "unknown obstacle id " + std::to_string(id);
  if (s->carrier < 0) return "obstacle " + std::to_string(id) + " is not attached";
  s->carrier = s->carrier_arm = -1;
  s->velocity.setZero();
  m_->geom_contype[s->geom] = collision_bits::kWorldType;
  m_->geom_conaffinity[s->geom] = collision_bits::kWorldAffinity;
  return {};
}

void ObstaclePool::clear() {
  for (Slot& s : slots_) {
    if (s.id >= 0) park(s);
  }
  for (SetPool& pool : sets_) {
    for (SetSlot& s : pool.slots) {
      if (s.used) park(s);
    }
    pool.velocity.setZero();
  }
}

void ObstaclePool::advance(double dt) {
  for (const SetPool& pool : sets_) {
    mjtNum* p = d_->mocap_pos + 3 * std::ptrdiff_t{pool.mocap};
    for (int k = 0; k < 3; ++k) p[k] += pool.velocity[k] * dt;
  }
  for (Slot& s : slots_) {
    if (s.id < 0) continue;
    if (s.carrier >= 0) {
      set_pose(s, body_pose(s.carrier) * s.relative);
    } else if (!s.velocity.isZero()) {
      Eigen::Isometry3d p = pose(s);
      p.translation() += s.velocity * dt;
      set_pose(s, p);
    }
  }
}

}  // namespace ikinqp::sim
