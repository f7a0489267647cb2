// The physics fingerprint: one hash of everything that sets the simulated physics of a scene,
// so that a result can say which physics produced it and a check can tell a result older than
// the physics (needlebench check-results).
//
// What it covers: the generated MJCF of the scene (buildSceneXml), both the physics' own and the
// collision-check twin with the coarse needle. Every value of the physics table
// (sim/physics.hpp: needle material, grip, arm drives) and of SceneSpec (jaw geometry, needle
// shape, timestep, solver iterations and tolerance, RCMs, table, endoscope) is written into
// that text (tests/sim/fingerprint_test.cpp changes each one and sees the fingerprint change),
// and so is the MuJoCo version that compiles and steps it. What it leaves out: SceneSpec's
// background (the tissue scene's texture, materials and lights), hashed as the default, since
// no visual element of MJCF enters the dynamics. What it does not cover: the code that drives
// the model (servo, gravity compensation, closure, hold rules, the runner): physicsCodeHash
// names that, and the git revision and source state of the build (util/build_info.hpp) the rest.
#pragma once

#include <string>

#include "sim/scene.hpp"

namespace needlebench::sim {

// The text the fingerprint hashes (exposed for tests and for explaining a difference).
std::string physicsFingerprintText(const SceneSpec& spec);

// 16 hex digits (util::contentHash of physicsFingerprintText).
std::string physicsFingerprint(const SceneSpec& spec);

// The physics code hash: 16 hex digits of SHA-256 over the sources that decide a trial's physics
// and its verdict, baked in at build time (the folders and files are listed, each with why, in
// cmake/physics_code.cmake). A result records it beside the scene fingerprint, so that a change
// of the hold rules, the closure or the integrator code tells a result older than the code
// (reports/results_check.hpp) and merge refuses shards of other code (runner/merge.hpp).
const std::string& physicsCodeHash();
// How many files it covers (for `needlebench fingerprint`).
int physicsCodeFiles();

}  // namespace needlebench::sim
