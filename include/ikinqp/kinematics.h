// Serial-chain kinematics from a URDF: an immutable model (ArmModel), a preallocated workspace
// (ArmData) and noexcept per-cycle functions (forward kinematics, Jacobians).
//
// Frames: every link frame is expressed in the world frame; the chain root sits at base_pose.
// Joint vector q: one entry per moving joint (revolute, continuous [rad]; prismatic [m]), in
// chain order from the root to the tip.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace ikinqp {

enum class JointType : std::uint8_t { kRevolute, kContinuous, kPrismatic, kFixed };

// One moving joint of the chain (fixed joints are folded into link offsets).
struct JointInfo {
  std::string name;
  JointType type = JointType::kRevolute;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // unit, in the child link frame
  double q_min = 0.0;                               // [rad] or [m]; -inf when continuous
  double q_max = 0.0;                               // [rad] or [m]; +inf when continuous
  double velocity_limit = 0.0;  // [rad/s] or [m/s]; +inf when the URDF gives 0 or none
  double effort_limit = 0.0;    // [N m] or [N]; +inf when the URDF gives 0 or none
  bool continuous = false;      // true: no position bound
  int child_link = -1;          // index of the link this joint moves
};

// The change from `from` to `to` [rad or m]: to - from, the short way (within pi) for a
// continuous joint, whose angles a whole turn apart are the same pose.
double joint_move(const JointInfo& joint, double from, double to) noexcept;
// The angle of `joint` equivalent to q nearest `near`: near + joint_move for a continuous joint,
// q itself otherwise.
double nearest_equivalent(const JointInfo& joint, double near, double q) noexcept;

// One link frame of the model: the chain from root to tip plus every link rigidly attached
// (fixed joints) to a chain link.
struct LinkInfo {
  std::string name;
  int parent = -1;    // parent link index, -1 for the root
  int anchor = -1;    // nearest ancestor whose frame is computed by a moving joint (or the root)
  int joint = -1;     // index of the moving joint that places this link, -1 if fixed or root
  int last_dof = -1;  // highest joint index that moves this link (joints 0..last_dof), -1: none
  // Pose of the joint frame in the anchor frame at q = 0 (fixed offsets composed) [m].
  Eigen::Isometry3d offset = Eigen::Isometry3d::Identity();
};

class ArmModel {
 public:
  // Parses urdf_xml and extracts the chain from root_link to tip_link. base_pose places the root
  // link frame in the world [m]. Throws std::invalid_argument (unknown link, no chain from root to
  // tip, unsupported joint type on the chain) or std::runtime_error (URDF does not parse).
  static ArmModel from_urdf(const std::string& urdf_xml, const std::string& root_link,
                            const std::string& tip_link,
                            const Eigen::Isometry3d& base_pose = Eigen::Isometry3d::Identity());

  int dof() const noexcept { return static_cast<int>(joints_.size()); }
  int num_links() const noexcept { return static_cast<int>(links_.size()); }
  int root_link() const noexcept { return 0; }
  int tip_link() const noexcept { return tip_; }
  // -1 when no link of this model has that name.
  int link_index(std::string_view name) const noexcept;
  const LinkInfo& link(int index) const { return links_[static_cast<std::size_t>(index)]; }
  const JointInfo& joint(int index) const { return joints_[static_cast<std::size_t>(index)]; }
  const std::string& link_name(int index) const { return link(index).name; }
  // Number of moving joints between the root and this link: links with the same value are rigidly
  // connected; values differing by one are separated by exactly one joint.
  int link_depth(int index) const noexcept { return link(index).last_dof + 1; }

  const Eigen::Isometry3d& base_pose() const noexcept { return base_pose_; }
  const Eigen::VectorXd& q_min() const noexcept { return q_min_; }              // [rad] or [m]
  const Eigen::VectorXd& q_max() const noexcept { return q_max_; }              // [rad] or [m]
  const Eigen::VectorXd& velocity_limit() const noexcept { return velocity_; }  // [rad/s]
  const Eigen::VectorXd& effort_limit() const noexcept { return effort_; }      // [N m]

 private:
  std::vector<LinkInfo> links_;
  std::vector<JointInfo> joints_;
  int tip_ = 0;
  Eigen::Isometry3d base_pose_ = Eigen::Isometry3d::Identity();
  Eigen::VectorXd q_min_, q_max_, velocity_, effort_;
};

// Workspace for one ArmModel: sized at construction, never reallocated by the functions below.
struct ArmData {
  explicit ArmData(const ArmModel& model);

  Eigen::VectorXd q;                         // configuration of the last forward_kinematics
  std::vector<Eigen::Isometry3d> link_pose;  // world pose of every link frame [m]
  Eigen::Matrix3Xd joint_axis;               // world unit axis of every moving joint
  Eigen::Matrix3Xd joint_origin;             // world point on every joint axis [m]
  // Filled by compute_link_jacobians: 6 x dof geometric Jacobian of every link frame origin.
  std::vector<Eigen::Matrix<double, 6, Eigen::Dynamic>> link_jacobian;
};

// Link frames, joint axes and origins at q (size dof, contiguous storage). Copies q into data.q.
void forward_kinematics(const ArmModel& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                        ArmData& data) noexcept;

// World pose of the tip link after forward_kinematics [m].
inline const Eigen::Isometry3d& tip_pose(const ArmModel& model, const ArmData& data) noexcept {
  return data.link_pose[static_cast<std::size_t>(model.tip_link())];
}

// 6 x dof geometric Jacobian of the origin of `link` in the world frame: rows 0-2 linear velocity
// [m/s per rad/s or m/s], rows 3-5 angular velocity [rad/s per rad/s]. Columns of joints that do
// not move the link are zero. jac must be 6 x dof.
void frame_jacobian(const ArmModel& model, const ArmData& data, int link,
                    Eigen::Ref<Eigen::MatrixXd> jac) noexcept;

inline void tip_jacobian(const ArmModel& model, const ArmData& data,
                         Eigen::Ref<Eigen::MatrixXd> jac) noexcept {
  frame_jacobian(model, data, model.tip_link(), jac);
}

// 3 x dof translational Jacobian of the world point `point` [m] moving rigidly with `link`.
// jac must be 3 x dof (a block of a larger matrix is fine).
void point_jacobian(const ArmModel& model, const ArmData& data, int link,
                    const Eigen::Vector3d& point, Eigen::Ref<Eigen::MatrixXd> jac) noexcept;

// direction' times that Jacobian, added into row (size dof, scaled by sign): the rate of the
// point's motion along direction per joint, without forming the 3 x dof matrix.
void add_directional_jacobian(const ArmModel& model, const ArmData& data, int link,
                              const Eigen::Vector3d& point, const Eigen::Vector3d& direction,
                              double sign,
                              Eigen::Ref<Eigen::RowVectorXd, 0, Eigen::InnerStride<>> row) noexcept;

// Fills data.link_jacobian for every link (after forward_kinematics).
void compute_link_jacobians(const ArmModel& model, ArmData& data) noexcept;

}  // namespace ikinqp
