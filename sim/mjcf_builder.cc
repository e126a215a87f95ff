#include "mjcf_builder.h"

#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <map>
#include <set>
#include <sstream>

#include "collision_bits.h"
#include "ikinqp_protocol/names.h"
#include "setup_error.h"

namespace ikinqp::sim {
namespace {

// Shortest text that reads back to the same double.
std::string num(double v) {
  std::array<char, 32> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return {buf.data(), res.ptr};
}

std::string vec(const Eigen::Vector3d& v) {
  return num(v.x()) + " " + num(v.y()) + " " + num(v.z());
}

// MJCF quaternions are (w, x, y, z).
std::string quat(const Eigen::Quaterniond& q) {
  const Eigen::Quaterniond n = q.normalized();
  return num(n.w()) + " " + num(n.x()) + " " + num(n.y()) + " " + num(n.z());
}

std::string pose_attrs(const Eigen::Isometry3d& pose) {
  return "pos=\"" + vec(pose.translation()) + "\" quat=\"" +
         quat(Eigen::Quaterniond(pose.rotation())) + "\"";
}

std::string pose_attrs(const urdf::Pose& p) {
  double x = 0, y = 0, z = 0, w = 1;
  p.rotation.getQuaternion(x, y, z, w);
  return "pos=\"" + num(p.position.x) + " " + num(p.position.y) + " " + num(p.position.z) +
         "\" quat=\"" + quat(Eigen::Quaterniond(w, x, y, z)) + "\"";
}

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// type/size/pose attributes of a primitive other than a half-space.
std::string solid_attrs(const Shape& s, const std::string& where) {
  switch (s.type) {
    case ShapeType::kSphere:
      return "type=\"sphere\" size=\"" + num(s.radius) + "\" pos=\"" + vec(s.pose.translation()) +
             "\"";
    case ShapeType::kCapsule:
      // A zero-length capsule is a sphere; MuJoCo refuses a capsule of zero half length.
      if (s.half_length <= 0.0) {
        return "type=\"sphere\" size=\"" + num(s.radius) + "\" pos=\"" + vec(s.pose.translation()) +
               "\"";
      }
      return "type=\"capsule\" size=\"" + num(s.radius) + " " + num(s.half_length) + "\" " +
             pose_attrs(s.pose);
    case ShapeType::kBox:
      return "type=\"box\" size=\"" + vec(s.half_extents) + "\" " + pose_attrs(s.pose);
    case ShapeType::kCylinder:
      return "type=\"cylinder\" size=\"" + num(s.radius) + " " + num(s.half_length) + "\" " +
             pose_attrs(s.pose);
    case ShapeType::kHalfSpace:
      break;
  }
  throw SetupError(where + ": a half-space can only be environment geometry (a plane geom)");
}

class Builder {
 public:
  Builder(const config::Scenario& sc, const MjcfOptions& opt) : sc_(sc), opt_(opt) {}

  std::string build() {
    if (static_cast<int>(sc_.arms.size()) > collision_bits::kMaxArms) {
      throw SetupError(sc_.path + ": more than " + std::to_string(collision_bits::kMaxArms) +
                       " arms");
    }
    const config::SimConfig& sim = sc_.sim;
    out_ << "<mujoco model=\"" << escape(sc_.name) << (opt_.plant ? "" : "_nominal") << "\">\n";
    // Inertias come from the URDF only: the capsules are collision geometry, not mass.
    out_ << "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n";
    out_ << "  <option timestep=\"" << num(1.0 / sim.physics_rate)
         << "\" gravity=\"0 0 -9.81\" integrator=\"implicit\">\n";
    // Parent-child pairs are excluded explicitly below; MuJoCo's own parent filter would also
    // drop every contact between the world and a link whose parent is welded to it.
    out_ << "    <flag filterparent=\"disable\"" << (opt_.plant ? "" : " contact=\"disable\"")
         << "/>\n  </option>\n";
    out_ << "  <size njmax=\"600\" nconmax=\"150\"/>\n";
    out_ << "  <visual>\n    <global offwidth=\"1280\" offheight=\"960\"/>\n"
            "    <quality shadowsize=\"4096\"/>\n    <headlight ambient=\"0.35 0.35 0.35\"/>\n"
            "  </visual>\n";
    // The parked obstacle slots would otherwise stretch the model's extent, and with it the
    // camera's near plane, to a kilometre.
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (const config::ArmConfig& a : sc_.arms) centre += a.base.translation();
    if (!sc_.arms.empty()) centre /= static_cast<double>(sc_.arms.size());
    double spread = 0.0;
    for (const config::ArmConfig& a : sc_.arms) {
      spread = std::max(spread, (a.base.translation() - centre).norm());
    }
    out_ << "  <statistic center=\"" << vec(centre + Eigen::Vector3d(0, 0, 0.4)) << "\" extent=\""
         << num(1.2 + spread) << "\"/>\n";
    out_ << "  <asset>\n    <texture name=\"grid\" type=\"2d\" builtin=\"checker\" rgb1=\"0.3 0.35 "
            "0.4\" rgb2=\"0.2 0.25 0.3\" width=\"512\" height=\"512\"/>\n"
            "    <material name=\"grid\" texture=\"grid\" texrepeat=\"8 8\" reflectance=\"0.1\"/>\n"
            "  </asset>\n";
    out_ << "  <worldbody>\n    <light pos=\"0 0 4\" dir=\"0 0 -1\" directional=\"true\" "
            "diffuse=\"0.6 0.6 0.6\"/>\n";
    if (opt_.plant) environment();
    for (std::size_t k = 0; k < sc_.arms.size(); ++k) arm(static_cast<int>(k));
    if (opt_.plant) obstacles();
    out_ << "  </worldbody>\n";
    out_ << "  <contact>\n" << excludes_.str() << "  </contact>\n";
    out_ << "  <actuator>\n" << actuators_.str() << "  </actuator>\n";
    out_ << "</mujoco>\n";
    return out_.str();
  }

 private:
  void environment() {
    for (const config::EnvironmentShape& e : sc_.environment) {
      const std::string where = sc_.path + ": environment '" + e.name + "'";
      out_ << "    <geom name=\"" << escape("world/" + e.name) << "\" ";
      if (e.shape.type == ShapeType::kHalfSpace) {
        // Plane collision is infinite; the size is only the drawn extent.
        out_ << "type=\"plane\" size=\"3 3 0.05\" " << pose_attrs(e.shape.pose)
             << " material=\"grid\"";
      } else {
        out_ << solid_attrs(e.shape, where) << " rgba=\"0.75 0.55 0.3 1\"";
      }
      out_ << " contype=\"" << collision_bits::kWorldType << "\" conaffinity=\""
           << collision_bits::kWorldAffinity << "\"/>\n";
    }
  }

  void obstacles() {
    // Parked far below the scene, one slot 10 m from the next, with collisions off.
    for (int i = 0; i < opt_.obstacle_slots; ++i) {
      out_ << "    <body name=\"" << obstacle_slot_name(i) << "\" mocap=\"true\" pos=\"0 "
           << num(10.0 * i) << " -1000\">\n      <geom name=\"" << obstacle_slot_name(i)
           << "\" type=\"sphere\" size=\"0.05\" contype=\"0\" conaffinity=\"0\" "
              "rgba=\"0.85 0.2 0.2 0.8\"/>\n    </body>\n";
    }
    // One body per set at the origin, its geoms parked in a row 10 m from the next set's, one
    // geom 1 m from the next.
    for (int set = 0; set < opt_.obstacle_sets; ++set) {
      out_ << "    <body name=\"" << obstacle_set_body_name(set) << "\" mocap=\"true\">\n";
      for (int e = 0; e < opt_.obstacle_set_capacity; ++e) {
        out_ << "      <geom name=\"" << obstacle_set_slot_name(set, e) << "\" pos=\""
             << num(10.0 * (set + 1)) << " " << num(e)
             << " -1000\" type=\"sphere\" size=\"0.05\" contype=\"0\" conaffinity=\"0\" "
                "rgba=\"0.9 0.5 0.1 0.8\"/>\n";
      }
      out_ << "    </body>\n";
    }
  }

  void arm(int index) {
    const config::ArmConfig& a = sc_.arms[index];
    where_ = sc_.path + ": arm '" + a.name + "' (" + a.description_path + ")";
    const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(a.urdf_xml);
    if (!model) throw SetupError(where_ + ": URDF does not parse");
    const urdf::LinkConstSharedPtr root = model->getLink(a.root_link);
    if (!root) throw SetupError(where_ + ": no root link '" + a.root_link + "'");
    chain_ = chain_joints(model, a.root_link, a.tip_link);
    arm_name_ = a.name;
    arm_index_ = index;
    joint_index_ = 0;
    shapes_.clear();
    for (const config::LinkShape& ls : a.collision.shapes) shapes_[ls.link].push_back(&ls.shape);
    body(*root, "    ", &a.base, nullptr);
    for (const auto& [l1, l2] : a.collision.excluded) exclude(l1, l2);
  }

  // Movable joints from root to tip, in chain order; every movable joint must be on the chain.
  std::set<std::string> chain_joints(const urdf::ModelInterfaceSharedPtr& model,
                                     const std::string& root, const std::string& tip) {
    std::set<std::string> chain;
    urdf::LinkConstSharedPtr link = model->getLink(tip);
    if (!link) throw SetupError(where_ + ": no tip link '" + tip + "'");
    while (link->name != root) {
      const urdf::JointConstSharedPtr j = link->parent_joint;
      if (!j) throw SetupError(where_ + ": tip '" + tip + "' is not below root '" + root + "'");
      chain.insert(j->name);
      link = model->getLink(j->parent_link_name);
    }
    return chain;
  }

  void body(const urdf::Link& link, const std::string& indent, const Eigen::Isometry3d* base,
            const urdf::Joint* joint) {
    const std::string name = arm_item_name(arm_name_, link.name);
    out_ << indent << "<body name=\"" << escape(name) << "\" "
         << (base != nullptr ? pose_attrs(*base)
                             : pose_attrs(joint->parent_to_joint_origin_transform))
         << ">\n";
    const std::string in = indent + "  ";
    if (joint != nullptr && joint->type != urdf::Joint::FIXED) joint_element(*joint, in);
    if (link.inertial && link.inertial->mass > 0.0) inertial(*link.inertial, in);
    const auto it = shapes_.find(link.name);
    if (it != shapes_.end()) {
      for (std::size_t i = 0; i < it->second.size(); ++i) {
        out_ << in << "<geom name=\"" << escape(name + "/" + std::to_string(i)) << "\" "
             << solid_attrs(*it->second[i], where_ + ": link '" + link.name + "'") << " contype=\""
             << collision_bits::arm_type(arm_index_) << "\" conaffinity=\""
             << collision_bits::kArmAffinity << "\" rgba=\"0.55 0.6 0.68 1\"/>\n";
      }
    }
    for (const urdf::JointSharedPtr& child_joint : link.child_joints) {
      const urdf::LinkConstSharedPtr child = link_by_name(link, child_joint->child_link_name);
      body(*child, in, nullptr, child_joint.get());
      exclude(link.name, child->name);
    }
    out_ << indent << "</body>\n";
  }

  static urdf::LinkConstSharedPtr link_by_name(const urdf::Link& parent, const std::string& name) {
    for (const urdf::LinkSharedPtr& c : parent.child_links) {
      if (c->name == name) return c;
    }
    return nullptr;
  }

  void joint_element(const urdf::Joint& j, const std::string& in) {
    const std::string where = where_ + ": joint '" + j.name + "'";
    if (!chain_.count(j.name)) {
      throw SetupError(where + ": movable joint off the chain from root to tip");
    }
    const char* type = nullptr;
    bool limited = false;
    switch (j.type) {
      case urdf::Joint::REVOLUTE:
        type = "hinge";
        limited = true;
        break;
      case urdf::Joint::CONTINUOUS:
        type = "hinge";
        break;
      case urdf::Joint::PRISMATIC:
        type = "slide";
        limited = true;
        break;
      default:
        throw SetupError(where + ": only revolute, continuous, prismatic and fixed joints");
    }
    const std::string name = arm_item_name(arm_name_, j.name);
    out_ << in << "<joint name=\"" << escape(name) << "\" type=\"" << type << "\" axis=\""
         << num(j.axis.x) << " " << num(j.axis.y) << " " << num(j.axis.z) << "\"";
    if (limited) {
      if (!j.limits || !(j.limits->lower < j.limits->upper)) {
        throw SetupError(where + ": needs position limits lower < upper");
      }
      out_ << " limited=\"true\" range=\"" << num(j.limits->lower) << " " << num(j.limits->upper)
           << "\"";
    } else {
      out_ << " limited=\"false\"";
    }
    if (opt_.plant) {
      const double damping = (j.dynamics ? j.dynamics->damping : 0.0) + sc_.sim.joint_damping;
      const double friction = (j.dynamics ? j.dynamics->friction : 0.0) + sc_.sim.joint_friction;
      out_ << " damping=\"" << num(damping) << "\" frictionloss=\"" << num(friction) << "\"";
    }
    out_ << "/>\n";
    servo(name, j.limits ? j.limits->effort : 0.0, where);
  }

  // The joint servo: force = ctrl - kp q - kd qd, clamped to the effort limit, where the sim puts
  // the feed-forward and kp q_ref + kd qd_ref into ctrl (JointServo). As a bias of the actuator
  // the damping is integrated implicitly: stable on the wrists' small inertia at 1 kHz, as the
  // drive's own fast inner loop is.
  void servo(const std::string& name, double effort, const std::string& where) {
    const std::vector<double>& kp = sc_.sim.servo_stiffness;
    const std::vector<double>& kd = sc_.sim.servo_damping;
    if (joint_index_ >= static_cast<int>(std::min(kp.size(), kd.size()))) {
      throw SetupError(where + ": sim.servo_stiffness and sim.servo_damping give " +
                       std::to_string(std::min(kp.size(), kd.size())) +
                       " joints, the arm has more");
    }
    const std::size_t i = static_cast<std::size_t>(joint_index_++);
    actuators_ << "    <general name=\"" << escape(name) << "\" joint=\"" << escape(name)
               << "\" gainprm=\"1\" biastype=\"affine\" biasprm=\"0 " << num(-kp[i]) << " "
               << num(-kd[i]) << "\" ctrllimited=\"false\"";
    if (effort > 0.0) {
      actuators_ << " forcelimited=\"true\" forcerange=\"" << num(-effort) << " " << num(effort)
                 << "\"";
    }
    actuators_ << "/>\n";
  }

  void inertial(const urdf::Inertial& i, const std::string& in) {
    const double s = opt_.plant ? sc_.sim.mass_scale : 1.0;
    // fullinertia is itself an orientation specifier: rotate the tensor into the link frame.
    double x = 0, y = 0, z = 0, w = 1;
    i.origin.rotation.getQuaternion(x, y, z, w);
    const Eigen::Matrix3d r = Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
    Eigen::Matrix3d t;
    t << i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz;
    const Eigen::Matrix3d b = s * r * t * r.transpose();
    out_ << in << "<inertial pos=\"" << num(i.origin.position.x) << " " << num(i.origin.position.y)
         << " " << num(i.origin.position.z) << "\" mass=\"" << num(s * i.mass)
         << "\" fullinertia=\"" << num(b(0, 0)) << " " << num(b(1, 1)) << " " << num(b(2, 2)) << " "
         << num(b(0, 1)) << " " << num(b(0, 2)) << " " << num(b(1, 2)) << "\"/>\n";
  }

  void exclude(const std::string& l1, const std::string& l2) {
    excludes_ << "    <exclude body1=\"" << escape(arm_item_name(arm_name_, l1)) << "\" body2=\""
              << escape(arm_item_name(arm_name_, l2)) << "\"/>\n";
  }

  const config::Scenario& sc_;
  const MjcfOptions& opt_;
  std::ostringstream out_, excludes_, actuators_;
  std::string where_, arm_name_;
  int arm_index_ = 0;
  int joint_index_ = 0;  // movable joints of the arm so far: the servo gains' index
  std::set<std::string> chain_;
  std::map<std::string, std::vector<const Shape*>> shapes_;
};

}  // namespace

std::string arm_item_name(const std::string& arm, const std::string& urdf_name) {
  return arm + "/" + urdf_name;
}

std::string obstacle_slot_name(int slot) {
  return "obstacle_slot/" + std::to_string(slot);
}

std::string obstacle_set_body_name(int set) {
  return kObstacleSetPrefix + std::to_string(set);
}

std::string obstacle_set_slot_name(int set, int element) {
  return protocol::obstacle_set_name(set, element);
}

std::string build_mjcf(const config::Scenario& scenario, const MjcfOptions& options) {
  return Builder(scenario, options).build();
}

}  // namespace ikinqp::sim
