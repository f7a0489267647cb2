// The physics fingerprint: stable for the same scene, changed by every value of the physics table
// and the scene, each to a fingerprint of its own.
#include <gtest/gtest.h>

#include <functional>
#include <set>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "sim/fingerprint.hpp"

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

}  // namespace
}  // namespace needlebench::sim
