// The generated scene compiles, follows the naming contract, and its kinematics match the DH
// model exactly.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include "robot/psm_kinematics.hpp"
#include "sim/world.hpp"
#include "util/error.hpp"

namespace needlebench::sim {
namespace {

std::shared_ptr<const SceneModel> defaultScene() {
  static const auto scene = std::make_shared<const SceneModel>(SceneSpec{});
  return scene;
}

TEST(Scene, CompilesWithNamingContract) {
  const mjModel* m = defaultScene()->model();
  for (const char* arm : {"psm1_", "psm2_"}) {
    for (const char* j : {"outer_yaw", "outer_pitch", "outer_insertion", "outer_roll",
                          "outer_wrist_pitch", "outer_wrist_yaw", "jaw1", "jaw2"}) {
      EXPECT_GE(mj_name2id(m, mjOBJ_JOINT, (std::string(arm) + j).c_str()), 0) << arm << j;
    }
    EXPECT_GE(mj_name2id(m, mjOBJ_SITE, (std::string(arm) + "tool_tip").c_str()), 0);
    EXPECT_GE(mj_name2id(m, mjOBJ_BODY, (std::string(arm) + "rcm").c_str()), 0);
  }
  EXPECT_GE(mj_name2id(m, mjOBJ_CAMERA, "endo_left"), 0);
  EXPECT_GE(mj_name2id(m, mjOBJ_CAMERA, "endo_right"), 0);
  EXPECT_EQ(m->opt.timestep, 1e-3);
}

TEST(Scene, MjcfToolTipMatchesDhForwardKinematics) {
  World world(defaultScene());
  const robot::PsmKinematics kin;
  const auto& limits = kin.geometry().limits;
  std::mt19937_64 rng(7);
  double worst_pos = 0.0, worst_rot = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    for (int arm = 0; arm < kArms; ++arm) {
      robot::JointVector q;
      for (int i = 0; i < robot::kArmJoints; ++i) {
        std::uniform_real_distribution<double> u(limits[static_cast<std::size_t>(i)].lower,
                                                 limits[static_cast<std::size_t>(i)].upper);
        q(i) = u(rng);
      }
      world.setArmJoints(arm, q);
    }
    world.forward();
    for (int arm = 0; arm < kArms; ++arm) {
      const geometry::Pose expected = world.rcmPose(arm) * kin.forward(world.armJoints(arm));
      const auto err = geometry::poseError(expected, world.toolTipPose(arm));
      worst_pos = std::max(worst_pos, err.position);
      worst_rot = std::max(worst_rot, err.rotation);
    }
  }
  EXPECT_LT(worst_pos, 1e-6);
  EXPECT_LT(worst_rot, 1e-6);
  std::printf("MJCF tool tip vs DH FK: %.3e m, %.3e rad (worst of 400)\n", worst_pos, worst_rot);
}

TEST(Scene, RcmFrameIsDhBaseFrame) {
  World world(defaultScene());
  world.forward();
  for (int arm = 0; arm < kArms; ++arm) {
    const auto err = geometry::poseError(world.rcmPose(arm), world.scene().spec().rcm[arm]);
    EXPECT_LT(err.position, 1e-9);
    EXPECT_LT(err.rotation, 1e-9);
  }
}

TEST(Scene, CommittedModelFileIsTheGeneratedScene) {
  // models/dual_psm_scene.xml is what `needlebench model` writes; regenerate it after a change.
  const char* env = std::getenv("NB_SOURCE_DIR");
  const std::string path = std::string(env ? env : NB_SOURCE_DIR) + "/models/dual_psm_scene.xml";
  std::ifstream in(path);
  ASSERT_TRUE(in) << path;
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), buildSceneXml(SceneSpec{}))
      << "stale: run `needlebench model --out models/dual_psm_scene.xml`";
}

// The generated scene compiles with one constraint row and gets its sizes back (a faster compile):
// the same model as compiling its text as it is (SceneModel::fromFile), sizes, options and every
// array byte for byte, for the physics' needle and for the checker's coarse one.
TEST(Scene, CompilingWithOneConstraintRowGivesTheSameModel) {
  const SceneSpec spec;
  const SceneModel fast(spec);
  for (const NeedleGeometry geometry : {NeedleGeometry::kContact, NeedleGeometry::kCoarse}) {
    const std::string path = ::testing::TempDir() + "/scene_full_compile.xml";
    std::ofstream(path) << buildSceneXml(spec, geometry);
    const auto full = SceneModel::fromFile(path, spec);
    const mjModel* a = geometry == NeedleGeometry::kContact ? fast.model() : fast.checkModel();
    const mjModel* b = full->model();
    EXPECT_EQ(a->njmax, kConstraintRows);
    // The size fields run from nq to nbuffer, then the options, visual and statistics.
    const auto sizes = [](const mjModel* m) { return reinterpret_cast<const char*>(&m->nq); };
    const std::size_t size_bytes = reinterpret_cast<const char*>(&b->nbuffer + 1) - sizes(b);
    EXPECT_EQ(std::memcmp(sizes(a), sizes(b), size_bytes), 0);
    EXPECT_EQ(std::memcmp(&a->opt, &b->opt, sizeof(mjOption)), 0);
    EXPECT_EQ(std::memcmp(&a->vis, &b->vis, sizeof(mjVisual)), 0);
    EXPECT_EQ(std::memcmp(&a->stat, &b->stat, sizeof(mjStatistic)), 0);
    ASSERT_EQ(a->nbuffer, b->nbuffer);
    EXPECT_EQ(std::memcmp(a->buffer, b->buffer, static_cast<std::size_t>(a->nbuffer)), 0);
  }
}

TEST(Scene, MissingModelFileIsInputError) {
  EXPECT_THROW(SceneModel::fromFile("/nonexistent/scene.xml", SceneSpec{}), util::InputError);
}

}  // namespace
}  // namespace needlebench::sim
