#include "ikinqp/kinematics.h"

#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace ikinqp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Eigen::Isometry3d to_isometry(const urdf::Pose& pose) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  t.linear() =
      Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
          .normalized()
          .toRotationMatrix();
  return t;
}

// URDF uses 0 (or a missing <limit>) for "no limit" on velocity and effort.
double limit_or_inf(double value) {
  return value > 0.0 ? value : kInf;
}

// The joints from root_link down to tip_link, root first.
std::vector<urdf::JointConstSharedPtr> chain_joints(const urdf::ModelInterface& urdf,
                                                    const std::string& root_link,
                                                    const std::string& tip_link) {
  // Walk up from the tip; the joints met are the chain in reverse.
  std::vector<urdf::JointConstSharedPtr> chain;
  for (urdf::LinkConstSharedPtr l = urdf.getLink(tip_link); l->name != root_link;) {
    const urdf::JointConstSharedPtr j = l->parent_joint;
    if (!j) {
      std::string what = "ArmModel::from_urdf: no chain from '";
      what += root_link;
      what += "' to '";
      what += tip_link;
      what += "' (reached the URDF root '";
      what += l->name;
      what += "')";
      throw std::invalid_argument(what);
    }
    chain.push_back(j);
    l = urdf.getLink(j->parent_link_name);
  }
  std::reverse(chain.begin(), chain.end());
  return chain;
}

// A revolute, continuous or prismatic joint: its axis, type and limits.
JointInfo moving_joint(const urdf::Joint& j) {
  JointInfo info;
  info.name = j.name;
  const Eigen::Vector3d axis(j.axis.x, j.axis.y, j.axis.z);
  if (!(axis.norm() > 0.0)) {
    throw std::invalid_argument("ArmModel::from_urdf: joint '" + j.name + "' has a zero axis");
  }
  info.axis = axis.normalized();
  const bool continuous = j.type == urdf::Joint::CONTINUOUS;
  info.type = continuous                         ? JointType::kContinuous
              : j.type == urdf::Joint::PRISMATIC ? JointType::kPrismatic
                                                 : JointType::kRevolute;
  info.continuous = continuous;
  info.q_min = continuous || !j.limits ? -kInf : j.limits->lower;
  info.q_max = continuous || !j.limits ? kInf : j.limits->upper;
  if (!continuous && j.limits && j.limits->lower > j.limits->upper) {
    throw std::invalid_argument("ArmModel::from_urdf: joint '" + j.name +
                                "' has lower limit above upper limit");
  }
  info.velocity_limit = j.limits ? limit_or_inf(j.limits->velocity) : kInf;
  info.effort_limit = j.limits ? limit_or_inf(j.limits->effort) : kInf;
  return info;
}

// Appends the link that joint j places under links[parent] (and j to joints when it moves);
// returns the link's index.
int add_link(const urdf::Joint& j, int parent, std::vector<LinkInfo>& links,
             std::vector<JointInfo>& joints) {
  LinkInfo link;
  link.name = j.child_link_name;
  link.parent = parent;
  const LinkInfo& p = links[static_cast<std::size_t>(parent)];
  const Eigen::Isometry3d origin = to_isometry(j.parent_to_joint_origin_transform);
  // Fold fixed parents: the offset is relative to the parent's anchor.
  const bool parent_is_anchor = p.joint >= 0 || parent == 0;
  link.offset = parent_is_anchor ? origin : p.offset * origin;
  link.anchor = parent_is_anchor ? parent : p.anchor;
  link.last_dof = p.last_dof;
  switch (j.type) {
    case urdf::Joint::FIXED:
      break;
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::CONTINUOUS:
    case urdf::Joint::PRISMATIC: {
      JointInfo info = moving_joint(j);
      info.child_link = static_cast<int>(links.size());
      link.joint = static_cast<int>(joints.size());
      link.last_dof = link.joint;
      joints.push_back(info);
      break;
    }
    default:
      throw std::invalid_argument("ArmModel::from_urdf: joint '" + j.name +
                                  "' on the chain is floating or planar (unsupported)");
  }
  links.push_back(link);
  return static_cast<int>(links.size()) - 1;
}

}  // namespace

ArmModel ArmModel::from_urdf(const std::string& urdf_xml, const std::string& root_link,
                             const std::string& tip_link, const Eigen::Isometry3d& base_pose) {
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(urdf_xml);
  if (!urdf) throw std::runtime_error("ArmModel::from_urdf: the URDF does not parse");
  if (!urdf->getLink(root_link)) {
    throw std::invalid_argument("ArmModel::from_urdf: unknown root link '" + root_link +
                                "' in robot '" + urdf->getName() + "'");
  }
  if (!urdf->getLink(tip_link)) {
    throw std::invalid_argument("ArmModel::from_urdf: unknown tip link '" + tip_link +
                                "' in robot '" + urdf->getName() + "'");
  }
  ArmModel m;
  m.base_pose_ = base_pose;
  LinkInfo root;
  root.name = root_link;
  m.links_.push_back(root);
  int parent = 0;
  for (const urdf::JointConstSharedPtr& j : chain_joints(*urdf, root_link, tip_link)) {
    parent = add_link(*j, parent, m.links_, m.joints_);
  }
  m.tip_ = parent;
  // Links rigidly attached to the chain (fixed-joint side branches) stay addressable. A link
  // already on the chain is not added twice.
  for (std::size_t i = 0; i < m.links_.size(); ++i) {
    const urdf::LinkConstSharedPtr l = urdf->getLink(m.links_[i].name);
    for (const urdf::JointSharedPtr& j : l->child_joints) {
      if (j->type != urdf::Joint::FIXED || m.link_index(j->child_link_name) >= 0) continue;
      add_link(*j, static_cast<int>(i), m.links_, m.joints_);
    }
  }
  const auto n = static_cast<Eigen::Index>(m.joints_.size());
  m.q_min_.resize(n);
  m.q_max_.resize(n);
  m.velocity_.resize(n);
  m.effort_.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const JointInfo& j = m.joints_[static_cast<std::size_t>(i)];
    m.q_min_[i] = j.q_min;
    m.q_max_[i] = j.q_max;
    m.velocity_[i] = j.velocity_limit;
    m.effort_[i] = j.effort_limit;
  }
  return m;
}

int ArmModel::link_index(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < links_.size(); ++i) {
    if (links_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

ArmData::ArmData(const ArmModel& model)
    : q(Eigen::VectorXd::Zero(model.dof())),
      link_pose(static_cast<std::size_t>(model.num_links()), Eigen::Isometry3d::Identity()),
      joint_axis(Eigen::Matrix3Xd::Zero(3, model.dof())),
      joint_origin(Eigen::Matrix3Xd::Zero(3, model.dof())),
      link_jacobian(static_cast<std::size_t>(model.num_links()),
                    Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, model.dof())) {}

void forward_kinematics(const ArmModel& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                        ArmData& data) noexcept {
  data.q = q;  // same size: no reallocation
  data.link_pose[0] = model.base_pose();
  const int nl = model.num_links();
  for (int i = 1; i < nl; ++i) {
    const LinkInfo& l = model.link(i);
    const Eigen::Isometry3d& anchor = data.link_pose[static_cast<std::size_t>(l.anchor)];
    Eigen::Isometry3d& t = data.link_pose[static_cast<std::size_t>(i)];
    // Compose linear and translation separately: Eigen's Isometry product would also multiply
    // the constant last row.
    t.linear().noalias() = anchor.linear() * l.offset.linear();
    t.translation().noalias() = anchor.linear() * l.offset.translation();
    t.translation() += anchor.translation();
    if (l.joint < 0) continue;
    const JointInfo& j = model.joint(l.joint);
    const double qj = q[l.joint];
    const Eigen::Vector3d axis = t.linear() * j.axis;
    if (j.type == JointType::kPrismatic) {
      t.translation() += qj * axis;
    } else {
      const Eigen::Matrix3d r = Eigen::AngleAxisd(qj, j.axis).toRotationMatrix();
      const Eigen::Matrix3d lin = t.linear() * r;
      t.linear() = lin;
    }
    data.joint_axis.col(l.joint) = axis;
    data.joint_origin.col(l.joint) = t.translation();
  }
}

namespace {

// Columns 0..last of the translational Jacobian of `point`; the rest are zeroed.
template <typename Block>
void fill_linear(const ArmModel& model, const ArmData& data, int last, const Eigen::Vector3d& point,
                 Block&& jac) noexcept {
  for (int j = 0; j <= last; ++j) {
    const Eigen::Vector3d a = data.joint_axis.col(j);
    if (model.joint(j).type == JointType::kPrismatic) {
      jac.col(j) = a;
    } else {
      jac.col(j) = a.cross(point - data.joint_origin.col(j));
    }
  }
  const int n = model.dof();
  if (last + 1 < n) jac.rightCols(n - last - 1).setZero();
}

}  // namespace

void frame_jacobian(const ArmModel& model, const ArmData& data, int link,
                    Eigen::Ref<Eigen::MatrixXd> jac) noexcept {
  const int last = model.link(link).last_dof;
  const Eigen::Vector3d p = data.link_pose[static_cast<std::size_t>(link)].translation();
  fill_linear(model, data, last, p, jac.topRows<3>());
  for (int j = 0; j <= last; ++j) {
    if (model.joint(j).type == JointType::kPrismatic) {
      jac.block<3, 1>(3, j).setZero();
    } else {
      jac.block<3, 1>(3, j) = data.joint_axis.col(j);
    }
  }
  const int n = model.dof();
  if (last + 1 < n) jac.bottomRightCorner(3, n - last - 1).setZero();
}

void point_jacobian(const ArmModel& model, const ArmData& data, int link,
                    const Eigen::Vector3d& point, Eigen::Ref<Eigen::MatrixXd> jac) noexcept {
  fill_linear(model, data, model.link(link).last_dof, point, jac);
}

void add_directional_jacobian(
    const ArmModel& model, const ArmData& data, int link, const Eigen::Vector3d& point,
    const Eigen::Vector3d& direction, double sign,
    Eigen::Ref<Eigen::RowVectorXd, 0, Eigen::InnerStride<>> row) noexcept {
  const int last = model.link(link).last_dof;
  for (int j = 0; j <= last; ++j) {
    const Eigen::Vector3d a = data.joint_axis.col(j);
    // d . (a x r) = a . (r x d)
    row[j] += sign * (model.joint(j).type == JointType::kPrismatic
                          ? a.dot(direction)
                          : a.dot((point - data.joint_origin.col(j)).cross(direction)));
  }
}

void compute_link_jacobians(const ArmModel& model, ArmData& data) noexcept {
  for (int i = 0; i < model.num_links(); ++i) {
    frame_jacobian(model, data, i, data.link_jacobian[static_cast<std::size_t>(i)]);
  }
}

double joint_move(const JointInfo& joint, double from, double to) noexcept {
  const double move = to - from;
  if (!joint.continuous) return move;
  return move - 2.0 * std::numbers::pi * std::round(move / (2.0 * std::numbers::pi));
}

double nearest_equivalent(const JointInfo& joint, double near, double q) noexcept {
  return joint.continuous ? near + joint_move(joint, near, q) : q;
}

}  // namespace ikinqp
