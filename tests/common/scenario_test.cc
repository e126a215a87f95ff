#include "ikinqp_common/scenario.h"

#include <gtest/gtest.h>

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
  expect_refused(variant("  xi: 100", "  xi: fast"), {"controller.xi", "expected a number", "fast"});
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
  expect_refused(variant("?ttl=0", "?ttl=1"), {"lcm.url", "ttl=0"});
}

}  // namespace
}  // namespace ikinqp::config
