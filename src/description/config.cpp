// The experiment document: its top-level keys, the conditions (written out or from a grid), the
// paper's figures and the report settings. The condition sections are read by the schema
// (schema.cpp), grids by grid.cpp, list files by experiment_list.cpp, --set by overrides.cpp.
#include "description/config.hpp"

#include <string>
#include <utility>

#include "description/document.hpp"
#include "description/grid.hpp"
#include "description/schema.hpp"
#include "execution/registry.hpp"
#include "util/error.hpp"

namespace needlebench::description {

ExecutorConfig::ExecutorConfig()
    : parameters(execution::ExecutorRegistry::builtins().find("lpc")->defaults()) {}

bool reobserves(const ExecutorConfig& c) {
  if (!c.parameters.has("reobserve")) return false;
  const execution::ParameterValue& v = c.parameters.value("reobserve");
  return std::holds_alternative<bool>(v) && std::get<bool>(v);
}

const char* trackerTypeName(TrackerType type) {
  if (type == TrackerType::kFused) return "fused";
  return type == TrackerType::kStereo ? "stereo" : "gaussian";
}

namespace {

bool validName(const std::string& name) {
  if (name.empty() || name == "." || name == ".." || name == "plots") return false;
  for (char ch : name) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') ||
                    (ch >= '0' && ch <= '9') || ch == '_' || ch == '-' || ch == '.';
    if (!ok) return false;
  }
  return true;
}

void parseReport(const Section& s, ReportConfig& r) {
  readDocumentKey(s, documentKey("report", "column"), r.column);
  if (s.has("control")) {
    const Section c(s.file(), s.get("control"), s.keyPath("control"),
                    documentKeys("report.control"));
    ControlConfig control;
    c.require("label");
    readDocumentKey(c, documentKey("report.control", "label"), control.label);
    c.require("trials");
    readDocumentKey(c, documentKey("report.control", "trials"), control.trials);
    c.require("successes");
    c.readInt("successes", control.successes, 0, control.trials);
    std::string experiment;
    if (readDocumentKey(c, documentKey("report.control", "experiment"), experiment)) {
      control.experiment = experiment;
    }
    readDocumentKey(c, documentKey("report.control", "condition"), control.condition);
    r.control = control;
  }
  if (s.has("control_condition")) {
    if (r.control) s.fail("control_condition", "give either 'control' or 'control_condition'");
    int index = 0;
    readDocumentKey(s, documentKey("report", "control_condition"), index);
    r.control_condition = index;
  }
}

// The hand-written `conditions:` list.
std::vector<ResolvedCondition> readConditions(const Section& top, const ConditionSettings& base,
                                              int trials, const execution::ExecutorRegistry& reg) {
  const std::string& file = top.file();
  const YAML::Node list = top.get("conditions");
  if (!list.IsSequence()) {
    top.fail("conditions", "expected a list of conditions, got " + describe(list));
  }
  if (list.size() < 1 || list.size() > static_cast<std::size_t>(kMaxConditions)) {
    top.fail("conditions", "must hold 1 to " + std::to_string(kMaxConditions) +
                               " conditions, got " + std::to_string(list.size()));
  }
  std::vector<ResolvedCondition> conditions;
  for (std::size_t k = 0; k < list.size(); ++k) {
    const Section cs(file, list[k], "conditions[" + std::to_string(k) + "]",
                     documentKeys("conditions[]"));
    ResolvedCondition c;
    c.index = static_cast<int>(k);
    cs.require("label");
    readDocumentKey(cs, documentKey("conditions[]", "label"), c.label);
    if (c.label.empty()) cs.fail("label", "must not be empty");
    ConditionSettings& settings = c;
    settings = base;
    applySections(cs, settings, reg);
    if (cs.has("paper")) {
      c.paper = parsePaper(
          Section(file, cs.get("paper"), cs.keyPath("paper"), documentKeys("paper")), trials);
    }
    conditions.push_back(std::move(c));
  }
  return conditions;
}

}  // namespace

PaperFigures parsePaper(const Section& s, int default_trials) {
  PaperFigures p;
  p.trials = default_trials;
  readDocumentKey(s, documentKey("paper", "trials"), p.trials);
  s.require("successes");
  s.readInt("successes", p.successes, 0, p.trials);
  const Section failures(s.file(), s.get("failures"), s.keyPath("failures"),
                         documentKeys("paper.failures"));
  int sum = 0;
  for (std::size_t i = 0; i < kFailureCodes.size(); ++i) {
    const std::string code(1, kFailureCodes[i]);
    readDocumentKey(failures, documentKey("paper.failures", code), p.failures[i]);
    sum += p.failures[i];
  }
  if (sum > p.trials - p.successes) {
    failAt(s.file(), failures.mark(), failures.path(),
           "failures sum to " + std::to_string(sum) + " but only " +
               std::to_string(p.trials - p.successes) + " trials failed");
  }
  return p;
}

ExperimentConfig parseExperimentNode(const std::string& file, const std::string& text,
                                     const YAML::Node& root,
                                     const execution::ExecutorRegistry& reg) {
  if (!root.IsMap()) {
    // An empty document (no node, so no mark) is refused at its first line.
    const std::string where = root.Mark().is_null() ? file + ":1:1" : location(file, root.Mark());
    throw util::InputError(where + ": expected a mapping with 'name' and 'conditions', got " +
                           describe(root));
  }
  if (invalidUtf8At(file)) {
    // The summaries (JSON) name the file they came from.
    throw util::InputError(file + ": the file name is not valid UTF-8");
  }
  const Section top(file, root, "", documentKeys(""));
  ExperimentConfig config;
  config.source = file;
  config.source_text = text;
  top.require("name");
  readDocumentKey(top, documentKey("", "name"), config.name);
  if (!validName(config.name)) {
    top.fail("name", "'" + config.name +
                         "' is not a valid directory name (letters, digits, '_', '-', '.')");
  }
  config.title = config.name;
  readDocumentKey(top, documentKey("", "title"), config.title);
  readDocumentKey(top, documentKey("", "master_seed"), config.master_seed);
  readDocumentKey(top, documentKey("", "trials"), config.trials);

  ConditionSettings base;
  applySections(top, base, reg);

  if (top.has("grid")) {
    if (top.has("conditions")) {
      top.fail("conditions", "give either 'conditions' or 'grid', not both");
    }
    const std::vector<GridKey> keys = readGridKeys(top, base, reg);
    config.conditions = expandGrid(top, keys, base, reg);
    config.grid = gridAxes(keys);
    if (top.has("paper_points")) readPaperPoints(top, keys, config);
  } else {
    if (top.has("paper_points")) {
      top.fail("paper_points", "belongs to a 'grid' (a condition has its own 'paper')");
    }
    if (!top.has("conditions")) top.fail("conditions", "required key missing (or give 'grid')");
    config.conditions = readConditions(top, base, config.trials, reg);
  }

  const Section report(file, top.get("report"), "report", documentKeys("report"));
  parseReport(report, config.report);
  if (config.report.control_condition &&
      *config.report.control_condition >= static_cast<int>(config.conditions.size())) {
    report.fail("control_condition", "must name one of the " +
                                         std::to_string(config.conditions.size()) +
                                         " conditions (0-based), got " +
                                         std::to_string(*config.report.control_condition));
  }
  return config;
}

}  // namespace needlebench::description
