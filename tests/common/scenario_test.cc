#include "ikinqp_common/scenario.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace ikinqp::config {
namespace {

namespace fs = std::filesystem;

const std::string kConfigDir = std::string(IKINQP_SOURCE_DIR) + "/config";

TEST(Scenario, LoadsEveryShippedScenario) {
  for (const char* name :
       {"scenario1_floor", "scenario2_sphere", "scenario3_two_arms", "four_arms"}) {
    const Scenario sc = load_scenario(kConfigDir + "/" + name + ".yaml");
    EXPECT_EQ(sc.name, name);
    ASSERT_FALSE(sc.arms.empty());
    for (const ArmConfig& arm : sc.arms) {
      EXPECT_EQ(arm.q_init.size(), 7u) << arm.name;
      EXPECT_EQ(arm.collision.shapes.size(), 8u) << arm.name;
      EXPECT_FALSE(arm.urdf_xml.empty());
    }
  }
}

TEST(Scenario, PaperScenariosHaveTheirGeometry) {
  const Scenario s2 = load_scenario(kConfigDir + "/scenario2_sphere.yaml");
  ASSERT_EQ(s2.environment.size(), 2u);
  EXPECT_EQ(s2.environment[1].shape.type, ShapeType::kSphere);
  EXPECT_TRUE(
      s2.environment[1].shape.pose.translation().isApprox(Eigen::Vector3d(-0.25, 0.2, 0.5)));
  EXPECT_DOUBLE_EQ(s2.environment[1].shape.radius, 0.1);
  const Scenario s3 = load_scenario(kConfigDir + "/scenario3_two_arms.yaml");
  ASSERT_EQ(s3.arms.size(), 2u);
  EXPECT_NEAR((s3.arms[0].base.translation() - s3.arms[1].base.translation()).norm(), 0.4, 1e-12);
}

TEST(Scenario, CapsuleFromToBecomesPoseAndHalfLength) {
  const Scenario sc = load_scenario(kConfigDir + "/scenario1_floor.yaml");
  const Shape& forearm = sc.arms[0].collision.shapes[4].shape;
  EXPECT_EQ(sc.arms[0].collision.shapes[4].link, "ForeArm_Link");
  const Eigen::Vector3d to(0, -0.20843, -0.006375);
  EXPECT_NEAR(2.0 * forearm.half_length, to.norm(), 1e-12);
  const Eigen::Vector3d end = forearm.pose * Eigen::Vector3d(0, 0, forearm.half_length);
  EXPECT_LT((end - to).norm(), 1e-12);
}

// Writes variants of scenario 1 into a scratch directory beside copies of the Gen3 files.
class BadScenario : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("ikinqp_scenario_test_" +
            std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_ / "gen3");
    fs::copy_file(kConfigDir + "/gen3/gen3.urdf", dir_ / "gen3/gen3.urdf",
                  fs::copy_options::overwrite_existing);
    fs::copy_file(kConfigDir + "/gen3/gen3_collision.yaml", dir_ / "gen3/gen3_collision.yaml",
                  fs::copy_options::overwrite_existing);
    std::ifstream in(kConfigDir + "/scenario1_floor.yaml");
    base_.assign(std::istreambuf_iterator<char>(in), {});
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  // Scenario 1 with `from` replaced by `to` (which must occur).
  std::string variant(const std::string& from, const std::string& to) {
    std::string text = base_;
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
    return write("scenario.yaml", text);
  }
  // The load fails and the message holds every one of `parts`.
  static void expect_refused(const std::string& path, std::initializer_list<std::string> parts) {
    try {
      load_scenario(path);
      ADD_FAILURE() << "accepted " << path;
    } catch (const ConfigError& e) {
      for (const std::string& p : parts) {
        EXPECT_NE(std::string(e.what()).find(p), std::string::npos)
            << "message '" << e.what() << "' lacks '" << p << "'";
      }
    }
  }

  fs::path dir_;
  std::string base_;
};

TEST_F(BadScenario, UnmodifiedCopyLoads) {
  EXPECT_NO_THROW(load_scenario(write("scenario.yaml", base_)));
}

TEST_F(BadScenario, UnknownKey) {
  expect_refused(variant("  d_buff: 0.02", "  d_bufff: 0.02"),
                 {"scenario.yaml", "controller.d_bufff", "unknown key"});
  expect_refused(variant("rate: 1000", "rate: 1000\nspeed: 3"), {"speed", "unknown key"});
}

TEST_F(BadScenario, MissingFile) {
  expect_refused(dir_ / "nope.yaml", {"nope.yaml", "no such file"});
  expect_refused(variant("gen3/gen3.urdf", "gen3/missing.urdf"),
                 {"arms[0].description", "cannot open", "missing.urdf"});
  expect_refused(variant("gen3/gen3_collision.yaml", "gen3/missing.yaml"),
                 {"arms[0].collision", "no such file"});
}

TEST_F(BadScenario, WrongType) {
  expect_refused(variant("  xi: 100", "  xi: fast"),
                 {"controller.xi", "expected a number", "fast"});
  expect_refused(variant("  radius: 0.9", "  radius: [0.9]"),
                 {"waypoints.radius", "expected a number"});
  expect_refused(variant("  profile: quintic", "  profile: cubic"),
                 {"controller.profile", "versine, quintic", "cubic"});
  expect_refused(variant("base: {position: [0, 0, 0]", "base: {position: [0, 0]"),
                 {"arms[0].base.position", "expected 3 numbers"});
}

TEST_F(BadScenario, NonFiniteNumber) {
  expect_refused(variant("  d_infl: 0.15", "  d_infl: .nan"), {"controller.d_infl", "finite"});
  expect_refused(variant("q_init: [0.0,", "q_init: [.inf,"), {"arms[0].q_init[0]", "finite"});
}

TEST_F(BadScenario, NegativeSize) {
  expect_refused(variant("  d_buff: 0.02", "  d_buff: -0.02"), {"controller.d_buff", ">= 0"});
  std::ifstream in(kConfigDir + "/gen3/gen3_collision.yaml");
  std::string collision(std::istreambuf_iterator<char>(in), {});
  collision.replace(collision.find("radius: 0.055"), 13, "radius: -0.055");
  write("gen3/gen3_collision.yaml", collision);
  expect_refused(write("scenario.yaml", base_),
                 {"gen3_collision.yaml", "links.ForeArm_Link[0].radius", "size > 0"});
}

TEST_F(BadScenario, DuplicateArmName) {
  const std::string arm = base_.substr(base_.find("  - name: arm"),
                                       base_.find("environment:") - base_.find("  - name: arm"));
  expect_refused(variant("environment:", arm + "environment:"),
                 {"arms[1].name", "duplicate arm name 'arm'"});
}

TEST_F(BadScenario, UnknownLink) {
  std::ifstream in(kConfigDir + "/gen3/gen3_collision.yaml");
  std::string collision(std::istreambuf_iterator<char>(in), {});
  collision.replace(collision.find("  - [base_link, HalfArm1_Link]"), 30,
                    "  - [base_link, Elbow_Link]");
  write("gen3/gen3_collision.yaml", collision);
  expect_refused(write("scenario.yaml", base_), {"exclude[0]", "unknown link 'Elbow_Link'"});
  expect_refused(variant("    q_init:", "    tip_link: Tool_Link\n    q_init:"),
                 {"arms[0].tip_link", "unknown link 'Tool_Link'"});
}

TEST_F(BadScenario, UnsafeLcmUrl) {
  expect_refused(variant("?ttl=0", "?ttl=1"), {"lcm.url", "ttl=1", "allow_remote"});
}

TEST_F(BadScenario, DuplicateKey) {
  expect_refused(variant("rate: 1000", "rate: 1000\nrate: 1e9"), {"rate", "duplicate key"});
}

TEST_F(BadScenario, JointCountIsTheUrdfChains) {
  const std::string q = "q_init: [0.0, 0.2618, 3.1416, -2.2689, 0.0, 0.9599, 1.5708]";
  expect_refused(variant(q, "q_init: [0.0, 0.2618, 3.1416, -2.2689, 0.0, 0.9599]"),
                 {"arms[0].q_init", "expected 7 values", "base_link..EndEffector_Link", "got 6"});
  expect_refused(variant(q, q + "\n    q_posture: [0, 0]"), {"arms[0].q_posture", "got 2"});
  expect_refused(variant(q, q + "\n    tip_link: base_link"),
                 {"arms[0].tip_link", "1 to 16 moving joints", "got 0"});
}

TEST_F(BadScenario, StartWithinTheJointLimits) {
  expect_refused(variant("q_init: [0.0, 0.2618,", "q_init: [0.0, 2.6,"),
                 {"arms[0].q_init[1]", "joint 'Actuator2' at 2.6 rad", "[-2.41, 2.41] rad"});
  // Continuous joints have no URDF limit: the loader's bound keeps q where dt steps still count.
  expect_refused(variant("0.9599, 1.5708]", "0.9599, 1e6]"),
                 {"arms[0].q_init[6]", "'Actuator7'", "continuous"});
}

TEST_F(BadScenario, StartPairsDoNotPenetrate) {
  expect_refused(
      variant("offset: 0}",
              "offset: 0}\n  - {name: ball, type: sphere, center: [0.3, "
              "0, 0.6], radius: 0.1}"),
      {"arms[0].q_init", "pair 'arm/ForeArm_Link|world/ball'", "m apart", "in penetration"});
  // The closest candidate pair of the shipped start is 0.072 m apart: within a d_buff of 0.08
  // the start is allowed (the controller climbs out of the buffer).
  EXPECT_NO_THROW(load_scenario(variant("  d_buff: 0.02", "  d_buff: 0.08")));
}

TEST_F(BadScenario, ParentChildAndExcludedPairsAreNotStartPairs) {
  // Neighbouring capsules meet at their joint and ForeArm/SphericalWrist2 (excluded) are always
  // within d_buff of each other: only the controller's candidate pairs count.
  EXPECT_NO_THROW(load_scenario(variant("  d_buff: 0.02", "  d_buff: 0.07")));
}

TEST_F(BadScenario, IntegersAreCheckedBeforeAnyCast) {
  expect_refused(
      variant("  profile: quintic", "  profile: quintic\n  obstacle_capacity: 4294967312"),
      {"controller.obstacle_capacity", "[0, 64]", "4294967312"});
  expect_refused(variant("rate: 1000", "rate: 1000\ndaemon: {sched_priority: 4294967346}"),
                 {"daemon.sched_priority", "SCHED_FIFO", "4294967346"});
  expect_refused(variant("  seed: 1", "  seed: -1"), {"waypoints.seed", "[0, "});
  expect_refused(variant("  profile: quintic", "  profile: quintic\n  qp_max_iterations: 1.5"),
                 {"controller.qp_max_iterations", "expected an integer", "'1.5'"});
}

TEST_F(BadScenario, RangesOfTheMachine) {
  expect_refused(variant("rate: 1000", "rate: 1e9"), {"rate", "[10, 10000] Hz"});
  expect_refused(variant("physics_rate: 1000", "physics_rate: 1e9"),
                 {"sim.physics_rate", "[1000, 20000] Hz", ">= rate"});
  expect_refused(variant("physics_rate: 1000", "physics_rate: 500"), {"sim.physics_rate"});
  const std::string cpus = std::to_string(sysconf(_SC_NPROCESSORS_CONF));
  expect_refused(variant("rate: 1000", "rate: 1000\ndaemon: {cpu: " + cpus + "}"),
                 {"daemon.cpu", cpus + " CPUs"});
}

TEST_F(BadScenario, SizesWithinTheWorkspace) {
  expect_refused(variant("offset: 0}", "offset: 1e308}"), {"environment[0].offset", "100"});
  expect_refused(variant("offset: 0}",
                         "offset: 0}\n  - {name: b, type: sphere, center: [0, 0, "
                         "50], radius: 1e308}"),
                 {"environment[1].radius", "(0, 100] m"});
}

TEST_F(BadScenario, AtMostTheProtocolsArms) {
  const std::string arm = base_.substr(base_.find("  - name: arm"),
                                       base_.find("environment:") - base_.find("  - name: arm"));
  std::string arms;
  for (int i = 0; i < 9; ++i) arms += arm;
  expect_refused(variant("environment:", arms + "environment:"), {"arms", "1 to 8 arms, got 10"});
}

TEST_F(BadScenario, ChannelsAreDistinctLcmNames) {
  expect_refused(variant("4194304\"", "4194304\"\n  channels: {state: X, command: X}"),
                 {"lcm.channels.command", "the same channel as lcm.channels.state"});
  expect_refused(variant("4194304\"", "4194304\"\n  channels: {status: \"S.*\"}"),
                 {"lcm.channels.status", "'S.*'"});
}

TEST_F(BadScenario, NotAUrdfIsOneLine) {
  try {
    load_scenario(variant("gen3/gen3.urdf", "gen3/gen3_collision.yaml"));
    ADD_FAILURE() << "accepted";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("arms[0].description"), std::string::npos) << what;
    EXPECT_NE(what.find("not a valid URDF"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace ikinqp::config
