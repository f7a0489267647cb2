#include "sim/fingerprint.hpp"

#include <mujoco/mujoco.h>

#include "nb_physics_code.hpp"  // generated into the build directory
#include "util/hash.hpp"

namespace needlebench::sim {

std::string physicsFingerprintText(const SceneSpec& spec) {
  // What the endoscope looks at (textures, materials, lights) sets no physics: the scene is
  // hashed as written with the default background, so that a visual option leaves the
  // fingerprint alone (tests/sim/fingerprint_test.cpp: the tissue scene's physics steps
  // bit-identically to the default's).
  SceneSpec physics = spec;
  physics.background = Background::kChecker;
  // The format line changes when the recipe does (what is hashed, not the values).
  return std::string("needlebench-physics-1\nMuJoCo ") + mj_versionString() + "\n" +
         buildSceneXml(physics, NeedleGeometry::kContact) +
         buildSceneXml(physics, NeedleGeometry::kCoarse);
}

std::string physicsFingerprint(const SceneSpec& spec) {
  return util::contentHash(physicsFingerprintText(spec));
}

const std::string& physicsCodeHash() {
  static const std::string hash = NB_PHYSICS_CODE_HASH;
  return hash;
}

int physicsCodeFiles() { return NB_PHYSICS_CODE_FILES; }

}  // namespace needlebench::sim
