// grid.cpp: `grid:` and `paper_points:`.
#include "description/config.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "config_fixture.hpp"
#include "util/error.hpp"

namespace needlebench::description {
namespace {

class GridTest : public ConfigTest {};

TEST_F(GridTest, GridExpandsToTheCartesianProductFirstKeySlowest) {
  const ExperimentConfig c = loadExperiment(write("g.yaml", R"(name: g
trials: 3
tracker: {sigma_rotation: 0.001}
perturbation: {jitter: 0.02}
grid:
  perturbation.magnitude: [0.1, 0.2, 0.3]
  tracker.sigma_depth: [0, 0.001]
  grasp_set.depth_mm: [[3], [2, 4]]
)"));
  ASSERT_EQ(c.conditions.size(), 12u);
  ASSERT_EQ(c.grid.size(), 3u);
  EXPECT_EQ(c.grid[0].key, "perturbation.magnitude");
  EXPECT_EQ(c.grid[0].values, (std::vector<std::string>{"0.1", "0.2", "0.3"}));
  EXPECT_EQ(c.grid[2].values, (std::vector<std::string>{"[3]", "[2, 4]"}));
  for (std::size_t k = 0; k < c.conditions.size(); ++k) {
    const ResolvedCondition& r = c.conditions[k];
    EXPECT_EQ(r.index, static_cast<int>(k));
    EXPECT_NEAR(r.perturbation.magnitude, 0.1 * static_cast<double>(k / 4 + 1), 1e-12);
    EXPECT_DOUBLE_EQ(r.tracker.sigma_depth, (k / 2) % 2 == 0 ? 0.0 : 0.001);
    EXPECT_EQ(r.grasp_set.depths_m.size(), k % 2 == 0 ? 1u : 2u);  // mm in the file, m here
    EXPECT_NEAR(r.grasp_set.depths_m.back(), k % 2 == 0 ? 0.003 : 0.004, 1e-15);
    EXPECT_DOUBLE_EQ(r.tracker.sigma_rotation, 0.001);  // the experiment level still applies
    EXPECT_DOUBLE_EQ(r.perturbation.jitter, 0.02);
    EXPECT_FALSE(r.paper.has_value());
  }
  EXPECT_EQ(c.conditions[0].label,
            "perturbation.magnitude=0.1, tracker.sigma_depth=0, grasp_set.depth_mm=[3]");
  EXPECT_EQ(c.conditions[7].label,
            "perturbation.magnitude=0.2, tracker.sigma_depth=0.001, grasp_set.depth_mm=[2, 4]");
}

TEST_F(GridTest, GridMatchesTheSameConditionsWrittenByHand) {
  const ExperimentConfig grid = loadExperiment(write("g.yaml", R"(name: g
executor: {type: open_loop}
grid:
  executor.type: [lpc, global_replan]
  needle.arc_deg: [200]
)"));
  const ExperimentConfig hand = loadExperiment(write("h.yaml", R"(name: g
executor: {type: open_loop}
conditions:
  - {label: a, executor: {type: lpc}, needle: {arc_deg: 200}}
  - {label: b, executor: {type: global_replan}, needle: {arc_deg: 200}}
)"));
  ASSERT_EQ(grid.conditions.size(), 2u);
  EXPECT_EQ(grid.conditions[1].label, "executor.type=global_replan, needle.arc_deg=200");
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(grid.conditions[k].executor.type, hand.conditions[k].executor.type);
    EXPECT_DOUBLE_EQ(grid.conditions[k].needle.arc_rad, hand.conditions[k].needle.arc_rad);
    EXPECT_NEAR(grid.conditions[k].needle.arc_rad, 200 * kPi / 180, 1e-12);
  }
  EXPECT_TRUE(hand.grid.empty());
}

TEST_F(GridTest, GridValuesAreCheckedLikeTheKeyInACondition) {
  // The offending list element: its own line and column, and its index.
  EXPECT_EQ(errorOf("name: g\ngrid:\n  perturbation.magnitude: [0.1,\n    2]\n"),
            (dir_ / "e.yaml").string() +
                ":4:5: key 'grid.perturbation.magnitude[1]': must be in [0, 1.5], got 2");
  expectError("name: g\ngrid:\n  tracker.sigma_depth: [0, \"0.001\"]\n",
              "e.yaml:3:28: key 'grid.tracker.sigma_depth[1]': expected a number, got "
              "the string '0.001'");
  expectError("name: g\ngrid:\n  executor.type: [lpc, fast]\n",
              "3:24: key 'grid.executor.type[1]': expected one of open_loop, lpc");
  expectError("name: g\ngrid:\n  grasp_set.depth_mm: [[3], [9]]\n",
              "key 'grid.grasp_set.depth_mm[1][0]': must be in [0, 5], got 9");
  expectError("name: g\ngrid:\n  planner.max_iterations: [100, 2.5]\n",
              "key 'grid.planner.max_iterations[1]': expected an integer");
  // Cross-field checks run on each cell, pointing at the value that breaks them.
  expectError("name: g\ngrid:\n  perturbation.p_normal: [0.5, 0.7]\n",
              "3:32: key 'grid.perturbation': p_normal + p_radial + p_tangent must be 1");
  expectError("name: g\ngrid:\n  needle.arc_deg: [180, 120]\n",
              "grasp position 130 deg lies beyond the needle's arc of 120 deg");
}

TEST_F(GridTest, GridKeysAndShapeErrors) {
  expectError("name: g\ngrid:\n  tracker.sigma_dept: [0]\n",
              "3:3: key 'grid.tracker.sigma_dept': unknown key (expected one of: "
              "tracker.type, tracker.sigma_rotation, tracker.sigma_depth, tracker.sigma_lateral, ");
  expectError("name: g\ngrid:\n  report.column: [a]\n",
              "key 'grid.report.column': expected section.key with a section a "
              "condition may override");
  expectError("name: g\ngrid:\n  trials: [1]\n", "key 'grid.trials'");
  expectError("name: g\ngrid:\n  tracker.sigma_depth: 0.001\n",
              "3:24: key 'grid.tracker.sigma_depth': expected a non-empty list of "
              "values, got '0.001'");
  expectError("name: g\ngrid:\n  tracker.sigma_depth: []\n", "non-empty list");
  expectError("name: g\ngrid: {}\n", "key 'grid': expected a mapping");
  expectError("name: g\ngrid:\n  tracker.sigma_depth: [0]\n  tracker.sigma_depth: [1]\n",
              "4:3: key 'grid.tracker.sigma_depth': duplicate key");
  expectError("name: g\ngrid: {tracker.sigma_depth: [0]}\nconditions: [{label: a}]\n",
              "key 'conditions': give either 'conditions' or 'grid', not both");
  expectError("name: g\n", "key 'conditions': required key missing (or give 'grid')");
  // kMaxConditions applies to the product.
  std::string eleven = "[0";
  for (int i = 1; i < 11; ++i) eleven += ", 0." + std::to_string(i);
  eleven += "]";
  expectError("name: g\ngrid:\n  perturbation.magnitude: " + eleven +
                  "\n  tracker.sigma_rotation: [0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, "
                  "0.08, 0.09]\n",
              "key 'grid': has 11 x 10 = 110 cells, more than the 100 conditions");
  // control_condition indexes the generated conditions.
  expectError(
      "name: g\ngrid: {tracker.sigma_depth: [0, 0.001]}\n"
      "report: {control_condition: 2}\n",
      "must name one of the 2 conditions");
}

TEST_F(GridTest, PaperPointsAttachThePapersFiguresToGridCells) {
  const ExperimentConfig c = loadExperiment(write("p.yaml", R"(name: p
trials: 50
grid:
  perturbation.magnitude: [0.1, 0.2]
  tracker.sigma_depth: [0, 0.001, 0.002]
paper_points:
  - at: {perturbation.magnitude: 0.2, tracker.sigma_depth: 0.0010}
    successes: 14
    trials: 20
    failures: {F: 3, M: 3}
  - at: {tracker.sigma_depth: 0, perturbation.magnitude: 0.1}
    successes: 40
)"));
  ASSERT_EQ(c.conditions.size(), 6u);
  for (const ResolvedCondition& r : c.conditions) {
    EXPECT_EQ(r.paper.has_value(), r.index == 4 || r.index == 0) << r.label;
  }
  EXPECT_EQ(c.conditions[4].paper->successes, 14);
  EXPECT_EQ(c.conditions[4].paper->trials, 20);
  EXPECT_EQ(c.conditions[4].paper->failures[2], 3);
  EXPECT_EQ(c.conditions[0].paper->trials, 50);  // the experiment's trials

  const std::string grid = "name: p\ngrid: {perturbation.magnitude: [0.1, 0.2]}\n";
  expectError(grid +
                  "paper_points:\n  - at: {perturbation.magnitude: 0.3}\n"
                  "    successes: 1\n",
              "4:34: key 'paper_points[0].at.perturbation.magnitude': '0.3' is not one "
              "of the grid's values (0.1, 0.2)");
  expectError(grid + "paper_points:\n  - {at: {}, successes: 1}\n",
              "key 'paper_points[0].at.perturbation.magnitude': required key missing");
  expectError(grid +
                  "paper_points:\n  - {at: {perturbation.magnitude: 0.1}, successes: 1}\n"
                  "  - {at: {perturbation.magnitude: 0.1}, successes: 2}\n",
              "key 'paper_points[1].at': a second paper point for the cell "
              "'perturbation.magnitude=0.1'");
  expectError(grid +
                  "paper_points:\n  - {at: {perturbation.magnitude: 0.1}, "
                  "successes: 30, trials: 20}\n",
              "key 'paper_points[0].successes': must be in [0, 20], got 30");
  expectError("name: p\nconditions: [{label: a}]\npaper_points: []\n",
              "key 'paper_points': belongs to a 'grid'");
}

// A grid key no executor has is refused at its name, with its line (the app's registry, with
// `lpc_retry`'s `retries`, refuses it per value instead, located at the value: scripts/fuzz).
TEST_F(GridTest, AnUnknownExecutorKeyInAGridIsLocated) {
  const std::string m =
      errorOf("name: g\nexecutor: {type: open_loop}\ngrid:\n  executor.retries: [5]\n");
  EXPECT_NE(m.find("e.yaml:4:3: key 'grid.executor.retries': unknown key"), std::string::npos) << m;
}

}  // namespace
}  // namespace needlebench::description
