#include "util/build_info.hpp"

#include "nb_build_info.hpp"  // generated into the build directory

namespace needlebench::util {

const BuildInfo& buildInfo() {
  static const BuildInfo info{NB_BUILD_REVISION, NB_BUILD_SOURCE_STATE};
  return info;
}

}  // namespace needlebench::util
