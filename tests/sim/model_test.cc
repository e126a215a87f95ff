// The generated MuJoCo model against the URDF, collision file and scenario it comes from.
#include <gtest/gtest.h>

#include <cmath>

#include "arm_layout.h"
#include "mjcf_builder.h"
#include "mujoco_model.h"
#include "setup_error.h"
#include "sim_test_util.h"

namespace ikinqp::sim {
namespace {

using testing::scenario;

TEST(Model, OneModelForAllArmsPrefixedByName) {
  const config::Scenario sc = scenario("scenario3_two_arms");
  ModelPtr m = compile_mjcf(build_mjcf(sc, {}), sc.path);
  EXPECT_EQ(m->nv, 14);
  EXPECT_EQ(m->nu, 14);
  EXPECT_EQ(m->nmocap, 16);
  for (const char* arm : {"left", "right"}) {
    EXPECT_GE(mj_name2id(m.get(), mjOBJ_BODY, arm_item_name(arm, "Bracelet_Link").c_str()), 0);
    EXPECT_GE(mj_name2id(m.get(), mjOBJ_JOINT, arm_item_name(arm, "Actuator7").c_str()), 0);
  }
  EXPECT_GE(mj_name2id(m.get(), mjOBJ_GEOM, "world/beam"), 0);
  const std::vector<ArmLayout> layouts = arm_layouts(*m, sc);
  ASSERT_EQ(layouts.size(), 2u);
  EXPECT_EQ(layouts[1].joints.front(), "Actuator1");
  EXPECT_EQ(layouts[1].joints.back(), "Actuator7");
  // Effort limits from the URDF: 39 N m on joints 1-4, 9 N m on 5-7.
  EXPECT_DOUBLE_EQ(layouts[0].effort[0], 39.0);
  EXPECT_DOUBLE_EQ(layouts[0].effort[6], 9.0);
}

// The joint servo: Menagerie's Gen3 gains as the actuators' affine bias (-kp q - kd qd), its
// force clamped to the URDF effort limit, its damping integrated implicitly.
TEST(Model, ServoGainsFromTheScenarioAndEffortLimitsFromTheUrdf) {
  config::Scenario sc = scenario("scenario1_floor");
  ModelPtr m = compile_mjcf(build_mjcf(sc, {}), sc.path);
  EXPECT_EQ(m->opt.integrator, mjINT_IMPLICIT);
  const std::vector<ArmLayout> layouts = arm_layouts(*m, sc);
  const double kp[] = {2000, 2000, 2000, 2000, 500, 500, 500};
  const double kd[] = {100, 100, 100, 100, 50, 50, 50};
  for (int j = 0; j < 7; ++j) {
    const int a = layouts[0].actuator[static_cast<std::size_t>(j)];
    EXPECT_EQ(m->actuator_biastype[a], mjBIAS_AFFINE);
    EXPECT_DOUBLE_EQ(m->actuator_gainprm[mjNGAIN * a], 1.0);
    EXPECT_DOUBLE_EQ(m->actuator_biasprm[mjNBIAS * a + 1], -kp[j]) << "joint " << j + 1;
    EXPECT_DOUBLE_EQ(m->actuator_biasprm[mjNBIAS * a + 2], -kd[j]) << "joint " << j + 1;
    EXPECT_TRUE(m->actuator_forcelimited[a]);
    EXPECT_DOUBLE_EQ(m->actuator_forcerange[2 * a + 1], j < 4 ? 39.0 : 9.0);
    EXPECT_FALSE(m->actuator_ctrllimited[a]);
  }
  sc.sim.servo_stiffness.resize(6);
  EXPECT_THROW(build_mjcf(sc, {}), SetupError);  // fewer gains than joints
}

TEST(Model, BasesAtScenarioPoseAndJointsFromUrdf) {
  const config::Scenario sc = scenario("scenario3_two_arms");
  ModelPtr m = compile_mjcf(build_mjcf(sc, {}), sc.path);
  DataPtr d = make_data(*m);
  mj_forward(m.get(), d.get());
  const int base = mj_name2id(m.get(), mjOBJ_BODY, "right/base_link");
  EXPECT_NEAR(d->xpos[3 * base + 1], -0.2, 1e-12);
  // Shoulder 0.15643 m above the base, at q = 0.
  const int shoulder = mj_name2id(m.get(), mjOBJ_BODY, "right/Shoulder_Link");
  EXPECT_NEAR(d->xpos[3 * shoulder + 2], 0.15643, 1e-12);
  const int j2 = mj_name2id(m.get(), mjOBJ_JOINT, "right/Actuator2");
  EXPECT_TRUE(m->jnt_limited[j2]);
  EXPECT_DOUBLE_EQ(m->jnt_range[2 * j2 + 1], 2.41);
  const int j1 = mj_name2id(m.get(), mjOBJ_JOINT, "right/Actuator1");
  EXPECT_FALSE(m->jnt_limited[j1]);  // continuous
}

TEST(Model, MismatchScalesThePlantOnly) {
  const config::Scenario sc = scenario("scenario1_floor");
  ModelPtr plant = compile_mjcf(build_mjcf(sc, {}), "plant");
  MjcfOptions nominal_options;
  nominal_options.plant = false;
  ModelPtr nominal = compile_mjcf(build_mjcf(sc, nominal_options), "nominal");
  const int b = mj_name2id(plant.get(), mjOBJ_BODY, "arm/ForeArm_Link");
  const int bn = mj_name2id(nominal.get(), mjOBJ_BODY, "arm/ForeArm_Link");
  EXPECT_NEAR(nominal->body_mass[bn], 0.9302, 1e-12);
  EXPECT_NEAR(plant->body_mass[b], sc.sim.mass_scale * 0.9302, 1e-12);
  EXPECT_NEAR(plant->body_inertia[3 * b], sc.sim.mass_scale * nominal->body_inertia[3 * bn], 1e-12);
  EXPECT_DOUBLE_EQ(plant->dof_frictionloss[0], sc.sim.joint_friction);
  EXPECT_DOUBLE_EQ(plant->dof_damping[0], sc.sim.joint_damping);
  EXPECT_DOUBLE_EQ(nominal->dof_frictionloss[0], 0.0);
  EXPECT_EQ(nominal->ngeom, plant->ngeom - 1 - 16);  // no floor, no obstacle slots
}

TEST(Model, ArmGeomsAreTheCollisionCapsules) {
  const config::Scenario sc = scenario("scenario1_floor");
  ModelPtr m = compile_mjcf(build_mjcf(sc, {}), sc.path);
  const int g = mj_name2id(m.get(), mjOBJ_GEOM, "arm/HalfArm1_Link/0");
  ASSERT_GE(g, 0);
  EXPECT_EQ(m->geom_type[g], mjGEOM_CAPSULE);
  EXPECT_DOUBLE_EQ(m->geom_size[3 * g], 0.06);
  EXPECT_NEAR(m->geom_size[3 * g + 1], 0.5 * std::hypot(0.21038, 0.006375), 1e-12);
  const int floor = mj_name2id(m.get(), mjOBJ_GEOM, "world/floor");
  EXPECT_EQ(m->geom_type[floor], mjGEOM_PLANE);
  // Parent-child pairs (8 joints incl. the fixed one) plus the collision file's exclusions.
  EXPECT_EQ(m->nexclude, 8 + static_cast<int>(sc.arms[0].collision.excluded.size()));
}

TEST(Model, CompileErrorNamesTheSource) {
  try {
    compile_mjcf("<mujoco><worldbody><geom type=\"nonsense\"/></worldbody></mujoco>", "test.xml");
    FAIL() << "no error";
  } catch (const SetupError& e) {
    EXPECT_NE(std::string(e.what()).find("test.xml: MuJoCo compile error"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace ikinqp::sim
