// What this binary was built from, baked in at build time (cmake/build_info.cmake runs at every
// build and rewrites the generated header only when it changes): so a stale binary records its
// own revision, not the checkout's, and two different uncommitted trees are told apart.
#pragma once

#include <string>

namespace needlebench::util {

struct BuildInfo {
  // `git describe --always --dirty --abbrev=12` of the source tree; "unknown" built without git.
  std::string revision;
  // "clean"; "diff:<16 hex>", a hash of the uncommitted diff and untracked files; "tree:<16 hex>",
  // a hash of the whole source tree when built without git.
  std::string source_state;
};

const BuildInfo& buildInfo();

}  // namespace needlebench::util
