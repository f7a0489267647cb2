// The condition the tracker and tool benches measure: the default's stereo tracker, a file's
// condition with --set applied, and the refusals.
#include "benchmarks/bench_setup.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "util/error.hpp"

namespace needlebench::benchmarks {
namespace {

namespace fs = std::filesystem;

class BenchSetupTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("nb_bench_setup_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    file_ = (dir_ / "e.yaml").string();
    std::ofstream(file_) << "name: e\nconditions:\n  - label: g\n"
                            "  - label: s\n    tracker: {type: stereo, particles: 12}\n";
  }
  void TearDown() override { fs::remove_all(dir_); }
  const execution::ExecutorRegistry& registry = execution::ExecutorRegistry::builtins();
  fs::path dir_;
  std::string file_;
};

std::string messageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const util::InputError& e) {
    return e.what();
  }
  return "";
}

TEST_F(BenchSetupTest, WithoutAConditionTheDefaultSceneAndAStereoTracker) {
  const description::ResolvedCondition c = benchCondition("", std::nullopt, {}, registry, true);
  EXPECT_EQ(c.tracker.type, description::TrackerType::kStereo);
  EXPECT_EQ(c.tracker.particles, description::TrackerConfig{}.particles);
  EXPECT_EQ(c.scene.background, description::SceneConfig{}.background);
}

TEST_F(BenchSetupTest, AFilesConditionWithTheSettingsApplied) {
  const description::ResolvedCondition c =
      benchCondition(file_, 1, {"scene.background=tissue"}, registry, true);
  EXPECT_EQ(c.label, "s");
  EXPECT_EQ(c.tracker.type, description::TrackerType::kStereo);
  EXPECT_EQ(c.tracker.particles, 12);
  EXPECT_EQ(c.scene.background, sim::Background::kTissue);
  EXPECT_EQ(benchTrackerConfig(file_, 1, registry, true).particles, 12);
}

TEST_F(BenchSetupTest, RefusesAGaussianTrackerWhereImagesAreMeasuredAndABadIndex) {
  EXPECT_EQ(benchTrackerConfig(file_, 0, registry, false).type,
            description::TrackerType::kGaussian);
  EXPECT_NE(messageOf([&] { benchTrackerConfig(file_, 0, registry, true); }).find("gaussian"),
            std::string::npos);
  EXPECT_NE(messageOf([&] {
              benchTrackerConfig(file_, 2, registry, true);
            }).find("--condition 2 out of range (the experiment has 2 conditions)"),
            std::string::npos);
}

TEST_F(BenchSetupTest, MakeDumpDirectoryCreatesParentsAndRefusesAFile) {
  const fs::path nested = dir_ / "a" / "b";
  makeDumpDirectory(nested.string());
  EXPECT_TRUE(fs::is_directory(nested));
  EXPECT_NE(messageOf([&] { makeDumpDirectory(file_); }).find("cannot create directory"),
            std::string::npos);
}

}  // namespace
}  // namespace needlebench::benchmarks
