// overrides.cpp: --set, --trials, --seed.
#include "description/config.hpp"

#include <gtest/gtest.h>

#include <string>

#include "config_fixture.hpp"
#include "util/error.hpp"

namespace needlebench::description {
namespace {

class OverridesTest : public ConfigTest {};

TEST_F(OverridesTest, Overrides) {
  ExperimentConfig c = loadExperiment(write("m.yaml", "name: m\nconditions:\n  - label: a\n"));
  applyOverrides(c, 100, 7u);
  EXPECT_EQ(c.trials, 100);
  EXPECT_EQ(c.master_seed, 7u);
  EXPECT_THROW(applyTrialsOverride(c, 0), util::InputError);
  EXPECT_THROW(applyTrialsOverride(c, kMaxTrials + 1), util::InputError);
  applyOverrides(c, std::nullopt, std::nullopt);
  EXPECT_EQ(c.trials, 100);
}

TEST_F(OverridesTest, SetChangesOneKeyInEveryConditionCheckedAsInAFile) {
  ExperimentConfig c = loadExperiment(write(
      "m.yaml", "name: m\nconditions:\n  - label: a\n  - {label: b, planner: {range: 0.02}}\n"));
  applySetting(c, "planner.max_iterations=500");
  applySetting(c, "needle.arc_deg=200");  // the file's unit, converted
  applySetting(c, "tracker.type=stereo");
  for (const ResolvedCondition& r : c.conditions) {
    EXPECT_EQ(r.planner.max_iterations, 500);
    EXPECT_NEAR(r.needle.arc_rad, 200 * kPi / 180, 1e-12);
    EXPECT_EQ(r.tracker.type, TrackerType::kStereo);
  }
  EXPECT_DOUBLE_EQ(c.conditions[1].planner.range, 0.02);  // the rest is kept
  auto message = [&c](const std::string& assignment) {
    try {
      applySetting(c, assignment);
    } catch (const util::InputError& e) {
      return std::string(e.what());
    }
    ADD_FAILURE() << assignment;
    return std::string();
  };
  EXPECT_EQ(message("planner.max_iterations=5"),
            "--set planner.max_iterations=5:1:1: key 'planner.max_iterations': must be in [10, "
            "10000000], got 5");
  EXPECT_NE(message("planner.bogus=1").find("key 'planner.bogus': unknown key"), std::string::npos);
  EXPECT_NE(message("bogus.x=1").find("key 'bogus': unknown key"), std::string::npos);
  EXPECT_NE(message("nodot=1").find("expected SECTION.KEY=VALUE"), std::string::npos);
  EXPECT_NE(message("report.column=x").find("key 'report': unknown key"), std::string::npos);
  // No `type` beside it: a key of the other tracker is kept (and unused), as when inherited.
  applySetting(c, "tracker.sigma_depth=0.001");
  EXPECT_DOUBLE_EQ(c.conditions[0].tracker.sigma_depth, 0.001);
}

}  // namespace
}  // namespace needlebench::description
