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
    Slot s;
    s.body = body;
    s.mocap = m_->body_mocapid[body];
    s.geom = mj_name2id(m_, mjOBJ_GEOM, name.c_str());
    parked_.emplace_back(d_->mocap_pos[3 * std::ptrdiff_t{s.mocap}],
                         d_->mocap_pos[3 * std::ptrdiff_t{s.mocap} + 1],
                         d_->mocap_pos[3 * std::ptrdiff_t{s.mocap} + 2]);
    slots_.push_back(s);
  }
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
  p.translation() = parked_[&s - slots_.data()];
  set_pose(s, p);
}

std::string ObstaclePool::add(int id, const ObstacleSpec& spec) {
  if (id < 0) return "negative obstacle id " + std::to_string(id);
  if (!finite(spec.position) || !finite(spec.velocity)) return "non-finite position or velocity";
  if (!unit(spec.orientation)) return "orientation is not a unit quaternion";
  const Eigen::Vector3d& z = spec.size;
  int type = mjGEOM_SPHERE;
  double rbound = 0.0;
  Eigen::Vector3d geom_size = Eigen::Vector3d::Zero();
  switch (spec.type) {
    case ShapeType::kSphere:
      if (!(z.x() > 0.0) || !std::isfinite(z.x())) return "sphere radius must be > 0";
      type = mjGEOM_SPHERE;
      geom_size = {z.x(), 0.0, 0.0};
      rbound = z.x();
      break;
    case ShapeType::kCapsule:
      // A capsule of zero length is a sphere (as in the daemon's distance code).
      if (!(z.x() > 0.0 && z.y() >= 0.0) || !std::isfinite(z.x()) || !std::isfinite(z.y())) {
        return "capsule radius must be > 0, half length >= 0";
      }
      type = z.y() > 0.0 ? mjGEOM_CAPSULE : mjGEOM_SPHERE;
      geom_size = {z.x(), z.y(), 0.0};
      rbound = z.x() + z.y();
      break;
    case ShapeType::kCylinder:
      if (!(z.x() > 0.0 && z.y() > 0.0) || !std::isfinite(z.x()) || !std::isfinite(z.y())) {
        return "radius and half length must be > 0";
      }
      type = mjGEOM_CYLINDER;
      geom_size = {z.x(), z.y(), 0.0};
      rbound = std::hypot(z.x(), z.y());
      break;
    case ShapeType::kBox:
      if (!(z.minCoeff() > 0.0) || !z.allFinite()) return "box half extents must be > 0";
      type = mjGEOM_BOX;
      geom_size = z;
      rbound = z.norm();
      break;
    case ShapeType::kHalfSpace:
      return "a half-space cannot be a runtime obstacle";
  }
  Slot* s = find(id);
  if (s == nullptr) s = find(-1);
  if (s == nullptr) return "obstacle pool full (" + std::to_string(capacity()) + " slots)";
  s->id = id;
  s->carrier = s->carrier_arm = -1;
  s->velocity = spec.velocity;
  mjtNum* size = m_->geom_size + 3 * std::ptrdiff_t{s->geom};
  m_->geom_type[s->geom] = type;
  for (int k = 0; k < 3; ++k) size[k] = geom_size[k];
  m_->geom_rbound[s->geom] = rbound;
  m_->geom_contype[s->geom] = collision_bits::kWorldType;
  m_->geom_conaffinity[s->geom] = collision_bits::kWorldAffinity;
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() = spec.position;
  p.linear() = spec.orientation.normalized().toRotationMatrix();
  set_pose(*s, p);
  return {};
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
}

void ObstaclePool::advance(double dt) {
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
