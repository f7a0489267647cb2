// needlebench check-results: a fresh result passes, a stale one (no fingerprint, other physics,
// other physics code, a changed experiment file) fails, one without the physics code hash passes
// apart, and a historical record passes only with its reason.
#include "reports/results_check.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "../runner/run_fixture.hpp"
#include "description/config.hpp"
#include "execution/registry.hpp"
#include "reports/report.hpp"
#include "sim/fingerprint.hpp"

namespace needlebench::reports {
namespace {

namespace fs = std::filesystem;
using State = ResultStatus::State;
using runner::inputErrorOf;
using runner::RunDirTest;
using runner::textOf;

TEST(HistoricalRecord, NeedsTheMarkerAtALineStartAndAReason) {
  EXPECT_EQ(historicalRecordReason("# x\n\nHistorical record: welded grasps, for comparison.\n"),
            "welded grasps, for comparison.");
  EXPECT_EQ(historicalRecordReason("> Historical record:  kept as published \n"),
            "kept as published");
  EXPECT_FALSE(historicalRecordReason("Historical record:\n").has_value());  // no reason
  EXPECT_FALSE(historicalRecordReason("Historical record:   \n").has_value());
  EXPECT_FALSE(historicalRecordReason("This is no Historical record: really\n").has_value());
  EXPECT_FALSE(historicalRecordReason("historical record: lower case\n").has_value());
  EXPECT_FALSE(historicalRecordReason("").has_value());
}

class ResultsCheck : public RunDirTest {
 protected:
  void SetUp() override {
    RunDirTest::SetUp();
    fs::create_directories(dir_ / "experiments");
    writeExperiment("");
  }
  void writeExperiment(const std::string& extra) {
    std::ofstream(dir_ / "experiments" / "tiny.yaml")
        << "name: tiny\ntrials: 2\n"
        << extra << "conditions:\n  - label: a\n  - label: b\n    grasp: {squeeze: 8}\n";
  }
  // results/<sub>/tiny/summary.json as a run of the current experiment file writes it, with the
  // source named relative to the checkout (dir_).
  fs::path writeResult(const std::string& sub, const std::vector<std::string>& settings = {}) {
    description::ExperimentConfig config =
        description::loadExperiment((dir_ / "experiments" / "tiny.yaml").string());
    for (const std::string& s : settings) description::applySetting(config, s);
    config.source = "experiments/tiny.yaml";
    runner::Metadata m;
    m.settings = settings;
    const fs::path out = dir_ / "results" / sub / "tiny";
    writeSummaries(out, summarize(config, {}, m));
    return out;
  }
  // Edits the summary.json of result directory `out`.
  void editSummary(const fs::path& out, const std::function<void(nlohmann::json&)>& edit) {
    nlohmann::json j = nlohmann::json::parse(textOf(out / "summary.json"));
    edit(j);
    std::ofstream(out / "summary.json") << j.dump(2);
  }
  std::vector<ResultStatus> check() {
    return checkResults(dir_ / "results", dir_, execution::ExecutorRegistry::builtins());
  }
};

TEST_F(ResultsCheck, AFreshResultPasses) {
  const fs::path out = writeResult("fresh");
  const auto statuses = check();
  ASSERT_EQ(statuses.size(), 1u);
  EXPECT_EQ(statuses[0].state, State::kFresh) << statuses[0].detail;
  EXPECT_EQ(statuses[0].dir, out);
  EXPECT_EQ(statuses[0].detail.rfind("mixed:", 0), 0u);  // the two conditions' physics differ
  EXPECT_NE(statuses[0].detail.find(", code " + sim::physicsCodeHash()), std::string::npos)
      << statuses[0].detail;
  EXPECT_EQ(nlohmann::json::parse(textOf(out / "summary.json"))["experiment"]["physics_code"],
            sim::physicsCodeHash());
}

TEST_F(ResultsCheck, AResultOfOtherPhysicsCodeIsStale) {
  const fs::path out = writeResult("old_code");
  editSummary(out, [](nlohmann::json& j) { j["experiment"]["physics_code"] = "0123456789abcdef"; });
  const auto statuses = check();
  ASSERT_EQ(statuses.size(), 1u);
  EXPECT_EQ(statuses[0].state, State::kStale);
  EXPECT_NE(statuses[0].detail.find("the physics code changed: code 0123456789abcdef, this "
                                    "needlebench's " +
                                    sim::physicsCodeHash()),
            std::string::npos)
      << statuses[0].detail;
}

// Every result committed before summaries recorded the code hash: not stale, told apart.
TEST_F(ResultsCheck, ASummaryWithoutTheCodeHashPredatesIt) {
  const fs::path out = writeResult("before");
  editSummary(out, [](nlohmann::json& j) { j["experiment"].erase("physics_code"); });
  auto statuses = check();
  ASSERT_EQ(statuses.size(), 1u);
  EXPECT_EQ(statuses[0].state, State::kPredatesCode) << statuses[0].detail;
  EXPECT_NE(statuses[0].detail.find("scene fingerprint matches"), std::string::npos);
  // Its scene fingerprint still decides: other physics is stale, code hash or not.
  writeExperiment("grasp: {friction: 0.6}\n");
  statuses = check();
  EXPECT_EQ(statuses[0].state, State::kStale);
  EXPECT_NE(statuses[0].detail.find("condition 0 (a): physics "), std::string::npos)
      << statuses[0].detail;
}

TEST_F(ResultsCheck, ResultsWithTheirSettingsPass) {
  writeResult("set", {"simulation.timestep=0.0005"});
  const auto statuses = check();
  ASSERT_EQ(statuses.size(), 1u);
  EXPECT_EQ(statuses[0].state, State::kFresh) << statuses[0].detail;
}

TEST_F(ResultsCheck, AResultOfOtherPhysicsIsStale) {
  writeResult("old");
  writeExperiment("grasp: {friction: 0.6}\n");  // the physics of every condition changes
  const auto statuses = check();
  ASSERT_EQ(statuses.size(), 1u);
  EXPECT_EQ(statuses[0].state, State::kStale);
  EXPECT_NE(statuses[0].detail.find("condition 0 (a): physics "), std::string::npos)
      << statuses[0].detail;
  EXPECT_NE(statuses[0].detail.find(", this needlebench's "), std::string::npos);
}

TEST_F(ResultsCheck, ASummaryWithoutAFingerprintIsStale) {
  const fs::path out = writeResult("unrecorded");
  editSummary(out, [](nlohmann::json& j) { j["experiment"].erase("physics_fingerprint"); });
  const auto statuses = check();
  ASSERT_EQ(statuses.size(), 1u);
  EXPECT_EQ(statuses[0].state, State::kStale);
  EXPECT_NE(statuses[0].detail.find("no physics fingerprint"), std::string::npos);
}

TEST_F(ResultsCheck, ChangedConditionsAndAMissingFileAreStale) {
  writeResult("old");
  std::ofstream(dir_ / "experiments" / "tiny.yaml")
      << "name: tiny\ntrials: 2\nconditions:\n  - label: a\n";
  auto statuses = check();
  ASSERT_EQ(statuses.size(), 1u);
  EXPECT_EQ(statuses[0].state, State::kStale);
  EXPECT_NE(statuses[0].detail.find("has 1 conditions, the result 2"), std::string::npos);
  fs::remove(dir_ / "experiments" / "tiny.yaml");
  statuses = check();
  EXPECT_EQ(statuses[0].state, State::kStale);
  EXPECT_NE(statuses[0].detail.find("experiment file experiments/tiny.yaml is gone"),
            std::string::npos);
}

TEST_F(ResultsCheck, AHistoricalRecordPassesWithItsReasonOnly) {
  writeResult("old");
  writeResult("kept");
  writeExperiment("grasp: {friction: 0.6}\n");
  // results/README.md does not count; an empty reason does not count.
  std::ofstream(dir_ / "results" / "README.md") << "Historical record: everything\n";
  std::ofstream(dir_ / "results" / "kept" / "README.md") << "# kept\n\nHistorical record:\n";
  auto statuses = check();
  ASSERT_EQ(statuses.size(), 2u);
  EXPECT_EQ(statuses[0].state, State::kStale);  // sorted: kept, old
  EXPECT_EQ(statuses[1].state, State::kStale);
  std::ofstream(dir_ / "results" / "kept" / "README.md")
      << "# kept\n\nHistorical record: welded grasps, kept to compare.\n";
  statuses = check();
  EXPECT_EQ(statuses[0].state, State::kHistorical);
  EXPECT_EQ(statuses[0].detail, "welded grasps, kept to compare.");
  EXPECT_EQ(statuses[1].state, State::kStale);
}

TEST_F(ResultsCheck, NoSummaryAtAllIsBadInput) {
  fs::create_directories(dir_ / "results");
  EXPECT_NE(inputErrorOf([&] { check(); }).find("holds no summary.json"), std::string::npos);
}

}  // namespace
}  // namespace needlebench::reports
