#include "sim/fingerprint.hpp"

#include <mujoco/mujoco.h>

#include "util/hash.hpp"

namespace needlebench::sim {

std::string physicsFingerprintText(const SceneSpec& spec) {
  // The format line changes when the recipe does (what is hashed, not the values).
  return std::string("needlebench-physics-1\nMuJoCo ") + mj_versionString() + "\n" +
         buildSceneXml(spec, NeedleGeometry::kContact) +
         buildSceneXml(spec, NeedleGeometry::kCoarse);
}

std::string physicsFingerprint(const SceneSpec& spec) {
  return util::contentHash(physicsFingerprintText(spec));
}

}  // namespace needlebench::sim
