#include "description/grid.hpp"

#include <algorithm>
#include <cstdlib>
#include <set>

#include "description/document.hpp"
#include "description/schema.hpp"
#include "util/error.hpp"

namespace needlebench::description {
namespace {

// A value of `at:` names a grid value when it reads the same, or as the same number.
bool sameGridValue(const YAML::Node& a, const YAML::Node& b) {
  const std::string ta = valueText(a);
  const std::string tb = valueText(b);
  if (ta == tb) return true;
  if (!a.IsScalar() || !b.IsScalar() || isQuoted(a) || isQuoted(b)) return false;
  char* end_a = nullptr;
  char* end_b = nullptr;
  const double va = std::strtod(ta.c_str(), &end_a);
  const double vb = std::strtod(tb.c_str(), &end_b);
  return !ta.empty() && !tb.empty() && *end_a == '\0' && *end_b == '\0' && va == vb;
}

}  // namespace

namespace {

// A grid cell's mappings are built here, so their keys carry no mark, and an error about one
// names the file alone: locate it at `mark` (the grid value it came from). Others pass as is.
util::InputError locatedAt(const std::string& file, const YAML::Mark& mark,
                           const util::InputError& e) {
  const std::string what = e.what();
  const std::string unlocated = file + ": ";
  if (what.rfind(unlocated, 0) != 0 || mark.is_null()) return e;
  return util::InputError(location(file, mark) + ": " + what.substr(unlocated.size()));
}

}  // namespace

std::vector<GridKey> readGridKeys(const Section& top, const ConditionSettings& base,
                                  const execution::ExecutorRegistry& reg) {
  const std::string& file = top.file();
  const YAML::Node grid = top.get("grid");
  if (!grid.IsMap() || grid.size() == 0) {
    top.fail("grid", "expected a mapping of section.key: [value, ...], got " + describe(grid));
  }
  std::vector<GridKey> keys;
  std::set<std::string> seen;
  double cells = 1;
  std::string shape;
  const std::vector<std::string> sections = conditionSectionNames();
  for (const auto& entry : grid) {
    const YAML::Node& name = entry.first;
    if (!name.IsScalar()) failAt(file, name.Mark(), "grid", "expected a key name");
    const std::string path = "grid." + name.Scalar();
    if (!seen.insert(name.Scalar()).second) failAt(file, name.Mark(), path, "duplicate key");
    const std::size_t dot = name.Scalar().find('.');
    GridKey k;
    k.section = name.Scalar().substr(0, dot);
    k.key = dot == std::string::npos ? "" : name.Scalar().substr(dot + 1);
    if (std::find(sections.begin(), sections.end(), k.section) == sections.end()) {
      failAt(file, name.Mark(), path,
             "expected section.key with a section a condition may override (one of: " +
                 joined(sections) + ")");
    }
    const std::vector<std::string> allowed = sectionKeys(k.section, reg);
    if (std::find(allowed.begin(), allowed.end(), k.key) == allowed.end()) {
      std::vector<std::string> expected;
      for (const std::string& key : allowed) expected.push_back(k.section + "." + key);
      failAt(file, name.Mark(), path, "unknown key (expected one of: " + joined(expected) + ")");
    }
    k.values = entry.second;
    if (!k.values.IsSequence() || k.values.size() == 0) {
      failAt(file, k.values.Mark(), path,
             "expected a non-empty list of values, got " + describe(k.values));
    }
    const YAML::Node& values = k.values;
    for (std::size_t j = 0; j < values.size(); ++j) {
      YAML::Node one(YAML::NodeType::Map);
      one[k.key] = values[j];  // shares the node, so messages keep its line and column
      ConditionSettings scratch = base;
      try {
        applySection(
            k.section,
            Section(file, one, "grid." + k.section, allowed, "[" + std::to_string(j) + "]"),
            scratch, reg);
      } catch (const util::InputError& e) {
        throw locatedAt(file, values[j].Mark(), e);
      }
    }
    cells *= static_cast<double>(k.values.size());
    shape += (shape.empty() ? "" : " x ") + std::to_string(k.values.size());
    keys.push_back(std::move(k));
  }
  if (cells > kMaxConditions) {
    top.fail("grid", "has " + shape + " = " + formatNumber(cells) + " cells, more than the " +
                         std::to_string(kMaxConditions) + " conditions an experiment may hold");
  }
  return keys;
}

std::vector<ResolvedCondition> expandGrid(const Section& top, const std::vector<GridKey>& keys,
                                          const ConditionSettings& base,
                                          const execution::ExecutorRegistry& reg) {
  std::size_t cells = 1;
  for (const GridKey& k : keys) cells *= k.values.size();
  std::vector<ResolvedCondition> conditions;
  for (std::size_t cell = 0; cell < cells; ++cell) {
    std::vector<std::size_t> index(keys.size());
    std::size_t rest = cell;
    for (std::size_t a = keys.size(); a-- > 0;) {
      index[a] = rest % keys[a].values.size();
      rest /= keys[a].values.size();
    }
    YAML::Node overrides(YAML::NodeType::Map);
    ResolvedCondition c;
    c.index = static_cast<int>(cell);
    for (std::size_t a = 0; a < keys.size(); ++a) {
      const YAML::Node value = keys[a].values[index[a]];
      overrides[keys[a].section][keys[a].key] = value;
      c.label += (a == 0 ? "" : ", ") + keys[a].name() + "=" + valueText(value);
    }
    ConditionSettings& settings = c;
    settings = base;
    try {
      applySections(Section(top.file(), overrides, "grid", conditionSectionNames()), settings, reg);
    } catch (const util::InputError& e) {
      // The cell's mapping is built here, so its keys carry no mark: locate the error at the
      // value of the grid key it names (keys of a section chosen by the cell, e.g. an
      // executor's, are only checked now).
      YAML::Mark mark = top.get("grid").Mark();
      for (std::size_t a = 0; a < keys.size(); ++a) {
        if (std::string(e.what()).find("'grid." + keys[a].name()) != std::string::npos) {
          mark = keys[a].values[index[a]].Mark();
        }
      }
      throw locatedAt(top.file(), mark, e);
    }
    conditions.push_back(std::move(c));
  }
  return conditions;
}

void readPaperPoints(const Section& top, const std::vector<GridKey>& keys,
                     ExperimentConfig& config) {
  const YAML::Node list = top.get("paper_points");
  if (!list.IsSequence()) {
    top.fail("paper_points",
             "expected a list of {at, successes, trials, failures}, got " + describe(list));
  }
  std::vector<std::string> names;
  for (const GridKey& k : keys) names.push_back(k.name());
  for (std::size_t i = 0; i < list.size(); ++i) {
    const Section point(top.file(), list[i], "paper_points[" + std::to_string(i) + "]",
                        documentKeys("paper_points[]"));
    point.require("at");
    const Section at(top.file(), point.get("at"), point.keyPath("at"), names);
    std::size_t cell = 0;
    for (std::size_t a = 0; a < keys.size(); ++a) {
      at.require(names[a]);
      const YAML::Node value = at.get(names[a]);
      std::size_t j = 0;
      while (j < keys[a].values.size() && !sameGridValue(value, keys[a].values[j])) ++j;
      if (j == keys[a].values.size()) {
        std::vector<std::string> values;
        for (const YAML::Node& v : keys[a].values) values.push_back(valueText(v));
        at.fail(names[a], "'" + valueText(value) + "' is not one of the grid's values (" +
                              joined(values) + ")");
      }
      cell = cell * keys[a].values.size() + j;
    }
    ResolvedCondition& c = config.conditions[cell];
    if (c.paper) point.fail("at", "a second paper point for the cell '" + c.label + "'");
    c.paper = parsePaper(point, config.trials);
  }
}

std::vector<GridAxis> gridAxes(const std::vector<GridKey>& keys) {
  std::vector<GridAxis> axes;
  for (const GridKey& k : keys) {
    GridAxis axis{k.name(), {}};
    for (const YAML::Node& v : k.values) axis.values.push_back(valueText(v));
    axes.push_back(std::move(axis));
  }
  return axes;
}

}  // namespace needlebench::description
