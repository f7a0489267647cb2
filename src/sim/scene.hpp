// The dual-PSM scene as MJCF, generated from parameters (needle size and stiffness, arm
// placement), so that a configured needle gets a matching model. `needlebench model` writes the
// default scene to models/dual_psm_scene.xml, which mujoco-simulate opens.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "geometry/needle_arc.hpp"
#include "geometry/pose.hpp"
#include "sim/physics.hpp"

namespace needlebench::sim {

constexpr int kArms = 2;

// Elastic chain of capsules standing in for the steel needle; its last segment tapers to the
// point. Material and stability choices: sim/physics.hpp.
struct NeedleModel {
  geometry::NeedleShape shape;
  NeedleMaterial material;
};

// Bending stiffness per ball joint of the chain: E*I/L, I = pi d^4 / 64, L the segment chord
// (N*m/rad). 0.51 N*m/rad for the default 0.8 mm wire in 5 segments (1.02 in 10).
double jointStiffness(const NeedleModel& needle);
// Armature (kg*m^2) and damping (N*m*s/rad) per joint that keep that stiffness stable at dt.
double jointArmature(const NeedleModel& needle, double timestep);
double jointDamping(const NeedleModel& needle, double timestep);

// Large needle driver jaws, in the tool-tip frame: blades pivot on the yaw axis (x7) at the tip
// origin, extend along +z7 and open in the y7 direction.
struct JawGeometry {
  double length = 0.0095;     // m, pivot to jaw tip
  double thickness = 0.0008;  // m, blade thickness (y7)
  double width = 0.0022;      // m, blade width (x7)
  double pad_start = 0.0005;  // m from the pivot where the gripping insert begins
};

// What the endoscope looks at. Visual only: neither changes a geom's collision, mass or contact
// parameters, and the physics fingerprint (sim/fingerprint.hpp) leaves it out.
//   kChecker: MuJoCo's checkerboard in two dull reds on the table, a directional light from
//     above and a bright headlight (the scene the paper's figures were measured in).
//   kTissue: what a laparoscope sees: the table covered in a mottled, moist, pinkish-red
//     surface (a procedural texture, tissueTexture() below, on a glossy material), a dim
//     ambient and headlight, no light from above, and a spotlight at the endoscope's tip
//     along its view, so that the steel wire (a polished material) shows specular highlights
//     and the light falls off toward the image's edges.
enum class Background { kChecker, kTissue };

struct SceneSpec {
  JawGeometry jaw;
  NeedleModel needle;
  GripPhysics grip;
  ArmPhysics arm;
  AttachmentPhysics attachment;
  Integration integration;
  double timestep = 1.0e-3;        // s (stable with the needle armature and solref 2 dt)
  int solver_iterations = 100;     // MuJoCo's Newton solver: at most this many iterations
  double solver_tolerance = 1e-8;  // and its tolerance (MuJoCo's defaults)
  // World poses of the two RCMs (DH base frames). Defaults: either side of the workspace,
  // 12 cm above it, shafts tilted toward it as on a dVRK cart.
  std::array<geometry::Pose, kArms> rcm;
  geometry::Vec3 workspace_centre{0.0, 0.0, 0.0};
  double table_height = -0.06;        // m, z of the table top, below the needle workspace
  double endoscope_baseline = 0.005;  // m
  geometry::Vec3 endoscope_position{0.0, -0.06, 0.12};  // midpoint of the stereo pair
  double endoscope_fovy_deg = 35.0;
  Background background = Background::kChecker;
  SceneSpec();
};

// World pose of the endoscope cameras (MuJoCo convention: looking along local -z, image y up).
geometry::Pose endoscopeCameraPose(const SceneSpec& spec, int side /*0 left, 1 right*/);

// Rest pose of needle segment i (body frame) in the needle frame; segment i starts at arc angle
// i * arc / segments, x along its chord.
geometry::Pose needleSegmentRestPose(const geometry::NeedleShape& shape, int segment);

// One straight piece of the needle's contact geometry, in the needle frame: the segment that
// carries it, its ends, and the wire's radius at each (the point's cone narrows to 0 at the tip).
struct NeedlePiece {
  int segment = 0;
  geometry::Vec3 from = geometry::Vec3::Zero();
  geometry::Vec3 to = geometry::Vec3::Zero();
  double radius_from = 0.0;
  double radius_to = 0.0;
};

// The needle's contact geometry as pieces, base to tip: sub-capsules along the arc on every
// segment but the last, and on the last the point's cone along its chord. The scene writes
// exactly these; the vision's needle model follows them.
std::vector<NeedlePiece> needleContactPieces(const geometry::NeedleShape& shape);

// The arc (rad) the point's cone covers at the tip end: one piece of the needle's drawn surface
// (18 deg of the default needle whatever its segment count). The cone alone is coloured apart,
// so that a tracker can tell the ends apart (vision::tipSegmentGeoms).
double needlePointArc(const geometry::NeedleShape& shape);

// How the needle's collision geometry is written. Contact: the physics' own (sub-capsules along
// the arc, a cone at the point). Coarse: one capsule per segment around its chord, thick enough
// to contain the arc; a quarter of the geoms, for collision checks of candidate configurations,
// where the clearance margin dwarfs the difference.
enum class NeedleGeometry { kContact, kCoarse };

// MJCF text of the complete scene.
std::string buildSceneXml(const SceneSpec& spec, NeedleGeometry needle = NeedleGeometry::kContact);

// The generated scene's <size>: constraint rows and contact slots of its mjData. Buffer sizes,
// not physics: a trial that outgrows them fails with MuJoCo's warning.
inline constexpr int kConstraintRows = 3000;
inline constexpr int kContactSlots = 600;

// A file the scene's MJCF refers to (a texture), generated with it: its name as the MJCF writes
// it (relative to the MJCF's directory) and its bytes.
struct SceneAsset {
  std::string name;
  std::string bytes;
};
// The files buildSceneXml(spec) refers to: none for the checker background, the tissue texture
// for the tissue one. Whoever compiles the MJCF puts them beside it (sim::SceneModel does, in
// MuJoCo's virtual file system; `needlebench model` writes the default scene, which needs none).
std::vector<SceneAsset> sceneAssets(const SceneSpec& spec);

// The tissue texture in MuJoCo's custom texture format (int32 width, int32 height, then RGB bytes
// row by row), `size` x `size` texels spanning the table once: value noise, a deterministic
// function of the texel (an integer hash, no generator): low-frequency mottling between a dark
// and a light pinkish red, thin darker vessels along the zero crossings of a second noise
// field, soft yellowish patches of fat, and a fine grain.
std::string tissueTexture(int size);

}  // namespace needlebench::sim
