// experiment_list.cpp: experiment files, text and list files; the shipped experiments load.
#include "description/config.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "config_fixture.hpp"
#include "util/error.hpp"

namespace needlebench::description {
namespace {

class ExperimentListTest : public ConfigTest {};

TEST_F(ExperimentListTest, MissingFile) {
  const std::string path = (dir_ / "nope.yaml").string();
  try {
    loadExperiment(path);
    FAIL();
  } catch (const util::InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": cannot open");
  }
  EXPECT_THROW(loadExperimentList(path), util::InputError);
}

TEST_F(ExperimentListTest, ListFiles) {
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

TEST_F(ExperimentListTest, TextLoadsLikeTheFileAndKeepsItsContent) {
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

TEST_F(ExperimentListTest, AFileNameThatIsNotUtf8IsRefused) {
  const std::string path = write("bad\xB1.yaml", "name: a\nconditions: [{label: x}]\n");
  try {
    loadExperimentList(path);
    FAIL();
  } catch (const util::InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": the file name is not valid UTF-8");
  }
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

// Defects the fuzzer found (scripts/fuzz): each is refused with its file, line:col and key.
TEST_F(ExperimentListTest, UnreadableIncludesAndEmptyDocumentsAreLocated) {
  auto listError = [&](const std::string& text) -> std::string {
    try {
      loadExperimentList(write("l.yaml", text));
    } catch (const util::InputError& e) {
      return e.what();
    }
    ADD_FAILURE() << "no error for:\n" << text;
    return "";
  };
  std::string m = listError("include: [missing.yaml]\n");
  EXPECT_NE(m.find("l.yaml:1:11: key 'include[0]': "), std::string::npos) << m;
  EXPECT_NE(m.find("missing.yaml: cannot open"), std::string::npos) << m;
  // A device is never read (it would be read forever).
  m = listError("include: [/dev/zero]\n");
  EXPECT_NE(m.find("l.yaml:1:11: key 'include[0]': /dev/zero: not a regular file"),
            std::string::npos)
      << m;
  fs::create_directories(dir_ / "d");
  m = listError("include: [d]\n");
  EXPECT_NE(m.find("not a regular file"), std::string::npos) << m;
  m = errorOf("");
  EXPECT_NE(m.find("e.yaml:1:1: expected a mapping"), std::string::npos) << m;
  m = errorOf("# only a comment\n");
  EXPECT_NE(m.find("e.yaml:1:1: expected a mapping"), std::string::npos) << m;
}

}  // namespace
}  // namespace needlebench::description
