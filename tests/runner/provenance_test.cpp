#include "runner/provenance.hpp"

#include <gtest/gtest.h>

#include <string>

#include "util/build_info.hpp"

namespace needlebench::runner {
namespace {

TEST(Metadata, CollectFillsVersions) {
  const Metadata m = collectMetadata();
  EXPECT_FALSE(m.mujoco_version.empty());
  EXPECT_EQ(m.ompl_version.rfind("1.", 0), 0u);
  EXPECT_FALSE(m.compiler.empty());
  EXPECT_EQ(m.date.size(), 20u);
  EXPECT_FALSE(m.git_revision.empty());
  // Baked in at build time (cmake/build_info.cmake), not read from the checkout at run time.
  EXPECT_EQ(m.git_revision, util::buildInfo().revision);
  EXPECT_EQ(m.source_state, util::buildInfo().source_state);
  const std::string& state = m.source_state;
  EXPECT_TRUE(state == "clean" || state.rfind("diff:", 0) == 0 || state.rfind("tree:", 0) == 0)
      << state;
}

}  // namespace
}  // namespace needlebench::runner
