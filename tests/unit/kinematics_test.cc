// Kinematics against MuJoCo's own (the oracle): MuJoCo loads the Gen3 URDF itself, so the URDF
// parse, the frame composition and the Jacobians are computed independently of ikinqp.
#include "ikinqp/kinematics.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

namespace ikinqp {
namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string gen3_urdf() {
  return read_file(std::string(IKINQP_SOURCE_DIR) + "/config/gen3/gen3.urdf");
}

// A world pose away from the identity, to test that the base transform is applied.
Eigen::Isometry3d test_base_pose() {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(0.3, -0.2, 0.75);
  t.linear() = (Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()) *
                Eigen::AngleAxisd(-0.4, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return t;
}

// MuJoCo model of the same URDF file, static links kept as bodies.
class MujocoGen3 {
 public:
  MujocoGen3() {
    std::string urdf = gen3_urdf();
    const std::string tag = "<robot name=\"gen3\">";
    const auto at = urdf.find(tag);
    if (at == std::string::npos) throw std::runtime_error("unexpected gen3.urdf header");
    urdf.insert(at + tag.size(),
                "<mujoco><compiler fusestatic=\"false\" discardvisual=\"false\"/></mujoco>");
    const std::string path = std::string(IKINQP_BINARY_DIR) + "/kinematics_test_gen3.urdf";
    std::ofstream(path) << urdf;
    std::array<char, 1000> error{};
    model_ = mj_loadXML(path.c_str(), nullptr, error.data(), static_cast<int>(error.size()));
    if (!model_) throw std::runtime_error(std::string("MuJoCo: ") + error.data());
    data_ = mj_makeData(model_);
    std::remove(path.c_str());
  }
  ~MujocoGen3() {
    mj_deleteData(data_);
    mj_deleteModel(model_);
  }
  MujocoGen3(const MujocoGen3&) = delete;
  MujocoGen3& operator=(const MujocoGen3&) = delete;

  mjModel* m() { return model_; }
  mjData* d() { return data_; }

  void set_base(const Eigen::Isometry3d& base) {
    const int b = body("base_link");
    const Eigen::Quaterniond quat(base.linear());
    for (int i = 0; i < 3; ++i) model_->body_pos[3 * b + i] = base.translation()[i];
    model_->body_quat[4 * b + 0] = quat.w();
    model_->body_quat[4 * b + 1] = quat.x();
    model_->body_quat[4 * b + 2] = quat.y();
    model_->body_quat[4 * b + 3] = quat.z();
  }
  int body(const std::string& name) {
    const int id = mj_name2id(model_, mjOBJ_BODY, name.c_str());
    if (id < 0) throw std::runtime_error("MuJoCo has no body " + name);
    return id;
  }
  int joint(const std::string& name) {
    const int id = mj_name2id(model_, mjOBJ_JOINT, name.c_str());
    if (id < 0) throw std::runtime_error("MuJoCo has no joint " + name);
    return id;
  }

 private:
  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
};

Eigen::VectorXd random_q(const ArmModel& arm, std::mt19937& rng) {
  Eigen::VectorXd q(arm.dof());
  for (int j = 0; j < arm.dof(); ++j) {
    const JointInfo& info = arm.joint(j);
    const double lo = info.continuous ? -2.0 * std::numbers::pi : info.q_min;
    const double hi = info.continuous ? 2.0 * std::numbers::pi : info.q_max;
    q[j] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

TEST(ArmModel, Gen3Structure) {
  const ArmModel arm = ArmModel::from_urdf(gen3_urdf(), "base_link", "EndEffector_Link");
  EXPECT_EQ(arm.dof(), 7);
  EXPECT_EQ(arm.num_links(), 9);
  EXPECT_EQ(arm.link_name(arm.tip_link()), "EndEffector_Link");
  EXPECT_EQ(arm.link_index("Bracelet_Link"), 7);
  EXPECT_EQ(arm.link_index("nope"), -1);
  EXPECT_EQ(arm.link(arm.tip_link()).joint, -1);  // fixed joint folded
  EXPECT_EQ(arm.link_depth(arm.tip_link()), 7);
  for (int j : {0, 2, 4, 6}) {
    EXPECT_TRUE(arm.joint(j).continuous) << j;
    EXPECT_TRUE(std::isinf(arm.q_max()[j]));
  }
  EXPECT_DOUBLE_EQ(arm.q_min()[1], -2.41);
  EXPECT_DOUBLE_EQ(arm.q_max()[3], 2.66);
  EXPECT_DOUBLE_EQ(arm.q_max()[5], 2.23);
  EXPECT_DOUBLE_EQ(arm.velocity_limit()[0], 1.3963);
  EXPECT_DOUBLE_EQ(arm.velocity_limit()[6], 1.2218);
  EXPECT_DOUBLE_EQ(arm.effort_limit()[3], 39.0);
  EXPECT_DOUBLE_EQ(arm.effort_limit()[4], 9.0);
  EXPECT_EQ(arm.joint(1).type, JointType::kRevolute);
  EXPECT_EQ(arm.joint(0).type, JointType::kContinuous);
  // A sub-chain with a non-root start.
  const ArmModel sub = ArmModel::from_urdf(gen3_urdf(), "HalfArm1_Link", "ForeArm_Link");
  EXPECT_EQ(sub.dof(), 2);
}

// A continuous joint moves the short way, to the same angle modulo a turn; any other joint by
// the plain difference.
TEST(JointMove, ContinuousJointsTurnTheShortWay) {
  JointInfo continuous;
  continuous.continuous = true;
  JointInfo revolute;
  for (const double from : {-7.0, -0.3, 0.0, 2.9, 12.5}) {
    for (const double move : {-3.1, -1.0, 0.0, 0.4, 3.1}) {
      for (const double turns : {-3.0, -1.0, 0.0, 2.0}) {
        const double to = from + move + 2.0 * M_PI * turns;
        EXPECT_NEAR(joint_move(continuous, from, to), move, 1e-12);
        EXPECT_EQ(joint_move(revolute, from, to), to - from);
        EXPECT_NEAR(nearest_equivalent(continuous, from, to), from + move, 1e-12);
        EXPECT_EQ(nearest_equivalent(revolute, from, to), to);
      }
    }
  }
}

TEST(ArmModel, SetupErrorsSayWhat) {
  const std::string urdf = gen3_urdf();
  try {
    ArmModel::from_urdf(urdf, "base_link", "Gripper_Link");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("Gripper_Link"), std::string::npos);
  }
  try {  // reversed: the tip is above the root
    ArmModel::from_urdf(urdf, "ForeArm_Link", "base_link");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no chain"), std::string::npos);
  }
  EXPECT_THROW(ArmModel::from_urdf("<robot><link", "a", "b"), std::runtime_error);
}

TEST(ArmModel, PrismaticAndFixedBranch) {
  // A small synthetic chain: prismatic, fixed, revolute, plus a fixed side link; checked by
  // hand-composed transforms.
  const std::string urdf = R"(<robot name="t">
    <link name="a"/><link name="b"/><link name="c"/><link name="d"/><link name="side"/>
    <joint name="p" type="prismatic"><parent link="a"/><child link="b"/>
      <origin xyz="1 0 0" rpy="0 0 0"/><axis xyz="0 0 2"/>
      <limit lower="-0.5" upper="0.5" effort="10" velocity="0.2"/></joint>
    <joint name="f" type="fixed"><parent link="b"/><child link="c"/>
      <origin xyz="0 1 0" rpy="0 0 1.5707963267948966"/></joint>
    <joint name="r" type="revolute"><parent link="c"/><child link="d"/>
      <origin xyz="0 0 1" rpy="0 0 0"/><axis xyz="1 0 0"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    <joint name="s" type="fixed"><parent link="b"/><child link="side"/>
      <origin xyz="0 0 -1" rpy="0 0 0"/></joint>
  </robot>)";
  const ArmModel arm = ArmModel::from_urdf(urdf, "a", "d");
  ASSERT_EQ(arm.dof(), 2);
  EXPECT_EQ(arm.joint(0).type, JointType::kPrismatic);
  EXPECT_TRUE(arm.joint(0).axis.isApprox(Eigen::Vector3d::UnitZ()));
  ASSERT_GE(arm.link_index("side"), 0);
  ArmData data(arm);
  const Eigen::Vector2d q(0.3, 0.5);
  forward_kinematics(arm, q, data);
  // d: origin (1, 1, 0.3 + 1); frame rotated by pi/2 about z then q1 about x.
  EXPECT_TRUE(data.link_pose[static_cast<std::size_t>(arm.link_index("d"))].translation().isApprox(
      Eigen::Vector3d(1, 1, 1.3), 1e-14));
  EXPECT_TRUE(
      data.link_pose[static_cast<std::size_t>(arm.link_index("side"))].translation().isApprox(
          Eigen::Vector3d(1, 0, -0.7), 1e-14));
  const Eigen::Matrix3d rd = (Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()) *
                              Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()))
                                 .toRotationMatrix();
  EXPECT_TRUE(
      data.link_pose[static_cast<std::size_t>(arm.link_index("d"))].linear().isApprox(rd, 1e-14));
  // Jacobian of the tip origin: prismatic column = z, revolute column = axis x (world y) cross 0.
  Eigen::Matrix<double, 6, 2> jac;
  tip_jacobian(arm, data, jac);
  Eigen::Matrix<double, 6, 2> expected = Eigen::Matrix<double, 6, 2>::Zero();
  expected(2, 0) = 1.0;
  expected(4, 1) = 1.0;  // revolute axis world = Rz(pi/2) x = y
  EXPECT_TRUE(jac.isApprox(expected, 1e-14)) << jac;
}

class KinematicsVsMujoco : public ::testing::Test {
 protected:
  KinematicsVsMujoco()
      : arm_(ArmModel::from_urdf(gen3_urdf(), "base_link", "EndEffector_Link", test_base_pose())),
        data_(arm_) {
    mj_.set_base(test_base_pose());
    for (int j = 0; j < arm_.dof(); ++j) {
      const int id = mj_.joint(arm_.joint(j).name);
      qpos_[static_cast<std::size_t>(j)] = mj_.m()->jnt_qposadr[id];
      dof_[static_cast<std::size_t>(j)] = mj_.m()->jnt_dofadr[id];
    }
  }
  MujocoGen3 mj_;
  ArmModel arm_;
  ArmData data_;
  std::array<int, 7> qpos_{};
  std::array<int, 7> dof_{};
};

TEST_F(KinematicsVsMujoco, FramesAndJacobiansMatchOnRandomConfigurations) {
  ASSERT_EQ(mj_.m()->nv, 7);
  std::mt19937 rng(20240603);
  const int nv = mj_.m()->nv;
  std::vector<mjtNum> jacp(static_cast<std::size_t>(3 * nv)),
      jacr(static_cast<std::size_t>(3 * nv));
  Eigen::MatrixXd jac(6, 7), jp(3, 7);
  double worst_pos = 0, worst_rot = 0, worst_jac = 0;
  for (int trial = 0; trial < 1500; ++trial) {
    const Eigen::VectorXd q = random_q(arm_, rng);
    for (int j = 0; j < 7; ++j) mj_.d()->qpos[qpos_[static_cast<std::size_t>(j)]] = q[j];
    mj_forward(mj_.m(), mj_.d());
    forward_kinematics(arm_, q, data_);
    compute_link_jacobians(arm_, data_);
    for (int l = 0; l < arm_.num_links(); ++l) {
      const int b = mj_.body(arm_.link_name(l));
      const Eigen::Isometry3d& t = data_.link_pose[static_cast<std::size_t>(l)];
      const Eigen::Map<const Eigen::Vector3d> xpos(mj_.d()->xpos + 3 * b);
      const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> xmat(mj_.d()->xmat +
                                                                                9 * b);
      worst_pos = std::max(worst_pos, (t.translation() - xpos).norm());
      worst_rot = std::max(worst_rot, (t.linear() - xmat).cwiseAbs().maxCoeff());

      mj_jacBody(mj_.m(), mj_.d(), jacp.data(), jacr.data(), b);
      frame_jacobian(arm_, data_, l, jac);
      // A random point rigidly attached to the link, for the point Jacobian.
      const Eigen::Vector3d p = t * Eigen::Vector3d::Random() * 0.2;
      std::vector<mjtNum> jpp(static_cast<std::size_t>(3 * nv));
      mj_jac(mj_.m(), mj_.d(), jpp.data(), nullptr, p.data(), b);
      point_jacobian(arm_, data_, l, p, jp);
      // Along a random direction, against MuJoCo's point Jacobian (added twice: once with
      // sign 2 onto a row holding -1 per joint, so the sum is 2 d'J - 1).
      const Eigen::Vector3d dir = Eigen::Vector3d::Random();
      Eigen::RowVectorXd along = Eigen::RowVectorXd::Constant(7, -1.0);
      add_directional_jacobian(arm_, data_, l, p, dir, 2.0, along);
      for (int j = 0; j < 7; ++j) {
        const auto c = static_cast<std::size_t>(dof_[static_cast<std::size_t>(j)]);
        double mj_along = 0.0;
        for (int r = 0; r < 3; ++r) mj_along += dir[r] * jpp[static_cast<std::size_t>(r * nv) + c];
        worst_jac = std::max(worst_jac, std::abs(along[j] - (2.0 * mj_along - 1.0)));
        for (int r = 0; r < 3; ++r) {
          const auto rr = static_cast<std::size_t>(r * nv);
          worst_jac = std::max(worst_jac, std::abs(jac(r, j) - jacp[rr + c]));
          worst_jac = std::max(worst_jac, std::abs(jac(r + 3, j) - jacr[rr + c]));
          worst_jac = std::max(worst_jac, std::abs(jp(r, j) - jpp[rr + c]));
          worst_jac = std::max(
              worst_jac,
              std::abs(data_.link_jacobian[static_cast<std::size_t>(l)](r, j) - jacp[rr + c]));
        }
      }
    }
    EXPECT_TRUE(
        tip_pose(arm_, data_).isApprox(data_.link_pose[static_cast<std::size_t>(arm_.tip_link())]));
  }
  EXPECT_LT(worst_pos, 1e-9);
  EXPECT_LT(worst_rot, 1e-9);
  EXPECT_LT(worst_jac, 1e-9);
  std::printf("worst |dp| %.2e  |dR| %.2e  |dJ| %.2e\n", worst_pos, worst_rot, worst_jac);
}

}  // namespace
}  // namespace ikinqp
