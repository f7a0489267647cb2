// The physics code hash: 16 hex digits, the same on every call; and cmake/physics_code.cmake,
// which bakes it in, run on a small tree of its own: it follows the content and the names of the
// listed files, a folder that appears later, and nothing else.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "sim/fingerprint.hpp"

namespace needlebench::sim {
namespace {

namespace fs = std::filesystem;

TEST(PhysicsCodeHash, StableAndHex) {
  const std::string& h = physicsCodeHash();
  EXPECT_GE(h.size(), 16u);
  EXPECT_EQ(h.find_first_not_of("0123456789abcdef"), std::string::npos) << h;
  EXPECT_EQ(&physicsCodeHash(), &h);
  EXPECT_EQ(physicsCodeHash(), h);
  // At least one file in each of the five folders and the three single files.
  EXPECT_GE(physicsCodeFiles(), 8);
}

class PhysicsCodeScript : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("nb_physics_code_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    write("src/sim/world.cpp", "int step() { return 1; }\n");
    write("src/grasp/hold.hpp", "// hold rules\n");
    write("src/execution/context.cpp", "// context\n");
    write("src/runner/outcome.cpp", "// outcome\n");
    write("src/runner/trial.cpp", "// trial\n");
  }
  void TearDown() override { fs::remove_all(root_); }

  void write(const std::string& path, const std::string& text) {
    fs::create_directories((root_ / path).parent_path());
    std::ofstream(root_ / path) << text;
  }
  // The hash the script writes for root_, or "failed" when it exits non-zero.
  std::string hash() {
    const fs::path out = root_ / "out.hpp";
    const std::string command = "cmake -DSOURCE_DIR=" + root_.string() + " -DOUT=" + out.string() +
                                " -P " + NB_SOURCE_DIR +
                                "/cmake/physics_code.cmake >/dev/null 2>&1";
    if (std::system(command.c_str()) != 0) return "failed";
    std::ifstream in(out);
    std::stringstream text;
    text << in.rdbuf();
    const std::string key = "#define NB_PHYSICS_CODE_HASH \"";
    const std::size_t at = text.str().find(key);
    if (at == std::string::npos) return "no hash in " + text.str();
    return text.str().substr(at + key.size(), 16);
  }

  fs::path root_;
};

TEST_F(PhysicsCodeScript, FollowsTheListedSourcesOnly) {
  const std::string base = hash();
  ASSERT_EQ(base.size(), 16u) << base;
  EXPECT_EQ(base.find_first_not_of("0123456789abcdef"), std::string::npos) << base;
  EXPECT_EQ(hash(), base);  // stable

  // Not physics code: other folders, other files of the execution folder, other extensions.
  write("src/vision/tracker.cpp", "// a tracker\n");
  write("src/execution/executor.cpp", "// an executor\n");
  write("src/sim/notes.md", "notes\n");
  EXPECT_EQ(hash(), base);

  // An edited file, a renamed one, an edited single file.
  write("src/sim/world.cpp", "int step() { return 2; }\n");
  const std::string edited = hash();
  EXPECT_NE(edited, base);
  write("src/sim/world.cpp", "int step() { return 1; }\n");
  EXPECT_EQ(hash(), base);
  fs::rename(root_ / "src/grasp/hold.hpp", root_ / "src/grasp/holds.hpp");
  EXPECT_NE(hash(), base);
  fs::rename(root_ / "src/grasp/holds.hpp", root_ / "src/grasp/hold.hpp");
  write("src/runner/trial.cpp", "// trial, edited\n");
  EXPECT_NE(hash(), base);
  write("src/runner/trial.cpp", "// trial\n");

  // The referee's folder counts from the moment it exists.
  write("src/referee/watch.cpp", "// the hold watch\n");
  const std::string with_referee = hash();
  EXPECT_NE(with_referee, base);
  EXPECT_NE(with_referee, edited);

  // A single file that is gone is an error, not a silently smaller hash.
  fs::remove(root_ / "src/runner/outcome.cpp");
  EXPECT_EQ(hash(), "failed");
}

}  // namespace
}  // namespace needlebench::sim
