#include "reports/report.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "description/schema.hpp"
#include "runner/provenance.hpp"

namespace needlebench::reports {
namespace {

namespace fs = std::filesystem;

description::FailureCounts counts(int f, int i, int m, int d = 0, int t = 0, int e = 0) {
  return {f, i, m, d, t, e};
}

TEST(SuccessesCell, PaperFormat) {
  EXPECT_EQ(successesCell(13, counts(2, 5, 0)), "13 (2 F, 5 I)");
  EXPECT_EQ(successesCell(20, counts(0, 0, 0)), "20");
  EXPECT_EQ(successesCell(19, counts(1, 0, 0)), "19 (1 F)");
  EXPECT_EQ(successesCell(5, counts(1, 0, 14)), "5 (1 F, 14 M)");
  EXPECT_EQ(successesCell(0, counts(0, 1, 0, 2, 3, 4)), "0 (1 I, 2 D, 3 T, 4 E)");
}

// Records with the given outcomes for condition k (trial indices from 0).
std::vector<runner::TrialRecord> recordsOf(int k, const std::string& codes) {
  std::vector<runner::TrialRecord> records;
  for (std::size_t i = 0; i < codes.size(); ++i) {
    runner::TrialRecord r;
    r.condition = k;
    r.trial = static_cast<int>(i);
    r.outcome = *runner::outcomeFromCode(codes[i]);
    r.handoffs = 2;
    records.push_back(r);
  }
  return records;
}

description::ExperimentConfig tableTwoConfig() {
  description::ExperimentConfig c;
  c.name = "exp3_orientation_noise";
  c.title = "TABLE II: Tolerance to Orientation Noise";
  c.source = "experiments/exp3_orientation_noise.yaml";
  c.trials = 20;
  c.report.column = "Level of Noise (rad)";
  c.report.control = description::ControlConfig{"Table I, 0.2 rad", 18, 20, std::nullopt, 0};
  const char* labels[] = {"0.01", "0.03", "0.07"};
  const description::PaperFigures paper[] = {
      {19, 20, counts(1, 0, 0)}, {13, 20, counts(2, 5, 0)}, {12, 20, counts(1, 7, 0)}};
  for (int k = 0; k < 3; ++k) {
    description::ResolvedCondition rc;
    rc.index = k;
    rc.label = labels[k];
    rc.paper = paper[k];
    c.conditions.push_back(rc);
  }
  return c;
}

std::vector<runner::TrialRecord> tableTwoRecords() {
  std::vector<runner::TrialRecord> all;
  for (const auto& part :
       {recordsOf(0, "SSSSSSSSSSSSSSSSSSSF"), recordsOf(1, "SSSSSSSSSSSSSFFIIIII"),
        recordsOf(2, "SSSSSSSSSSSSFIIIIIII")}) {
    all.insert(all.end(), part.begin(), part.end());
  }
  return all;
}

TEST(Summarize, CountsRatesIntervalsAndChange) {
  const ExperimentSummary s = summarize(tableTwoConfig(), tableTwoRecords(), runner::Metadata{});
  ASSERT_EQ(s.conditions.size(), 3u);
  EXPECT_TRUE(s.complete);
  const ConditionSummary& c1 = s.conditions[1];
  EXPECT_EQ(c1.n, 20);
  EXPECT_EQ(c1.successes, 13);
  EXPECT_EQ(c1.failures[0], 2);
  EXPECT_EQ(c1.failures[1], 5);
  EXPECT_DOUBLE_EQ(c1.rate, 0.65);
  EXPECT_NEAR(c1.wilson.low, 0.433, 5e-4);
  EXPECT_NEAR(c1.wilson.high, 0.819, 5e-4);
  ASSERT_TRUE(c1.change_pp.has_value());
  EXPECT_NEAR(*c1.change_pp, -25.0, 1e-9);
  EXPECT_NEAR(*s.conditions[0].change_pp, 5.0, 1e-9);
  EXPECT_NEAR(*s.conditions[2].paper_change_pp, -30.0, 1e-9);
  EXPECT_EQ(s.control->source, "paper");
  EXPECT_DOUBLE_EQ(c1.means.handoffs, 2.0);
}

TEST(Summarize, IgnoresDuplicatesAndTrialsBeyondConfig) {
  description::ExperimentConfig config = tableTwoConfig();
  config.trials = 3;
  std::vector<runner::TrialRecord> records = recordsOf(0, "SFSSSS");  // trials 3..5 are beyond
  records.push_back(records[1]);                                      // duplicate
  const ExperimentSummary s = summarize(config, records, runner::Metadata{});
  EXPECT_EQ(s.conditions[0].n, 3);
  EXPECT_EQ(s.conditions[0].successes, 2);
  EXPECT_EQ(s.conditions[1].n, 0);
  EXPECT_FALSE(s.complete);
  EXPECT_FALSE(s.conditions[1].change_pp.has_value());
}

TEST(Summarize, ControlCondition) {
  description::ExperimentConfig config = tableTwoConfig();
  config.report.control.reset();
  config.report.control_condition = 0;
  const ExperimentSummary s = summarize(config, tableTwoRecords(), runner::Metadata{});
  ASSERT_TRUE(s.control.has_value());
  EXPECT_EQ(s.control->source, "condition");
  EXPECT_TRUE(s.conditions[0].is_control);
  EXPECT_NEAR(*s.conditions[1].change_pp, -30.0, 1e-9);  // 65 - 95
  EXPECT_NEAR(*s.conditions[1].paper_change_pp, -30.0, 1e-9);
  const std::string md = markdownSummary(s);
  EXPECT_NE(md.find("| 0.01 | 19 (1 F) | 95 | [76.4, 99.1] | control |"), std::string::npos) << md;
}

TEST(Summarize, MeasuredControlFallsBackToPaper) {
  description::ExperimentConfig config = tableTwoConfig();
  config.report.control->experiment = "exp2_perturbation";
  ControlLookup lookup = [](const std::string& experiment,
                            int condition) -> std::optional<MeasuredCount> {
    if (experiment == "exp2_perturbation" && condition == 0) return MeasuredCount{16, 20};
    return std::nullopt;
  };
  ExperimentSummary s = summarize(config, tableTwoRecords(), runner::Metadata{}, lookup);
  EXPECT_EQ(s.control->source, "measured");
  EXPECT_NEAR(*s.conditions[1].change_pp, -15.0, 1e-9);        // 65 - 80
  EXPECT_NEAR(*s.conditions[1].paper_change_pp, -25.0, 1e-9);  // paper: 65 - 90
  EXPECT_NE(markdownSummary(s).find("as measured in this run"), std::string::npos);
  config.report.control->experiment = "missing";
  s = summarize(config, tableTwoRecords(), runner::Metadata{}, lookup);
  EXPECT_EQ(s.control->source, "paper");
  EXPECT_NEAR(*s.conditions[1].change_pp, -25.0, 1e-9);
}

TEST(Writers, MarkdownShapedLikeThePaper) {
  runner::Metadata m;
  m.git_revision = "0123abcd";
  m.mujoco_version = "2.2.2";
  m.ompl_version = "1.5.2";
  m.compiler = "GNU-12.2.0";
  m.jobs = 4;
  m.wall_time = 75;
  m.date = "2024-01-01T00:00:00Z";
  const std::string md = markdownSummary(summarize(tableTwoConfig(), tableTwoRecords(), m));
  EXPECT_NE(md.find("### TABLE II: Tolerance to Orientation Noise\n"), std::string::npos) << md;
  EXPECT_NE(md.find("| Level of Noise (rad) | Successes | Success rate (%) | Wilson 95% CI | "
                    "Change (%-points) | Paper | Paper rate (%) |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| 0.03 | 13 (2 F, 5 I) | 65 | [43.3, 81.9] | -25 | 13 (2 F, 5 I) | 65 |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| 0.01 | 19 (1 F) | 95 | [76.4, 99.1] | +5 | 19 (1 F) | 95 |"),
            std::string::npos)
      << md;
  const std::string physics = runner::experimentFingerprint(tableTwoConfig());
  EXPECT_NE(md.find("git 0123abcd, physics " + physics +
                    ", MuJoCo 2.2.2, OMPL 1.5.2, GNU-12.2.0, 4 jobs, wall time 1:15"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("as published (18 of 20, 90%)"), std::string::npos) << md;
  EXPECT_EQ(md.find("Privileged"), std::string::npos) << md;

  // An uncommitted tree, --set settings and a privileged condition are said.
  m.source_state = "diff:00ff00ff00ff00ff";
  m.settings = {"simulation.timestep=0.0005"};
  description::ExperimentConfig privileged = tableTwoConfig();
  privileged.conditions[1].executor.privileged = true;
  const ExperimentSummary s = summarize(privileged, tableTwoRecords(), m);
  const std::string md2 = markdownSummary(s);
  EXPECT_NE(md2.find("git 0123abcd (diff:00ff00ff00ff00ff), physics " + physics +
                     ", --set simulation.timestep=0.0005, MuJoCo"),
            std::string::npos)
      << md2;
  EXPECT_NE(md2.find("**Privileged**: the executor of 0.03 read the simulation's truth"),
            std::string::npos)
      << md2;
  const nlohmann::json j = nlohmann::json::parse(jsonSummary(s));
  EXPECT_EQ(j["experiment"]["physics_fingerprint"], physics);
  EXPECT_EQ(j["experiment"]["privileged"], true);
  EXPECT_EQ(j["conditions"][1]["config"]["executor"]["privileged"], true);
  EXPECT_EQ(j["conditions"][0]["physics_fingerprint"],
            runner::conditionFingerprint(s.conditions[0].config));
  EXPECT_EQ(j["metadata"]["source_state"], "diff:00ff00ff00ff00ff");
  EXPECT_EQ(j["metadata"]["settings"][0], "simulation.timestep=0.0005");
}

TEST(Writers, IncompleteRowsAndNoPaper) {
  description::ExperimentConfig config = tableTwoConfig();
  for (description::ResolvedCondition& c : config.conditions) c.paper.reset();
  config.report.control.reset();
  const std::string md =
      markdownSummary(summarize(config, recordsOf(0, "SSF"), runner::Metadata{}));
  // Without a control and without paper figures, those columns are left out.
  EXPECT_NE(md.find("| Level of Noise (rad) | Successes | Success rate (%) | Wilson 95% CI |\n"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| 0.01 | 2 (1 F) | 66.7 | [20.8, 93.9] |\n"), std::string::npos) << md;
  EXPECT_NE(md.find("| 0.03 | — | — | — |\n"), std::string::npos) << md;
  EXPECT_NE(md.find("**Incomplete**"), std::string::npos) << md;
}

TEST(Writers, CsvHasOneColumnPerCount) {
  description::ExperimentConfig config = tableTwoConfig();
  config.conditions[0].label = "a, \"b\"";
  const std::string csv = csvSummary(summarize(config, tableTwoRecords(), runner::Metadata{}));
  std::istringstream in(csv);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("experiment,condition,label,trials,n,successes,F,I,M,D,T,E,rate,"
                         "wilson_low,wilson_high,change_pp,",
                         0),
            0u)
      << header;
  std::string row;
  std::getline(in, row);
  EXPECT_EQ(row.rfind("exp3_orientation_noise,0,\"a, \"\"b\"\"\",20,20,19,1,0,0,0,0,0,0.95,", 0),
            0u)
      << row;
  int rows = 1;
  while (std::getline(in, row)) ++rows;
  EXPECT_EQ(rows, 3);
}

TEST(Writers, JsonHoldsEverything) {
  runner::Metadata m;
  m.git_revision = "rev";
  m.master_seed = 2020;
  m.trials = 20;
  const nlohmann::json j =
      nlohmann::json::parse(jsonSummary(summarize(tableTwoConfig(), tableTwoRecords(), m)));
  EXPECT_EQ(j["experiment"]["name"], "exp3_orientation_noise");
  EXPECT_EQ(j["experiment"]["complete"], true);
  EXPECT_EQ(j["metadata"]["git_revision"], "rev");
  EXPECT_EQ(j["metadata"]["master_seed"], 2020);
  EXPECT_EQ(j["control"]["successes"], 18);
  const auto& c = j["conditions"][1];
  EXPECT_EQ(c["successes"], 13);
  EXPECT_EQ(c["failures"]["I"], 5);
  EXPECT_EQ(c["successes_cell"], "13 (2 F, 5 I)");
  EXPECT_NEAR(c["wilson"]["low"].get<double>(), 0.433, 5e-4);
  EXPECT_NEAR(c["change_pp"].get<double>(), -25.0, 1e-9);
  EXPECT_EQ(c["paper"]["successes"], 13);
  EXPECT_EQ(c["config"]["executor"]["type"], "lpc");
  EXPECT_TRUE(c["config"]["tracker"].contains("sigma_rotation"));
  EXPECT_FALSE(j["experiment"].contains("grid"));  // hand-written conditions

  description::ExperimentConfig grid = tableTwoConfig();
  grid.grid = {{"tracker.sigma_rotation", {"0.01", "0.03", "0.07"}}};
  const nlohmann::json g = nlohmann::json::parse(jsonSummary(summarize(grid, {}, m)));
  ASSERT_EQ(g["experiment"]["grid"].size(), 1u);
  EXPECT_EQ(g["experiment"]["grid"][0]["key"], "tracker.sigma_rotation");
  EXPECT_EQ(g["experiment"]["grid"][0]["values"][2], "0.07");
}

// The value at `path` of `j` ("a.b", "conditions[].config" = the first element), or null.
const nlohmann::json* at(const nlohmann::json& j, const std::string& path) {
  const nlohmann::json* node = &j;
  std::size_t start = 0;
  while (start <= path.size()) {
    const std::size_t dot = path.find('.', start);
    std::string part =
        path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    const bool first = part.size() > 2 && part.compare(part.size() - 2, 2, "[]") == 0;
    if (first) part.resize(part.size() - 2);
    if (!node->is_object() || !node->contains(part)) return nullptr;
    node = &(*node)[part];
    if (first) {
      if (!node->is_array() || node->empty()) return nullptr;
      node = &(*node)[0];
    }
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return node;
}

// summary.json holds what the schema says it echoes, under the names it gives: every key of
// every condition section (planner.max_iterations included, issue 18), with the value the
// condition has, and every document key at its path.
TEST(Writers, JsonEchoesEverySchemaKey) {
  description::ExperimentConfig config = tableTwoConfig();
  config.grid = {{"tracker.sigma_rotation", {"0.01", "0.03", "0.07"}}};
  config.conditions[0].planner.max_iterations = 1234;
  config.conditions[0].needle.arc_rad = 3.0;
  const nlohmann::json j =
      nlohmann::json::parse(jsonSummary(summarize(config, tableTwoRecords(), runner::Metadata{})));
  const nlohmann::json& echoed = j["conditions"][0]["config"];
  EXPECT_EQ(echoed["planner"]["max_iterations"], 1234);
  EXPECT_EQ(echoed["needle"]["arc_rad"], 3.0);  // SI, under the SI name
  int keys = 0;
  for (const description::SectionSpec& spec : description::conditionSchema()) {
    ASSERT_TRUE(echoed.contains(spec.name)) << spec.name;
    for (const description::KeySpec& k : spec.keys) {
      if (!k.belongsTo("gaussian")) {
        EXPECT_FALSE(echoed[spec.name].contains(k.echo)) << k.echo;  // a stereo key
        continue;
      }
      ASSERT_TRUE(echoed[spec.name].contains(k.echo)) << spec.name << "." << k.echo;
      ++keys;
    }
  }
  EXPECT_GE(keys, 50);
  for (const description::SectionSpec& spec : description::documentSchema()) {
    for (const description::KeySpec& k : spec.keys) {
      if (k.echo.empty()) continue;
      EXPECT_NE(at(j, k.echo), nullptr) << spec.name << "." << k.key << " -> " << k.echo;
    }
  }
}

TEST(Writers, SummariesAreWrittenAsFiles) {
  const fs::path dir = fs::temp_directory_path() / ("nb_report_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  writeSummaries(dir / "exp", summarize(tableTwoConfig(), tableTwoRecords(), runner::Metadata{}));
  for (const char* name : {"summary.md", "summary.csv", "summary.json"}) {
    EXPECT_TRUE(fs::exists(dir / "exp" / name)) << name;
  }
  fs::remove_all(dir);
}

runner::ReleaseMotion physicalRelease(int handoff, int arm, double angle, double normal,
                                      double radial, double tangent, double displacement) {
  runner::ReleaseMotion m;
  m.handoff = handoff;
  m.arm = arm;
  m.angle = angle;
  m.normal = normal;
  m.radial = radial;
  m.tangent = tangent;
  m.displacement = displacement;
  return m;
}

runner::ReleaseMotion injectedRelease(const std::string& axis, double drawn, double applied,
                                      const std::string& stopped_by = "") {
  runner::ReleaseMotion m = physicalRelease(1, 1, applied, 0, 0, 1, 0.0);
  m.injected = true;
  m.axis = axis;
  m.drawn = drawn;
  m.applied = applied;
  m.stopped_by = stopped_by;
  return m;
}

// Releases without an injected perturbation make the snap statistics; injected ones are only
// counted. Shares are angle-weighted.
TEST(ReleaseStats, PhysicalReleasesOnlyWithAngleWeightedShares) {
  description::ExperimentConfig c = tableTwoConfig();
  std::vector<runner::TrialRecord> records = recordsOf(0, "SSF");
  records[0].releases = {physicalRelease(1, 1, 0.01, 1, 0, 0, 0.0001),
                         injectedRelease("radial", 0.2, 0.2)};
  records[0].releases[1].handoff = 2;
  records[1].releases = {physicalRelease(1, 0, 0.03, 0, 0, 1, 0.0003)};
  records[2].releases = {physicalRelease(1, 1, 0.02, 0.5, 0.5, 0, 0.0002)};
  // The closures' own re-orientation beside the snap; a missed closure (no release) is left out.
  records[0].releases[0].closure.angle = 0.004;
  records[1].releases[0].closure.angle = 0.002;
  records[2].releases[0].closure.angle = 0.006;
  runner::ReleaseMotion missed;
  missed.released = false;
  missed.stopped = "M";
  missed.closure.angle = 0.5;
  records[2].releases.push_back(missed);
  const ExperimentSummary s = summarize(c, records, runner::Metadata{});
  const ReleaseStats& r = s.conditions[0].releases;
  EXPECT_EQ(r.n, 3);
  EXPECT_EQ(r.injected, 1);
  EXPECT_DOUBLE_EQ(r.median, 0.02);
  EXPECT_DOUBLE_EQ(r.max, 0.03);
  EXPECT_NEAR(r.normal, (0.01 + 0.01) / 0.06, 1e-12);
  EXPECT_NEAR(r.radial, 0.01 / 0.06, 1e-12);
  EXPECT_NEAR(r.tangent, 0.03 / 0.06, 1e-12);
  EXPECT_NEAR(r.median_displacement, 0.0002, 1e-15);
  EXPECT_DOUBLE_EQ(r.median_closure, 0.004);
  EXPECT_EQ(s.conditions[1].releases.n, 0);
  const std::string md = markdownSummary(s);
  EXPECT_NE(
      md.find(
          "| 0.01 | 0.00 | 3 | 0.0200 | 0.0300 | 0.0300 | 0.33 / 0.17 / 0.50 | 0.200 | 0.0040 |"),
      std::string::npos)
      << md;
  const auto j = nlohmann::json::parse(jsonSummary(s));
  EXPECT_EQ(j["conditions"][0]["releases"]["n"], 3);
  EXPECT_EQ(j["conditions"][0]["releases"]["injected"], 1);
  // A summary without any physical release has no snap table.
  EXPECT_EQ(
      markdownSummary(summarize(c, recordsOf(0, "SS"), runner::Metadata{})).find("physical snap"),
      std::string::npos);
}

// The injected perturbations as applied, per condition: median, the share below theta/2 (all,
// and of those no obstacle stopped), the share stopped and the axis shares; in all three writers.
TEST(PerturbationStats, AppliedAnglesStopsAndAxes) {
  description::ExperimentConfig c = tableTwoConfig();
  c.conditions[0].perturbation.magnitude = 0.2;
  std::vector<runner::TrialRecord> records = recordsOf(0, "SSF");
  records[0].releases = {injectedRelease("normal", 0.205, 0.205),
                         injectedRelease("tangent", 0.195, 0.05, "psm1_clevis")};
  records[1].releases = {injectedRelease("normal", 0.199, 0.199),
                         physicalRelease(2, 0, 0.001, 1, 0, 0, 0.0)};
  records[2].releases = {injectedRelease("radial", 0.21, 0.09),
                         injectedRelease("tangent", 0.2, 0.2)};
  const ExperimentSummary s = summarize(c, records, runner::Metadata{});
  const PerturbationStats& p = s.conditions[0].perturbation;
  EXPECT_EQ(p.n, 5);
  EXPECT_DOUBLE_EQ(p.median_applied, 0.199);
  EXPECT_DOUBLE_EQ(p.below_half, 2.0 / 5.0);  // 0.05 (stopped) and 0.09
  EXPECT_DOUBLE_EQ(p.stopped, 1.0 / 5.0);
  EXPECT_DOUBLE_EQ(p.below_half_free, 1.0 / 4.0);  // 0.09 of the four free ones
  EXPECT_DOUBLE_EQ(p.normal, 2.0 / 5.0);
  EXPECT_DOUBLE_EQ(p.radial, 1.0 / 5.0);
  EXPECT_DOUBLE_EQ(p.tangent, 2.0 / 5.0);
  EXPECT_EQ(s.conditions[0].releases.n, 1);  // the physical one
  EXPECT_EQ(s.conditions[1].perturbation.n, 0);
  const std::string md = markdownSummary(s);
  EXPECT_NE(md.find(" | contact | 5 | 0.1990 | 40.0 % | 20.0 % | 25.0 % | 0.40 / 0.20 / 0.40 |"),
            std::string::npos)
      << md;
  const auto j = nlohmann::json::parse(jsonSummary(s));
  EXPECT_EQ(j["conditions"][0]["perturbation"]["n"], 5);
  EXPECT_DOUBLE_EQ(j["conditions"][0]["perturbation"]["share_below_half_free"].get<double>(), 0.25);
  EXPECT_EQ(j["conditions"][0]["config"]["perturbation"]["hold"], "contact");
  const std::string csv = csvSummary(s);
  EXPECT_NE(csv.find(",contact,5,0.199,0.4,0.2,0.25,0.4,0.2,0.4,"), std::string::npos) << csv;
  // Without injected perturbations there is no such table.
  EXPECT_EQ(
      markdownSummary(summarize(c, recordsOf(0, "SS"), runner::Metadata{})).find("as applied"),
      std::string::npos);
}

}  // namespace
}  // namespace needlebench::reports
