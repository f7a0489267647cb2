// The physics fingerprint: stable for the same scene, changed by every value of the physics table
// and the scene, each to a fingerprint of its own.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "sim/fingerprint.hpp"
#include "sim/world.hpp"

namespace needlebench::sim {
namespace {

TEST(PhysicsFingerprint, StableAndHex) {
  const SceneSpec spec;
  const std::string f = physicsFingerprint(spec);
  EXPECT_EQ(f.size(), 16u);
  EXPECT_EQ(f.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_EQ(f, physicsFingerprint(SceneSpec{}));
  EXPECT_NE(physicsFingerprintText(spec).find(mj_versionString()), std::string::npos);
}

// Each value that sets the physics, changed by 10 %: the fingerprint must change, and every
// change gives a different fingerprint.
TEST(PhysicsFingerprint, EveryPhysicsValueReachesIt) {
  using Edit = std::function<void(SceneSpec&)>;
  std::vector<std::pair<std::string, Edit>> edits = {
      {"needle.radius", [](SceneSpec& s) { s.needle.shape.radius *= 1.1; }},
      {"needle.arc", [](SceneSpec& s) { s.needle.shape.arc *= 1.1; }},
      {"needle.wire_radius", [](SceneSpec& s) { s.needle.shape.wire_radius *= 1.1; }},
      {"needle.segments", [](SceneSpec& s) { s.needle.shape.segments += 2; }},
      {"material.density", [](SceneSpec& s) { s.needle.material.density *= 1.1; }},
      {"material.youngs_modulus", [](SceneSpec& s) { s.needle.material.youngs_modulus *= 1.1; }},
      {"material.bending_omega_dt",
       [](SceneSpec& s) { s.needle.material.bending_omega_dt *= 1.1; }},
      {"material.bending_damping_ratio",
       [](SceneSpec& s) { s.needle.material.bending_damping_ratio *= 1.1; }},
      {"grip.squeeze", [](SceneSpec& s) { s.grip.squeeze *= 1.1; }},
      {"grip.friction", [](SceneSpec& s) { s.grip.friction *= 1.1; }},
      {"grip.ridge_radius", [](SceneSpec& s) { s.grip.ridge_radius *= 1.1; }},
      {"grip.torsional_friction", [](SceneSpec& s) { s.grip.torsional_friction *= 1.1; }},
      {"grip.solref_steps", [](SceneSpec& s) { s.grip.solref_steps *= 1.1; }},
      {"grip.solimp", [](SceneSpec& s) { s.grip.solimp = 0.999; }},
      {"grip.impratio", [](SceneSpec& s) { s.grip.impratio *= 1.1; }},
      {"grip.contact_damping_ratio", [](SceneSpec& s) { s.grip.contact_damping_ratio *= 1.1; }},
      {"grip.jaw_speed", [](SceneSpec& s) { s.grip.jaw_speed *= 1.1; }},
      {"grip.nose_length", [](SceneSpec& s) { s.grip.nose_length *= 1.1; }},
      {"grip.nose_chamfer", [](SceneSpec& s) { s.grip.nose_chamfer *= 1.1; }},
      {"arm.blade_armature", [](SceneSpec& s) { s.arm.blade_armature *= 1.1; }},
      {"arm.blade_kp", [](SceneSpec& s) { s.arm.blade_kp *= 1.1; }},
      {"jaw.length", [](SceneSpec& s) { s.jaw.length *= 1.1; }},
      {"jaw.thickness", [](SceneSpec& s) { s.jaw.thickness *= 1.1; }},
      {"jaw.width", [](SceneSpec& s) { s.jaw.width *= 1.1; }},
      {"jaw.pad_start", [](SceneSpec& s) { s.jaw.pad_start *= 1.1; }},
      {"timestep", [](SceneSpec& s) { s.timestep *= 1.1; }},
      {"solver_iterations", [](SceneSpec& s) { s.solver_iterations += 10; }},
      {"solver_tolerance", [](SceneSpec& s) { s.solver_tolerance *= 1.1; }},
      {"rcm[0]", [](SceneSpec& s) { s.rcm[0].translation().x() += 0.001; }},
      {"rcm[1]", [](SceneSpec& s) { s.rcm[1].translation().z() += 0.001; }},
      {"workspace_centre", [](SceneSpec& s) { s.workspace_centre.y() += 0.001; }},
      {"table_height", [](SceneSpec& s) { s.table_height *= 1.1; }},
      {"endoscope_baseline", [](SceneSpec& s) { s.endoscope_baseline *= 1.1; }},
      {"endoscope_position", [](SceneSpec& s) { s.endoscope_position.z() += 0.001; }},
      {"endoscope_fovy_deg", [](SceneSpec& s) { s.endoscope_fovy_deg *= 1.1; }},
  };
  for (int i = 0; i < 6; ++i) {
    const std::string j = std::to_string(i);
    edits.push_back(
        {"arm.joint[" + j + "].armature", [i](SceneSpec& s) { s.arm.joint[i].armature *= 1.1; }});
    edits.push_back(
        {"arm.joint[" + j + "].damping", [i](SceneSpec& s) { s.arm.joint[i].damping *= 1.1; }});
    edits.push_back({"arm.joint[" + j + "].kp", [i](SceneSpec& s) { s.arm.joint[i].kp *= 1.1; }});
    edits.push_back({"arm.link_mass[" + j + "]", [i](SceneSpec& s) { s.arm.link_mass[i] *= 1.1; }});
    edits.push_back(
        {"arm.link_inertia[" + j + "]", [i](SceneSpec& s) { s.arm.link_inertia[i] *= 1.1; }});
  }
  const std::string base = physicsFingerprint(SceneSpec{});
  std::set<std::string> seen{base};
  for (const auto& [name, edit] : edits) {
    SceneSpec spec;
    edit(spec);
    const std::string f = physicsFingerprint(spec);
    EXPECT_NE(f, base) << name << " does not reach the fingerprint";
    EXPECT_TRUE(seen.insert(f).second) << name << " gives a fingerprint seen before";
  }
}

// The default scene's fingerprint as recorded in results (experiments/paper.yaml's conditions):
// a change of the default scene's MJCF shows here.
TEST(PhysicsFingerprint, DefaultSceneIsTheRecordedOne) {
  EXPECT_EQ(physicsFingerprint(SceneSpec{}), "b4d7df0d1a8a3a94");
}

// The tissue background writes another scene (texture, materials, lights) but sets no physics:
// the fingerprint is the default's, the compiled model has the same bodies, geoms and
// collision bits, and the needle dropped on the table and the arms' servos step bit-identically.
TEST(PhysicsFingerprint, TheBackgroundSetsNoPhysics) {
  SceneSpec tissue;
  tissue.background = Background::kTissue;
  EXPECT_NE(buildSceneXml(tissue), buildSceneXml(SceneSpec{}));
  EXPECT_EQ(physicsFingerprint(tissue), physicsFingerprint(SceneSpec{}));
  const auto a = std::make_shared<const SceneModel>(SceneSpec{});
  const auto b = std::make_shared<const SceneModel>(tissue);  // compiles without a warning
  const mjModel* ma = a->model();
  const mjModel* mb = b->model();
  ASSERT_EQ(ma->nq, mb->nq);
  ASSERT_EQ(ma->ngeom, mb->ngeom);
  EXPECT_EQ(ma->nlight, 1);
  EXPECT_EQ(mb->nlight, 1);
  EXPECT_EQ(mb->ntex, 1);
  for (int g = 0; g < ma->ngeom; ++g) {
    EXPECT_EQ(ma->geom_contype[g], mb->geom_contype[g]) << g;
    EXPECT_EQ(ma->geom_conaffinity[g], mb->geom_conaffinity[g]) << g;
  }
  World wa(a), wb(b);
  for (World* w : {&wa, &wb}) {
    geometry::Pose drop = w->needlePose();
    drop.translation().z() = -0.05;  // 1 cm above the table, falling
    w->setNeedlePose(drop);
    robot::JointVector q = robot::JointVector::Zero();
    q(0) = 0.1;
    w->setArmJoints(0, q);
    w->forward();
    w->step(300);
  }
  EXPECT_EQ(std::memcmp(wa.data()->qpos, wb.data()->qpos, sizeof(mjtNum) * ma->nq), 0);
  EXPECT_EQ(std::memcmp(wa.data()->qvel, wb.data()->qvel, sizeof(mjtNum) * ma->nv), 0);
  EXPECT_EQ(wa.data()->ncon, wb.data()->ncon);
}

// The texture is what its comment says: a square of RGB bytes, pinkish red on average, mottled
// (not flat) and smooth at the texel scale (neighbours differ far less than the mottle does).
TEST(TissueTexture, IsAPinkishRedMottle) {
  constexpr int kSize = 1024;  // the scene's
  const std::string t = tissueTexture(kSize);
  ASSERT_EQ(t.size(), 8u + 3u * kSize * kSize);
  std::int32_t w = 0, h = 0;
  std::memcpy(&w, t.data(), 4);
  std::memcpy(&h, t.data() + 4, 4);
  EXPECT_EQ(w, kSize);
  EXPECT_EQ(h, kSize);
  const auto px = [&](int row, int col, int ch) {
    return static_cast<double>(static_cast<unsigned char>(t[8 + 3 * (row * kSize + col) + ch]));
  };
  double mean[3] = {0, 0, 0}, sq = 0.0, step = 0.0;
  for (int r = 0; r < kSize; ++r) {
    for (int c = 0; c < kSize; ++c) {
      for (int ch = 0; ch < 3; ++ch) mean[ch] += px(r, c, ch) / (kSize * kSize);
      sq += px(r, c, 0) * px(r, c, 0) / (kSize * kSize);
      if (c > 0) step += std::abs(px(r, c, 0) - px(r, c - 1, 0)) / (kSize * (kSize - 1));
    }
  }
  const double sigma = std::sqrt(sq - mean[0] * mean[0]);
  // Measured: mean RGB (172, 74, 69), red's sigma 27.5, mean step between neighbours 6.4.
  EXPECT_GT(mean[0], 130.0);
  EXPECT_GT(mean[0], 1.8 * mean[1]);
  EXPECT_GT(mean[0], 1.8 * mean[2]);
  EXPECT_GT(sigma, 12.0);
  EXPECT_LT(step, 0.5 * sigma);
}

}  // namespace
}  // namespace needlebench::sim
