#include "description/config.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "config_fixture.hpp"
#include "runner/trial.hpp"
#include "util/error.hpp"

namespace needlebench::description {
namespace {

TEST_F(ConfigTest, MinimalFileGetsDefaults) {
  const ExperimentConfig c =
      loadExperiment(write("m.yaml", "name: m\nconditions:\n  - label: a\n"));
  EXPECT_EQ(c.name, "m");
  EXPECT_EQ(c.title, "m");
  EXPECT_EQ(c.master_seed, 2020u);
  EXPECT_EQ(c.trials, 20);
  ASSERT_EQ(c.conditions.size(), 1u);
  const ResolvedCondition& r = c.conditions[0];
  EXPECT_EQ(r.index, 0);
  EXPECT_EQ(r.label, "a");
  EXPECT_DOUBLE_EQ(r.needle.radius, 0.0125);
  EXPECT_NEAR(r.needle.arc_rad, kPi, 1e-12);
  EXPECT_EQ(r.needle.segments, 5);
  ASSERT_EQ(r.grasp_set.depths_m.size(), 1u);
  EXPECT_NEAR(r.grasp_set.depths_m[0], 0.004, 1e-15);
  EXPECT_EQ(r.grasp_set.tilts_rad.size(), 3u);
  EXPECT_EQ(r.grasp_set.rolls_rad.size(), 4u);
  EXPECT_EQ(r.grasp_set.arc_positions_rad.size(), 7u);
  EXPECT_NEAR(r.grasp_set.arc_positions_rad[6], 150 * kPi / 180, 1e-12);
  EXPECT_EQ(r.executor.type, "lpc");
  EXPECT_EQ(r.executor.parameters.integer("max_iterations"), 50);
  EXPECT_EQ(r.planner.max_iterations, 3000);
  EXPECT_TRUE(r.perturbation.enabled);
  EXPECT_DOUBLE_EQ(r.perturbation.magnitude, 0.2);
  EXPECT_DOUBLE_EQ(r.tracker.sigma_rotation, 0.0);
  EXPECT_DOUBLE_EQ(r.tolerance.position, 0.002);
  EXPECT_FALSE(r.paper.has_value());
  EXPECT_EQ(c.report.column, "Condition");
  EXPECT_FALSE(c.report.control.has_value());
  EXPECT_FALSE(c.report.control_condition.has_value());
}

// The planner section is the planner's own type. A file's defaults stay what they were (10 s,
// 3,000 iterations, not the planner's 1 s and 200,000), so that no result changes; the fields
// no key sets are the planner's.
TEST_F(ConfigTest, PlannerDefaultsAreTheExperimentFilesNotThePlanners) {
  const ExperimentConfig c = loadExperiment(
      write("p.yaml", "name: p\nplanner: {range: 0.02}\nconditions:\n  - label: a\n"));
  const planning::PlannerConfig& p = c.conditions[0].planner;
  const planning::PlannerConfig planner_own;
  EXPECT_EQ(p.time_limit, 10.0);
  EXPECT_EQ(p.max_iterations, 3000);
  EXPECT_NE(planner_own.time_limit, p.time_limit);
  EXPECT_NE(planner_own.max_iterations, p.max_iterations);
  EXPECT_EQ(p.range, 0.02);
  EXPECT_EQ(p.handoff_probability, planner_own.handoff_probability);
  EXPECT_EQ(p.workspace_half_extent, planner_own.workspace_half_extent);
  EXPECT_EQ(p.simplify, planner_own.simplify);
  EXPECT_EQ(p.rotation_weight, planner_own.rotation_weight);
  EXPECT_EQ(p.goal_bias, planner_own.goal_bias);
  EXPECT_EQ(p.handoff_attempts, planner_own.handoff_attempts);
  EXPECT_EQ(p.key_balance, planner_own.key_balance);
  EXPECT_EQ(p.nearest_neighbors, planner_own.nearest_neighbors);
  EXPECT_EQ(p.workspace_centre, planner_own.workspace_centre);
  EXPECT_NO_THROW(p.validate());
}

TEST_F(ConfigTest, ConditionOverridesMergeOverExperimentLevel) {
  const ExperimentConfig c = loadExperiment(write("o.yaml", R"(name: o
trials: 7
master_seed: 18446744073709551615
needle: {arc_deg: 200, radius: 0.01}
grasp_set: {depth_mm: [2, 3], arc_deg: [190]}
tracker: {sigma_depth: 0.001}
executor: {type: open_loop, max_iterations: 5}
conditions:
  - label: base
  - label: over
    executor: {type: global_replan}
    tracker: {sigma_rotation: 0.03}
    perturbation: {p_normal: 1, p_radial: 0, p_tangent: 0, enabled: false}
    paper: {successes: 3, failures: {F: 1, I: 2}}
)"));
  EXPECT_EQ(c.trials, 7);
  EXPECT_EQ(c.master_seed, 18446744073709551615ull);
  const ResolvedCondition& a = c.conditions[0];
  const ResolvedCondition& b = c.conditions[1];
  EXPECT_EQ(b.index, 1);
  EXPECT_NEAR(a.needle.arc_rad, 200 * kPi / 180, 1e-12);
  EXPECT_NEAR(a.grasp_set.depths_m[1], 0.003, 1e-15);
  EXPECT_EQ(a.executor.type, "open_loop");
  EXPECT_EQ(b.executor.type, "global_replan");
  EXPECT_EQ(b.executor.parameters.integer("max_iterations"), 5);  // inherited
  EXPECT_DOUBLE_EQ(a.tracker.sigma_rotation, 0.0);
  EXPECT_DOUBLE_EQ(b.tracker.sigma_rotation, 0.03);
  EXPECT_DOUBLE_EQ(b.tracker.sigma_depth, 0.001);  // inherited
  EXPECT_FALSE(b.perturbation.enabled);
  ASSERT_TRUE(b.paper.has_value());
  EXPECT_EQ(b.paper->successes, 3);
  EXPECT_EQ(b.paper->trials, 7);  // the experiment's trials
  EXPECT_EQ(b.paper->failures[0], 1);
  EXPECT_EQ(b.paper->failures[1], 2);
  EXPECT_EQ(b.paper->failures[2], 0);
}

TEST_F(ConfigTest, GraspCalibrationAndPhysicalModeSections) {
  const ExperimentConfig c = loadExperiment(write("g.yaml", R"(name: g
needle: {youngs_modulus_gpa: 10}
grasp: {squeeze: 12.5, friction: 0.3, min_normal_force: 0.2, slip_position: 0.002,
        slip_rotation: 0.05, drop_time: 0.05, close_time: 0.4}
calibration: {sigma_base_rotation: 0.01, sigma_base_translation: 0.001,
              sigma_joint_offset: [0.01, 0.01, 0.0005, 0.02, 0.02, 0.02]}
executor: {same_rs_rotation: 0.03, same_rs_insertion: 0.002}
conditions:
  - label: physical
    perturbation: {mode: physical}
  - label: injected
)"));
  const ResolvedCondition& a = c.conditions[0];
  EXPECT_DOUBLE_EQ(a.needle.youngs_modulus, 10e9);
  EXPECT_DOUBLE_EQ(a.grasp.squeeze, 12.5);
  EXPECT_DOUBLE_EQ(a.grasp.friction, 0.3);
  EXPECT_DOUBLE_EQ(a.grasp.min_normal_force, 0.2);
  EXPECT_DOUBLE_EQ(a.grasp.slip_position, 0.002);
  EXPECT_DOUBLE_EQ(a.grasp.slip_rotation, 0.05);
  EXPECT_DOUBLE_EQ(a.grasp.drop_time, 0.05);
  EXPECT_DOUBLE_EQ(a.grasp.close_time, 0.4);
  EXPECT_DOUBLE_EQ(a.grasp.open_time, 0.15);  // default
  EXPECT_DOUBLE_EQ(a.calibration.sigma_base_rotation, 0.01);
  EXPECT_DOUBLE_EQ(a.calibration.sigma_joint_offset[2], 0.0005);
  EXPECT_TRUE(a.calibration.any());
  EXPECT_DOUBLE_EQ(a.executor.parameters.number("same_rs_rotation"), 0.03);
  EXPECT_DOUBLE_EQ(a.executor.parameters.number("same_rs_insertion"), 0.002);
  EXPECT_EQ(a.perturbation.mode, PerturbationMode::kPhysical);
  EXPECT_EQ(c.conditions[1].perturbation.mode, PerturbationMode::kInjected);
  EXPECT_FALSE(ResolvedCondition{}.calibration.any());
}

TEST_F(ConfigTest, NewSectionsAreCheckedStrictly) {
  std::string m = errorOf("name: t\ngrasp: {squeeze: 80}\nconditions:\n  - label: a\n");
  EXPECT_NE(m.find(":2:18: key 'grasp.squeeze': must be in [0.1, 50], got 80"), std::string::npos)
      << m;
  m = errorOf("name: t\ncalibration: {sigma_joint_offset: [0, 0, 0]}\nconditions:\n  - label: a\n");
  EXPECT_NE(m.find("key 'calibration.sigma_joint_offset': expected 6 numbers"), std::string::npos)
      << m;
  m = errorOf("name: t\nconditions:\n  - label: a\n    perturbation: {mode: snap}\n");
  EXPECT_NE(m.find("key 'conditions[0].perturbation.mode': expected injected or physical"),
            std::string::npos)
      << m;
  m = errorOf("name: t\nneedle: {bend_stiffness: 1}\nconditions:\n  - label: a\n");
  EXPECT_NE(m.find("key 'needle.bend_stiffness': unknown key"), std::string::npos) << m;
  m = errorOf("name: t\ngrasp: {slip_rotation: 0}\nconditions:\n  - label: a\n");
  EXPECT_NE(m.find("key 'grasp.slip_rotation': must be > 0"), std::string::npos) << m;
}

// scene.background: checker by default, tissue when asked (per condition and by --set too); the
// scene spec of a condition carries it; anything else is one line with file, line:col and key.
TEST_F(ConfigTest, SceneBackgroundIsCheckerOrTissue) {
  const ExperimentConfig c = loadExperiment(write("s.yaml", R"(name: s
conditions:
  - label: checker
  - label: tissue
    scene: {background: tissue}
)"));
  EXPECT_EQ(c.conditions[0].scene.background, sim::Background::kChecker);
  EXPECT_EQ(c.conditions[1].scene.background, sim::Background::kTissue);
  EXPECT_EQ(runner::sceneSpecFor(c.conditions[0]).background, sim::Background::kChecker);
  EXPECT_EQ(runner::sceneSpecFor(c.conditions[1]).background, sim::Background::kTissue);
  ExperimentConfig set = c;
  applySetting(set, "scene.background=tissue");
  EXPECT_EQ(set.conditions[0].scene.background, sim::Background::kTissue);
  std::string m = errorOf("name: t\nconditions:\n  - label: a\n    scene: {background: liver}\n");
  EXPECT_NE(m.find("e.yaml:4:"), std::string::npos) << m;
  EXPECT_NE(m.find("key 'conditions[0].scene.background': expected checker or tissue, got "
                   "'liver'"),
            std::string::npos)
      << m;
  m = errorOf("name: t\nscene: {backdrop: tissue}\nconditions:\n  - label: a\n");
  EXPECT_NE(m.find(":2:9: key 'scene.backdrop': unknown key"), std::string::npos) << m;
  m = errorOf("name: t\nscene: {background: [tissue]}\nconditions:\n  - label: a\n");
  EXPECT_NE(m.find("key 'scene.background'"), std::string::npos) << m;
  EXPECT_THROW(applySetting(set, "scene.background=marble"), util::InputError);
}

// perturbation.hold: contact by default, attach when asked (per condition too); anything else is
// one line with the file, line:column and key.
TEST_F(ConfigTest, PerturbationHoldIsContactOrAttach) {
  const ExperimentConfig c = loadExperiment(write("h.yaml", R"(name: h
perturbation: {hold: attach}
conditions:
  - label: attached
  - label: by contact
    perturbation: {hold: contact}
)"));
  EXPECT_EQ(c.conditions[0].perturbation.hold, uncertainty::PerturbationHold::kAttach);
  EXPECT_EQ(c.conditions[1].perturbation.hold, uncertainty::PerturbationHold::kContact);
  EXPECT_EQ(ResolvedCondition{}.perturbation.hold, uncertainty::PerturbationHold::kContact);
  const std::string m =
      errorOf("name: t\nconditions:\n  - label: a\n    perturbation: {hold: weld}\n");
  EXPECT_NE(m.find("e.yaml:4:"), std::string::npos) << m;
  EXPECT_NE(m.find("key 'conditions[0].perturbation.hold': expected contact or attach, got 'weld'"),
            std::string::npos)
      << m;
  expectError("name: t\nperturbation: {hold: [contact]}\nconditions:\n  - label: a\n",
              "key 'perturbation.hold'");
}

TEST_F(ConfigTest, UnknownNestedKeyNamesFileLineColumnAndKey) {
  const std::string path = write("u.yaml", R"(name: t
conditions:
  - label: a
  - label: b
    executor:
      type: lpc
      typo: 3
)");
  try {
    loadExperiment(path);
    FAIL() << "no error";
  } catch (const util::InputError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind(path + ":7:7: key 'conditions[1].executor.typo': unknown key", 0), 0u)
        << message;
    EXPECT_NE(message.find("epsilon_position"), std::string::npos) << message;
  }
}

TEST_F(ConfigTest, UnknownKeysAtEveryLevel) {
  EXPECT_NE(errorOf("name: t\nfoo: 1\nconditions: [{label: a}]\n").find(":2:1: key 'foo'"),
            std::string::npos);
  EXPECT_NE(errorOf("name: t\nneedle:\n  radiuss: 0.01\nconditions: [{label: a}]\n")
                .find(":3:3: key 'needle.radiuss': unknown key"),
            std::string::npos);
  EXPECT_NE(
      errorOf("name: t\nconditions:\n  - {label: a, paper: {successes: 1, failures: {X: 1}}}\n")
          .find("key 'conditions[0].paper.failures.X': unknown key"),
      std::string::npos);
  EXPECT_NE(errorOf("name: t\nreport: {control: {label: c, successes: 1, trials: 2, x: 1}}\n"
                    "conditions: [{label: a}]\n")
                .find("key 'report.control.x': unknown key"),
            std::string::npos);
}

TEST_F(ConfigTest, WrongTypes) {
  std::string m = errorOf("name: t\ntrials: many\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find(":2:9: key 'trials': expected an integer, got 'many'"), std::string::npos) << m;
  m = errorOf("name: t\ntrials: 2.5\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'trials': expected an integer"), std::string::npos) << m;
  m = errorOf("name: t\nneedle: {radius: \"0.01\"}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'needle.radius': expected a number, got the string '0.01'"),
            std::string::npos)
      << m;
  m = errorOf("name: t\nplanner: {simplify: 1}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'planner.simplify': expected true or false"), std::string::npos) << m;
  m = errorOf("name: t\nneedle: [1, 2]\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'needle': expected a mapping, got a list"), std::string::npos) << m;
  m = errorOf("name: t\ngrasp_set: {tilt_deg: 30}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'grasp_set.tilt_deg': expected a list of numbers"), std::string::npos) << m;
  m = errorOf("name: t\nmaster_seed: -1\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'master_seed': expected a non-negative integer"), std::string::npos) << m;
  m = errorOf("name: t\nexecutor: {type: closed_loop}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'executor.type': expected one of open_loop, lpc, global_replan"),
            std::string::npos)
      << m;
  m = errorOf("name: t\nconditions: {label: a}\n");
  EXPECT_NE(m.find("key 'conditions': expected a list of conditions"), std::string::npos) << m;
  m = errorOf("name: t\nneedle: {radius: .nan}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'needle.radius': expected a finite number"), std::string::npos) << m;
}

TEST_F(ConfigTest, OutOfRangeValues) {
  std::string m = errorOf("name: t\nneedle:\n  radius: 0.5\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find(":3:11: key 'needle.radius': must be in [0.004, 0.03], got 0.5"),
            std::string::npos)
      << m;
  m = errorOf("name: t\ntrials: 0\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'trials': must be in [1, 100000], got 0"), std::string::npos) << m;
  m = errorOf("name: t\nplanner: {time_limit: 0}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'planner.time_limit': must be > 0, got 0"), std::string::npos) << m;
  m = errorOf("name: t\nconditions:\n  - label: a\n    tracker: {sigma_depth: 0.5}\n");
  EXPECT_NE(m.find("key 'conditions[0].tracker.sigma_depth': must be in [0, 0.02]"),
            std::string::npos)
      << m;
  m = errorOf("name: t\ngrasp_set: {roll_deg: [0, 400]}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'grasp_set.roll_deg[1]': must be in [0, 360], got 400"), std::string::npos)
      << m;
  m = errorOf("name: t\ngrasp_set: {depth_mm: []}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'grasp_set.depth_mm': must not be empty"), std::string::npos) << m;
  m = errorOf("name: t\ngrasp_set: {arc_deg: [170, 200]}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'grasp_set.arc_deg': grasp position 200 deg lies beyond the needle's arc"),
            std::string::npos)
      << m;
  m = errorOf("name: t\nconditions:\n  - label: a\n    needle: {arc_deg: 120}\n");
  EXPECT_NE(m.find("key 'conditions[0].needle.arc_deg': grasp position 130 deg"), std::string::npos)
      << m;
  m = errorOf("name: t\nconditions:\n  - label: a\n    perturbation: {p_normal: 0.9}\n");
  EXPECT_NE(m.find(":4:30: key 'conditions[0].perturbation': p_normal + p_radial + p_tangent "
                   "must be 1, got 1.4"),
            std::string::npos)
      << m;
  m = errorOf("name: t\nconditions: [{label: a, paper: {successes: 21}}]\n");
  EXPECT_NE(m.find("key 'conditions[0].paper.successes': must be in [0, 20], got 21"),
            std::string::npos)
      << m;
  m = errorOf(
      "name: t\nconditions: [{label: a, paper: {successes: 15, failures: {F: 3, M: 3}}}]\n");
  EXPECT_NE(m.find("key 'conditions[0].paper.failures': failures sum to 6 but only 5"),
            std::string::npos)
      << m;
  m = errorOf("name: t\nreport: {control_condition: 2}\nconditions: [{label: a}, {label: b}]\n");
  EXPECT_NE(m.find("key 'report.control_condition': must name one of the 2 conditions"),
            std::string::npos)
      << m;
  m = errorOf(
      "name: t\nreport:\n  control: {label: c, successes: 1, trials: 2}\n"
      "  control_condition: 0\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'report.control_condition': give either 'control' or"), std::string::npos)
      << m;
}

TEST_F(ConfigTest, MissingAndDuplicateKeys) {
  std::string m = errorOf("conditions: [{label: a}]\n");
  EXPECT_NE(m.find(":1:1: key 'name': required key missing"), std::string::npos) << m;
  m = errorOf("name: t\n");
  EXPECT_NE(m.find("key 'conditions': required key missing"), std::string::npos) << m;
  m = errorOf("name: t\nconditions:\n  - executor: {type: lpc}\n");
  EXPECT_NE(m.find(":3:5: key 'conditions[0].label': required key missing"), std::string::npos)
      << m;
  m = errorOf("name: t\nconditions: []\n");
  EXPECT_NE(m.find("key 'conditions': must hold 1 to 100 conditions, got 0"), std::string::npos)
      << m;
  m = errorOf("name: t\ntrials: 3\ntrials: 4\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find(":3:1: key 'trials': duplicate key"), std::string::npos) << m;
  m = errorOf("name: a/b\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'name': 'a/b' is not a valid directory name"), std::string::npos) << m;
  m = errorOf("name: t\nconditions: [{label: a, paper: {trials: 20}}]\n");
  EXPECT_NE(m.find("key 'conditions[0].paper.successes': required key missing"), std::string::npos)
      << m;
}

TEST_F(ConfigTest, MalformedYaml) {
  const std::string m = errorOf("name: t\nconditions: [{label: a}\n");
  EXPECT_NE(m.find("e.yaml:"), std::string::npos) << m;
  EXPECT_NE(m.find(": YAML syntax error: "), std::string::npos) << m;
  const std::string m2 = errorOf("name: t\n  bad indent: 1\n");
  EXPECT_NE(m2.find(": YAML syntax error: "), std::string::npos) << m2;
  const std::string m3 = errorOf("- just\n- a list\n");
  EXPECT_NE(m3.find("expected a mapping with 'name' and 'conditions'"), std::string::npos) << m3;
}

}  // namespace
}  // namespace needlebench::description

namespace needlebench::description {

TEST_F(ConfigTest, ReobserveKeysAreTheLpcExecutorsAndStrict) {
  const ExperimentConfig c = loadExperiment(write("r.yaml", R"(name: r
conditions:
  - label: off
  - label: on
    executor: {type: lpc, reobserve: true, reobserve_below: 0.6, reobserve_max: 3}
)"));
  ASSERT_EQ(c.conditions.size(), 2u);
  EXPECT_FALSE(reobserves(c.conditions[0].executor));  // off by default
  EXPECT_TRUE(reobserves(c.conditions[1].executor));
  EXPECT_DOUBLE_EQ(c.conditions[1].executor.parameters.number("reobserve_below"), 0.6);
  EXPECT_EQ(c.conditions[1].executor.parameters.integer("reobserve_max"), 3);
  expectError("name: r\nexecutor: {type: lpc, reobserve_below: 1.5}\nconditions: [{label: a}]\n",
              "key 'executor.reobserve_below': must be in [0, 1], got 1.5");
  expectError("name: r\nexecutor: {type: lpc, reobserve: yes_please}\nconditions: [{label: a}]\n",
              "key 'executor.reobserve': expected true or false");
  expectError("name: r\nexecutor: {type: lpc, reobserve_typo: 1}\nconditions: [{label: a}]\n",
              "key 'executor.reobserve_typo': unknown key");
  // Another type does not take them.
  expectError("name: r\nexecutor: {type: open_loop, reobserve: true}\nconditions: [{label: a}]\n",
              "key 'executor.reobserve': unknown key");
}

}  // namespace needlebench::description
