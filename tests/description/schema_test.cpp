#include "description/schema.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "execution/registry.hpp"
#include "util/error.hpp"

namespace needlebench::description {
namespace {

const execution::ExecutorRegistry& builtins() { return execution::ExecutorRegistry::builtins(); }

// A valid value of `k` in the file's unit that differs from its default, as YAML.
std::string otherValue(const KeySpec& k, const SchemaValue& def) {
  auto inRange = [&k](double d) {
    const Range& r = k.range;
    if (std::isfinite(r.lo) && std::isfinite(r.hi))
      return (r.lo + r.hi) / 2 == d ? r.hi : (r.lo + r.hi) / 2;
    return d == 0 ? 1.0 : d * 2;
  };
  switch (k.type) {
    case KeyType::kNumber: {
      const double d = std::holds_alternative<double>(def) ? std::get<double>(def) / k.scale : 0.0;
      return formatNumber(inRange(d));
    }
    case KeyType::kInteger: {
      const long long d = std::get<long long>(def);
      return std::to_string(d == k.int_hi ? k.int_lo : std::min(k.int_hi, d + 1));
    }
    case KeyType::kBool:
      return std::get<bool>(def) ? "false" : "true";
    case KeyType::kChoice:
      for (const std::string& c : k.choices) {
        if (c != std::get<std::string>(def)) return c;
      }
      break;
    case KeyType::kNumberList: {
      const double v = std::isfinite(k.range.hi) ? k.range.hi / 4 : 1.0;
      std::string out = "[";
      for (std::size_t i = 0; i < std::max<std::size_t>(k.list_size, 1); ++i) {
        out += (i == 0 ? "" : ", ") + formatNumber(v);
      }
      return out + "]";
    }
    default:
      break;
  }
  ADD_FAILURE() << "no other value for " << k.key;
  return "";
}

class SchemaTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("nb_schema_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  ExperimentConfig load(const std::string& text) {
    const std::string path = (dir_ / "s.yaml").string();
    std::ofstream(path) << text;
    return loadExperiment(path);
  }
  std::filesystem::path dir_;
};

// Every key of every condition section: written in a condition with a value other than its
// default, it is read into the struct (the accessor sees the change) and echoed with it; the
// other keys keep their defaults. So the reader and the echo follow the one table.
TEST_F(SchemaTest, EveryConditionKeyIsReadAndEchoed) {
  int checked = 0;
  const ConditionSettings defaults;
  for (const SectionSpec& spec : conditionSchema()) {
    for (const KeySpec& k : spec.keys) {
      if (spec.registry_keys && k.key == spec.discriminator) continue;  // ExecutorTypes below
      if (spec.name == "perturbation" && k.key.rfind("p_", 0) == 0) continue;  // sum is 1: below
      ASSERT_TRUE(k.get) << spec.name << "." << k.key;
      const SchemaValue def = k.get(defaults);
      const std::string value = otherValue(k, def);
      const ExperimentConfig c = load("name: s\nconditions:\n  - label: a\n    " + spec.name +
                                      ": {" + k.key + ": " + value + "}\n");
      const ResolvedCondition& r = c.conditions[0];
      EXPECT_NE(k.get(r), def) << spec.name << "." << k.key << " = " << value;
      for (const EchoedSection& e : echoCondition(r)) {
        if (e.name != spec.name) continue;
        const auto it = std::find_if(e.values.begin(), e.values.end(),
                                     [&k](const auto& kv) { return kv.first == k.echo; });
        if (!k.belongsTo(trackerTypeName(r.tracker.type))) {
          EXPECT_EQ(it, e.values.end()) << k.key << " echoed for another tracker";
          continue;
        }
        ASSERT_NE(it, e.values.end()) << spec.name << "." << k.echo << " not echoed";
        EXPECT_EQ(it->second, k.get(r));
      }
      ++checked;
    }
  }
  EXPECT_GE(checked, 60);
}

TEST_F(SchemaTest, PerturbationWeightsAreReadTogether) {
  const ExperimentConfig c = load(
      "name: s\nperturbation: {p_normal: 0.2, p_radial: 0.3, p_tangent: 0.5}\n"
      "conditions:\n  - label: a\n");
  EXPECT_EQ(c.conditions[0].perturbation.p_radial, 0.3);
}

// The issue-18 drift: the planning budget was read but not echoed.
TEST(Schema, PlannerMaxIterationsIsEchoed) {
  ConditionSettings c;
  c.planner.max_iterations = 1234;
  bool found = false;
  for (const EchoedSection& e : echoCondition(c)) {
    for (const auto& [key, value] : e.values) {
      if (e.name == "planner" && key == "max_iterations") {
        found = true;
        EXPECT_EQ(value, SchemaValue(1234LL));
      }
    }
  }
  EXPECT_TRUE(found);
}

TEST(Schema, TrackerEchoFollowsItsType) {
  ConditionSettings c;
  c.tracker.type = TrackerType::kStereo;
  for (const EchoedSection& e : echoCondition(c)) {
    if (e.name != "tracker") continue;
    std::set<std::string> keys;
    for (const auto& kv : e.values) keys.insert(kv.first);
    EXPECT_TRUE(keys.count("width"));
    EXPECT_TRUE(keys.count("specular"));  // null: the scene's
    EXPECT_FALSE(keys.count("sigma_depth"));
  }
}

TEST(Schema, ExecutorEchoHoldsTheTypesParameters) {
  const ConditionSettings c;
  for (const EchoedSection& e : echoCondition(c)) {
    if (e.name != "executor") continue;
    ASSERT_GE(e.values.size(), 3u);
    EXPECT_EQ(e.values[0].first, "type");
    EXPECT_EQ(e.values[0].second, SchemaValue(std::string("lpc")));
    EXPECT_EQ(e.values[1].first, "privileged");
    EXPECT_EQ(e.values[2].first, "epsilon_position");
  }
}

TEST(Schema, SectionKeysComeFromTheTable) {
  EXPECT_EQ(conditionSectionNames(),
            (std::vector<std::string>{"needle", "grasp", "grasp_set", "planner", "executor",
                                      "simulation", "motion", "calibration", "perturbation",
                                      "scene", "tracker", "tolerance"}));
  const auto tracker = sectionKeys("tracker", builtins());
  EXPECT_EQ(tracker.front(), "type");
  EXPECT_EQ(tracker.size(), 24u);  // with `tools` (tool localization)
  const auto executor = sectionKeys("executor", builtins());
  EXPECT_EQ(executor[0], "type");
  EXPECT_EQ(executor[1], "privileged");
  EXPECT_NE(std::find(executor.begin(), executor.end(), "max_iterations"), executor.end());
  EXPECT_TRUE(sectionKeys("nope", builtins()).empty());
  const auto top = documentKeys("");
  EXPECT_EQ(top[3], "trials");
  EXPECT_EQ(top[4], "needle");
  EXPECT_EQ(top.back(), "paper_points");
  EXPECT_EQ(documentKeys("conditions[]").front(), "label");
  EXPECT_EQ(documentKeys("conditions[]").back(), "paper");
  EXPECT_EQ(documentKeys("paper_points[]"),
            (std::vector<std::string>{"at", "successes", "trials", "failures"}));
}

// The reference names every key, with its default in the file's unit.
TEST(Schema, MarkdownListsEveryKey) {
  const std::string md = schemaMarkdown(builtins());
  for (const SectionSpec& spec : conditionSchema()) {
    EXPECT_NE(md.find("**`" + spec.name + ":`**"), std::string::npos) << spec.name;
    for (const KeySpec& k : spec.keys) {
      EXPECT_NE(md.find("| `" + k.key + "`"), std::string::npos) << spec.name << "." << k.key;
    }
  }
  for (const SectionSpec& spec : documentSchema()) {
    for (const KeySpec& k : spec.keys) {
      EXPECT_NE(md.find("`" + k.key + "`"), std::string::npos) << spec.name << "." << k.key;
    }
  }
  EXPECT_NE(md.find("| `arc_deg` | number | 180 | deg | in [90, 300] | `arc_rad` |"),
            std::string::npos);
  EXPECT_NE(md.find("| `max_iterations` | integer | 3000 |  | in [10, 10000000] | "
                    "`max_iterations` |"),
            std::string::npos);
  EXPECT_NE(md.find("| `depth_mm` | number list | [4] | mm |"), std::string::npos);
  EXPECT_NE(md.find("| `specular` | number | the scene's |"), std::string::npos);
  EXPECT_NE(md.find("| `type` | choice | `lpc` |  | open_loop, lpc, global_replan |"),
            std::string::npos);
  EXPECT_NE(md.find("| `master_seed` | uint64 | 2020 |"), std::string::npos);
}

TEST(Schema, ChoiceMessages) {
  // Two values read "A or B"; a discriminator lists its variants ("one of").
  const YAML::Node root = YAML::Load("perturbation: {mode: x}\ntracker: {type: y}\n");
  ConditionSettings c;
  try {
    applySections(Section("f.yaml", root, "", conditionSectionNames()), c, builtins());
    ADD_FAILURE();
  } catch (const util::InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "f.yaml:1:22: key 'perturbation.mode': expected injected or physical, got 'x'");
  }
  const YAML::Node t = YAML::Load("tracker: {type: y}\n");
  try {
    applySections(Section("f.yaml", t, "", conditionSectionNames()), c, builtins());
    ADD_FAILURE();
  } catch (const util::InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "f.yaml:1:17: key 'tracker.type': expected one of gaussian, stereo, fused, got 'y'");
  }
}

}  // namespace
}  // namespace needlebench::description
