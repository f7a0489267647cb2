// The dual-PSM scene as MJCF, generated from parameters (needle size and stiffness, arm
// placement), so that a configured needle gets a matching model. `needlebench model` writes the
// default scene to models/dual_psm_scene.xml, which mujoco-simulate opens.
#pragma once

#include <array>
#include <string>

#include "geometry/needle_arc.hpp"
#include "geometry/pose.hpp"

namespace needlebench::sim {

constexpr int kArms = 2;

// Elastic chain of capsules standing in for the steel needle. MuJoCo 2.2 springs are explicit,
// so the steel value E*I/L (about 1.6 N*m/rad for 16 segments) would need omega*dt << 1 with
// omega = sqrt(k/I) ~ 3e5 rad/s. We use a softer effective stiffness and joint armature to keep
// omega*dt ~ 0.2 at dt = 0.5 ms; damping is near-critical. Measured consequences are in the
// tests (tests/sim/needle_test.cpp) and README.
struct NeedleModel {
  geometry::NeedleShape shape;
  double density = 7850.0;         // kg/m^3, steel
  double bend_stiffness = 0.05;    // N*m/rad per joint (effective, see above)
  double bend_damping = 2.0e-4;    // N*m*s/rad, ~critical with the armature below
  double joint_armature = 2.0e-7;  // kg*m^2, stabilises the explicit spring
};

// Contact parameters that hold a thin wire between the jaws (design card, measured values).
struct GraspContact {
  double solref_timeconst = 0.002;  // s, ~4 dt
  double friction = 1.0;
};

// Large needle driver jaws, in the tool-tip frame: blades pivot on the yaw axis (x7) at the tip
// origin, extend along +z7 and open in the y7 direction.
struct JawGeometry {
  double length = 0.0095;     // m, pivot to jaw tip
  double thickness = 0.0008;  // m, blade thickness (y7)
  double width = 0.0022;      // m, blade width (x7)
};

struct SceneSpec {
  JawGeometry jaw;
  NeedleModel needle;
  GraspContact contact;
  double timestep = 5.0e-4;  // s
  // World poses of the two RCMs (DH base frames). Defaults: either side of the workspace,
  // 12 cm above it, shafts tilted toward it as on a dVRK cart.
  std::array<geometry::Pose, kArms> rcm;
  geometry::Vec3 workspace_centre{0.0, 0.0, 0.0};
  double table_height = -0.06;        // m, z of the table top, below the needle workspace
  double endoscope_baseline = 0.005;  // m
  geometry::Vec3 endoscope_position{0.0, -0.06, 0.12};  // midpoint of the stereo pair
  double endoscope_fovy_deg = 35.0;
  SceneSpec();
};

// World pose of the endoscope cameras (MuJoCo convention: looking along local -z, image y up).
geometry::Pose endoscopeCameraPose(const SceneSpec& spec, int side /*0 left, 1 right*/);

// Rest pose of needle segment i (body frame) in the needle frame; segment i starts at arc angle
// i * arc / segments, x along its chord.
geometry::Pose needleSegmentRestPose(const geometry::NeedleShape& shape, int segment);

// MJCF text of the complete scene.
std::string buildSceneXml(const SceneSpec& spec);

}  // namespace needlebench::sim
