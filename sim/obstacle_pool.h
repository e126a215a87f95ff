// Runtime obstacles mirrored from the OBSTACLE channel onto a fixed pool of mocap bodies, each
// with one geom whose type and size are set when the slot is taken; obstacle sets on one mocap
// body each with obstacle_set_capacity such geoms. Free slots are parked far below the scene with
// collisions off.
#pragma once

#include <Eigen/Geometry>
#include <span>
#include <string>
#include <vector>

#include "ikinqp/shape.h"
#include "mujoco_model.h"

namespace ikinqp::sim {

struct ObstacleSpec {
  ShapeType type = ShapeType::kSphere;  // sphere, capsule, box or cylinder
  // sphere: radius; capsule, cylinder: radius, half length (local z); box: half extents [m]
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  Eigen::Vector3d position = Eigen::Vector3d::Zero();               // world [m]
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // world, unit
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();               // world [m/s]
};

// The spec of a checked world-frame shape (a set primitive) moving with `velocity` [m/s].
ObstacleSpec obstacle_spec(const Shape& shape, const Eigen::Vector3d& velocity);

class ObstaclePool {
 public:
  // Finds the slots named by obstacle_slot_name() and obstacle_set_slot_name() in `m`; `arms` are
  // the scenario's arm names, in order. `m` and `d` must outlive the pool (geom type and size are
  // changed in m).
  ObstaclePool(mjModel* m, mjData* d, std::vector<std::string> arms);

  // Each returns the reason it refused (unknown id, full pool, bad size...), empty when applied.
  // ADD of an id in use replaces that obstacle.
  std::string add(int id, const ObstacleSpec& spec);
  std::string move(int id, const Eigen::Vector3d& position, const Eigen::Quaterniond& orientation,
                   const Eigen::Vector3d& velocity);
  std::string remove(int id);
  // Fixes the obstacle to body "<arm>/<link>" at its current relative pose.
  std::string attach(int id, const std::string& arm, const std::string& link);
  std::string detach(int id);  // back to the world at its current pose, at rest
  void clear();                // every obstacle and every set
  // Replaces obstacle set `set` with `shapes` (world frame; none empties it), all moving with
  // `velocity` [m/s]; a refused set changes nothing.
  std::string set(int set, std::span<const Shape> shapes, const Eigen::Vector3d& velocity);
  int num_sets() const { return static_cast<int>(sets_.size()); }
  int set_size(int set) const;  // primitives in use

  // Moves free obstacles by their velocity over dt [s] and attached ones with their link (at the
  // link pose of the last kinematics pass).
  void advance(double dt);

  int capacity() const { return static_cast<int>(slots_.size()); }
  int active() const;
  // Runtime id of the obstacle whose geom is `geom`, -1 when it is not an obstacle in use.
  int obstacle_id(int geom) const;
  // Arm index an obstacle geom is attached to, -1 when free or not an obstacle.
  int attached_arm(int geom) const;

 private:
  struct Slot {
    int body = -1, mocap = -1, geom = -1;
    int id = -1;  // runtime id; -1 when free
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
    int carrier = -1;      // body it is attached to, -1 when free
    int carrier_arm = -1;  // arm index of that body
    Eigen::Isometry3d relative = Eigen::Isometry3d::Identity();  // in the carrier frame
    Eigen::Vector3d parked = Eigen::Vector3d::Zero();            // where it waits when free
  };
  struct Geom {  // MuJoCo geom type, size and bounding radius
    int type = mjGEOM_SPHERE;
    Eigen::Vector3d size = Eigen::Vector3d::Zero();
    double rbound = 0.0;
  };

  // An obstacle set: one mocap body carrying a geom per primitive (MuJoCo's broad phase pairs
  // bodies, so a pool of thousands of bodies would not fit its stack); the geoms' local poses are
  // the primitives' world poses when set, and the body moves them all with the set's velocity.
  struct SetSlot {
    int geom = -1;
    bool used = false;
    Eigen::Vector3d parked = Eigen::Vector3d::Zero();  // local position when free
  };
  struct SetPool {
    int mocap = -1;
    std::vector<SetSlot> slots;
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // [m/s]
  };

  Slot slot_of(int body, int geom) const;
  static std::string geom_of(const ObstacleSpec& spec, Geom& out);  // why not, or empty
  void shape_geom(int geom, const Geom& g);  // type, size, bound; collisions on
  void take(Slot& s, int id, const Geom& g, const ObstacleSpec& spec);
  void set_geom_pose(int geom, const Eigen::Vector3d& p, const Eigen::Quaterniond& q);
  void park(SetSlot& s);

  Slot* find(int id);
  const Slot* find_geom(int geom) const;
  Eigen::Isometry3d pose(const Slot& s) const;
  Eigen::Isometry3d body_pose(int body) const;  // world pose from the last kinematics
  void set_pose(const Slot& s, const Eigen::Isometry3d& pose);
  void park(Slot& s);

  mjModel* m_;
  mjData* d_;
  std::vector<std::string> arms_;
  std::vector<Slot> slots_;
  std::vector<SetPool> sets_;
  std::vector<Geom> geoms_;  // scratch of set()
};

}  // namespace ikinqp::sim
