#include "experiment/config.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "util/error.hpp"

namespace needlebench::experiment {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

fs::path sourceDir() {
  const char* env = std::getenv("NB_SOURCE_DIR");
  return env != nullptr ? fs::path(env) : fs::path(NB_SOURCE_DIR);
}

class ConfigTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("nb_config_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const fs::path path = dir_ / name;
    std::ofstream(path) << text;
    return path.string();
  }

  // The message of the InputError thrown by loading `text`.
  std::string errorOf(const std::string& text) {
    const std::string path = write("e.yaml", text);
    try {
      loadExperiment(path);
    } catch (const util::InputError& e) {
      return e.what();
    }
    ADD_FAILURE() << "no error for:\n" << text;
    return "";
  }

  // Loading `text` fails with a message holding `fragment`.
  void expectError(const std::string& text, const std::string& fragment) {
    const std::string message = errorOf(text);
    EXPECT_NE(message.find(fragment), std::string::npos) << message;
  }

  fs::path dir_;
};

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
  EXPECT_EQ(r.needle.segments, 10);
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

TEST_F(ConfigTest, MissingFile) {
  const std::string path = (dir_ / "nope.yaml").string();
  try {
    loadExperiment(path);
    FAIL();
  } catch (const util::InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": cannot open");
  }
  EXPECT_THROW(loadExperimentList(path), util::InputError);
}

TEST_F(ConfigTest, ListFiles) {
  write("a.yaml", "name: a\nconditions: [{label: x}]\n");
  write("b.yaml", "name: b\nconditions: [{label: y}]\n");
  fs::create_directories(dir_ / "sub");
  write("sub/list.yaml", "include: [../a.yaml, ../b.yaml]\n");
  const auto list = loadExperimentList((dir_ / "sub/list.yaml").string());
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].name, "a");
  EXPECT_EQ(list[1].name, "b");
  // A plain file is a list of one.
  EXPECT_EQ(loadExperimentList((dir_ / "a.yaml").string()).size(), 1u);
  // Duplicate names, missing include, extra keys.
  write("dup.yaml", "include: [a.yaml, a.yaml]\n");
  EXPECT_THROW(loadExperimentList((dir_ / "dup.yaml").string()), util::InputError);
  write("missing.yaml", "include: [zzz.yaml]\n");
  try {
    loadExperimentList((dir_ / "missing.yaml").string());
    FAIL();
  } catch (const util::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("zzz.yaml: cannot open"), std::string::npos);
  }
  write("extra.yaml", "include: [a.yaml]\nname: x\n");
  EXPECT_THROW(loadExperimentList((dir_ / "extra.yaml").string()), util::InputError);
  EXPECT_THROW(loadExperiment((dir_ / "sub/list.yaml").string()), util::InputError);
}

TEST_F(ConfigTest, Overrides) {
  ExperimentConfig c = loadExperiment(write("m.yaml", "name: m\nconditions:\n  - label: a\n"));
  applyOverrides(c, 100, 7u);
  EXPECT_EQ(c.trials, 100);
  EXPECT_EQ(c.master_seed, 7u);
  EXPECT_THROW(applyTrialsOverride(c, 0), util::InputError);
  EXPECT_THROW(applyTrialsOverride(c, kMaxTrials + 1), util::InputError);
  applyOverrides(c, std::nullopt, std::nullopt);
  EXPECT_EQ(c.trials, 100);
}

TEST_F(ConfigTest, GridExpandsToTheCartesianProductFirstKeySlowest) {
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

TEST_F(ConfigTest, GridMatchesTheSameConditionsWrittenByHand) {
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

TEST_F(ConfigTest, GridValuesAreCheckedLikeTheKeyInACondition) {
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

TEST_F(ConfigTest, GridKeysAndShapeErrors) {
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

TEST_F(ConfigTest, PaperPointsAttachThePapersFiguresToGridCells) {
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

TEST_F(ConfigTest, TextLoadsLikeTheFileAndKeepsItsContent) {
  const std::string text = "name: t\ntrials: 4\ngrid: {tracker.sigma_depth: [0, 0.001]}\n";
  const ExperimentConfig from_file = loadExperiment(write("t.yaml", text));
  EXPECT_EQ(from_file.source_text, text);
  const ExperimentConfig from_text = parseExperimentText(from_file.source, text);
  EXPECT_EQ(from_text.source, from_file.source);
  EXPECT_EQ(from_text.source_text, text);
  ASSERT_EQ(from_text.conditions.size(), 2u);
  EXPECT_EQ(from_text.conditions[1].label, from_file.conditions[1].label);
  EXPECT_EQ(from_text.trials, 4);
  try {
    parseExperimentText("shard.json", "name: t\ngrid: {tracker.sigma_depth: [1]}\n");
    FAIL();
  } catch (const util::InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "shard.json:2:30: key 'grid.tracker.sigma_depth[0]': must be in [0, 0.02], got 1");
  }
  // A list file's experiments carry their own file's content.
  write("a.yaml", "name: a\nconditions: [{label: x}]\n");
  write("list.yaml", "include: [a.yaml]\n");
  EXPECT_EQ(loadExperimentList((dir_ / "list.yaml").string())[0].source_text,
            "name: a\nconditions: [{label: x}]\n");
}

TEST(ShippedExperiments, EveryFileLoads) {
  const fs::path dir = sourceDir() / "experiments";
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml") continue;
    ++files;
    EXPECT_NO_THROW({
      const auto list = loadExperimentList(entry.path().string());
      EXPECT_FALSE(list.empty());
    }) << entry.path();
  }
  EXPECT_GE(files, 6);
}

TEST(ShippedExperiments, PaperFiguresAndParameters) {
  const auto list = loadExperimentList((sourceDir() / "experiments/paper.yaml").string());
  ASSERT_EQ(list.size(), 4u);
  const ExperimentConfig& e1 = list[0];
  EXPECT_EQ(e1.name, "exp1_baseline");
  EXPECT_EQ(e1.trials, 10);
  EXPECT_EQ(e1.conditions[0].executor.type, "open_loop");
  EXPECT_EQ(e1.conditions[0].paper->successes, 2);
  EXPECT_EQ(e1.conditions[0].paper->trials, 10);

  const ExperimentConfig& e2 = list[1];
  EXPECT_EQ(e2.name, "exp2_perturbation");
  ASSERT_EQ(e2.conditions.size(), 4u);
  const int paper2[] = {18, 18, 16, 14};
  for (int k = 0; k < 4; ++k) {
    const ResolvedCondition& c = e2.conditions[static_cast<std::size_t>(k)];
    EXPECT_EQ(c.executor.type, "lpc");
    EXPECT_NEAR(c.perturbation.magnitude, 0.2 + 0.1 * k, 1e-12);
    EXPECT_DOUBLE_EQ(c.perturbation.jitter, 0.01);
    EXPECT_EQ(c.paper->successes, paper2[k]);
  }
  ASSERT_TRUE(e2.report.control.has_value());
  EXPECT_EQ(e2.report.control->successes, 2);
  EXPECT_EQ(e2.report.control->trials, 10);
  EXPECT_EQ(e2.report.control->label, "Exp. I");

  const ExperimentConfig& e3o = list[2];
  const double sigma_rot[] = {0.01, 0.03, 0.07};
  const int paper3o[] = {19, 13, 12};
  for (int k = 0; k < 3; ++k) {
    const ResolvedCondition& c = e3o.conditions[static_cast<std::size_t>(k)];
    EXPECT_DOUBLE_EQ(c.tracker.sigma_rotation, sigma_rot[k]);
    EXPECT_DOUBLE_EQ(c.tracker.sigma_depth, 0.0001);
    EXPECT_DOUBLE_EQ(c.perturbation.magnitude, 0.2);
    EXPECT_EQ(c.paper->successes, paper3o[k]);
  }
  EXPECT_EQ(e3o.conditions[1].paper->failures[1], 5);  // 13 (2 F, 5 I)
  EXPECT_EQ(e3o.report.control->successes, 18);

  const ExperimentConfig& e3p = list[3];
  const int paper3p[] = {14, 12, 5};
  for (int k = 0; k < 3; ++k) {
    const ResolvedCondition& c = e3p.conditions[static_cast<std::size_t>(k)];
    EXPECT_DOUBLE_EQ(c.tracker.sigma_depth, 0.001 * (k + 1));
    EXPECT_DOUBLE_EQ(c.tracker.sigma_rotation, 0.001);
    EXPECT_EQ(c.paper->successes, paper3p[k]);
  }
  EXPECT_EQ(e3p.conditions[2].paper->failures[2], 14);  // 5 (1 F, 14 M)

  // The success surfaces: 6 x 5 grids, the component not varied held as in Experiment III.
  for (const char* file : {"surface_perturbation_depth", "surface_perturbation_orientation"}) {
    SCOPED_TRACE(file);
    const bool depth = std::string(file).find("depth") != std::string::npos;
    const ExperimentConfig s =
        loadExperiment((sourceDir() / "experiments" / (std::string(file) + ".yaml")).string());
    ASSERT_EQ(s.conditions.size(), 30u);
    EXPECT_GE(s.trials, 50);
    ASSERT_EQ(s.grid.size(), 2u);
    EXPECT_EQ(s.grid[0].key, "perturbation.magnitude");
    EXPECT_EQ(s.grid[1].key, depth ? "tracker.sigma_depth" : "tracker.sigma_rotation");
    const double noise_mm[] = {0, 0.5, 1, 2, 3};
    const double noise_rad[] = {0, 0.01, 0.03, 0.05, 0.07};
    int papers = 0;
    for (const ResolvedCondition& c : s.conditions) {
      EXPECT_EQ(c.executor.type, "lpc");
      EXPECT_NEAR(c.perturbation.magnitude, 0.1 * (c.index / 5 + 1), 1e-12);
      const std::size_t column = static_cast<std::size_t>(c.index % 5);
      EXPECT_DOUBLE_EQ(c.tracker.sigma_depth, depth ? noise_mm[column] * 1e-3 : 0.0001);
      EXPECT_DOUBLE_EQ(c.tracker.sigma_rotation, depth ? 0.001 : noise_rad[column]);
      papers += c.paper.has_value() ? 1 : 0;
    }
    EXPECT_EQ(papers, 7);
    EXPECT_EQ(s.conditions[5].paper->successes, 18);              // Table I, 0.2 rad
    EXPECT_EQ(s.conditions[9].paper->successes, depth ? 5 : 12);  // 3 mm / 0.07 rad
  }

  const ExperimentConfig smoke = loadExperiment((sourceDir() / "experiments/smoke.yaml").string());
  ASSERT_EQ(smoke.conditions.size(), 3u);
  EXPECT_EQ(smoke.trials, 6);
  EXPECT_EQ(smoke.conditions[0].executor.type, "open_loop");
  EXPECT_EQ(smoke.conditions[1].executor.type, "lpc");
  EXPECT_EQ(smoke.conditions[1].planner.max_iterations, 3000);
}

TEST_F(ConfigTest, StereoTrackerKeysAreReadAndGaussianRowsInheritThemUnused) {
  const ExperimentConfig c = loadExperiment(
      write("t.yaml",
            "name: v\n"
            "tracker: {type: stereo, width: 320, height: 240, image_noise: 4, blur: 0.8,\n"
            "          specular: 0.9, shininess: 0.7, hand_eye_rotation: 0.005,\n"
            "          hand_eye_translation: 0.001, mask_instruments: false, particles: 64,\n"
            "          lost_below: 0.4, retries: 2, retry_wait: 0.1}\n"
            "conditions:\n"
            "  - label: stereo\n"
            "  - label: gaussian\n"
            "    tracker: {type: gaussian, sigma_depth: 0.0006}\n"));
  const TrackerConfig& s = c.conditions[0].tracker;
  EXPECT_EQ(s.type, TrackerType::kStereo);
  EXPECT_EQ(s.width, 320);
  EXPECT_EQ(s.height, 240);
  EXPECT_DOUBLE_EQ(s.image_noise, 4.0);
  EXPECT_DOUBLE_EQ(s.blur, 0.8);
  ASSERT_TRUE(s.specular.has_value());
  EXPECT_DOUBLE_EQ(*s.specular, 0.9);
  EXPECT_DOUBLE_EQ(s.shininess, 0.7);
  EXPECT_DOUBLE_EQ(s.hand_eye_rotation, 0.005);
  EXPECT_DOUBLE_EQ(s.hand_eye_translation, 0.001);
  EXPECT_FALSE(s.mask_instruments);
  EXPECT_EQ(s.particles, 64);
  EXPECT_DOUBLE_EQ(s.lost_below, 0.4);
  EXPECT_EQ(s.retries, 2);
  EXPECT_DOUBLE_EQ(s.retry_wait, 0.1);
  const TrackerConfig& g = c.conditions[1].tracker;
  EXPECT_EQ(g.type, TrackerType::kGaussian);
  EXPECT_DOUBLE_EQ(g.sigma_depth, 0.0006);
  EXPECT_EQ(g.width, 320);  // inherited, unused by the Gaussian tracker
}

TEST_F(ConfigTest, TrackerDefaultsToTodaysGaussianTracker) {
  const ExperimentConfig c = loadExperiment(write("d.yaml", "name: d\nconditions: [{label: a}]\n"));
  const TrackerConfig& t = c.conditions[0].tracker;
  EXPECT_EQ(t.type, TrackerType::kGaussian);
  EXPECT_FALSE(t.specular.has_value());
  EXPECT_EQ(t.width, 640);
  EXPECT_EQ(t.height, 480);
  EXPECT_EQ(std::string(trackerTypeName(t.type)), "gaussian");
}

TEST_F(ConfigTest, BadTrackerKeysNameFileLineColumnAndKey) {
  std::string m =
      errorOf("name: t\ntracker: {type: stereo, sigma_depth: 0.001}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find(":2:38: key 'tracker.sigma_depth': not a key of the stereo tracker"),
            std::string::npos)
      << m;
  m = errorOf("name: t\nconditions:\n  - label: a\n    tracker: {type: gaussian, blur: 1}\n");
  EXPECT_NE(m.find("key 'conditions[0].tracker.blur': not a key of the gaussian tracker"),
            std::string::npos)
      << m;
  m = errorOf("name: t\ntracker: {type: sterio}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'tracker.type': expected one of gaussian, stereo, fused, got 'sterio'"),
            std::string::npos)
      << m;
  m = errorOf("name: t\ntracker: {width: 2000}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'tracker.width': must be in [64, 1280], got 2000"), std::string::npos) << m;
  m = errorOf("name: t\ntracker: {hand_eye_rotation: -0.1}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'tracker.hand_eye_rotation'"), std::string::npos) << m;
}

TEST_F(ConfigTest, FusedTrackerReadsTheStereoKeysAndItsOwnStrictly) {
  const ExperimentConfig c = loadExperiment(
      write("f.yaml",
            "name: f\n"
            "tracker: {type: fused, width: 320, min_confidence: 0.4, max_sigma_position: 0.004,\n"
            "          max_sigma_rotation: 0.25, process_sigma_position: 0.0005,\n"
            "          process_sigma_rotation: 0.01, handoff_sigma_rotation: 0.3}\n"
            "conditions: [{label: a}]\n"));
  const TrackerConfig& t = c.conditions[0].tracker;
  EXPECT_EQ(t.type, TrackerType::kFused);
  EXPECT_EQ(std::string(trackerTypeName(t.type)), "fused");
  EXPECT_EQ(t.width, 320);
  EXPECT_DOUBLE_EQ(t.min_confidence, 0.4);
  EXPECT_DOUBLE_EQ(t.max_sigma_position, 0.004);
  EXPECT_DOUBLE_EQ(t.max_sigma_rotation, 0.25);
  EXPECT_DOUBLE_EQ(t.process_sigma_position, 0.0005);
  EXPECT_DOUBLE_EQ(t.process_sigma_rotation, 0.01);
  EXPECT_DOUBLE_EQ(t.handoff_sigma_rotation, 0.3);
  std::string m =
      errorOf("name: t\ntracker: {type: stereo, min_confidence: 0.4}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'tracker.min_confidence': not a key of the stereo tracker"),
            std::string::npos)
      << m;
  m = errorOf("name: t\ntracker: {type: fused, sigma_depth: 0.001}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'tracker.sigma_depth': not a key of the fused tracker"), std::string::npos)
      << m;
  m = errorOf("name: t\ntracker: {type: fused, max_sigma_rotation: 2}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'tracker.max_sigma_rotation'"), std::string::npos) << m;
  m = errorOf("name: t\ntracker: {type: fused, gate: 3}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("tracker.gate"), std::string::npos) << m;
}

}  // namespace
}  // namespace needlebench::experiment
