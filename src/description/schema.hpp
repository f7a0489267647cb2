// The schema of experiment files: one table of key descriptors, the only list of the keys.
//
// Contract. Every key an experiment file may hold is described once, in schema_table.cpp, by a
// KeySpec: its section and name, type, unit, default, allowed values, one line of
// documentation and the name under which summary.json echoes it. The table drives
//   - the strict reader: which keys a mapping may hold (unknown key: exit 2, file:line:col and
//     key), each value's type and range, the conversion to SI (applySections);
//   - the echo of every condition's settings in summary.json (`conditions[].config`,
//     echoCondition, written by report.cpp without a list of its own);
//   - the key reference in experiments/README.md (schemaMarkdown, printed by
//     `needlebench schema --markdown` and checked to be current by a test).
// A key's default is the default of its field in the Config structs (config.hpp), read through
// the key's accessor, so that documentation cannot disagree with the code.
//
// Adding a key to a section a condition may override (needle, grasp, ..., tracker):
//   1. add the field, with its default, to the section's struct in config.hpp;
//   2. add one line to that section's function in schema_table.cpp (conditionSchema()), e.g.
//        k.number("shininess", &TrackerConfig::shininess, "", Range::closed(0, 1), "doc")
//            .only({"stereo"});
//      `.only({...})` restricts a key to some values of the section's discriminator
//      (tracker.type); `.scaled(f)` and `.echoAs("name_si")` convert a file unit (deg, mm) to the
//      SI unit the struct holds; `.defaultText()`/`.rangeText()` document what the value cannot;
//   3. run `needlebench schema --markdown` into experiments/README.md between the markers
//      (scripts/update_schema_doc does it), and use the field where it has its effect.
// A new value of a choice (tracker.type: fused) is one more entry in that key's choice list and
// the enum; keys of the new variant name it in `.only({...})`.
// Executor keys are not in this table: each executor type declares its own (ParameterSpec,
// execution/registry.hpp), and the executor section reads them from the registry.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "description/config.hpp"
#include "description/yaml_reader.hpp"

namespace needlebench::description {

// A key's value as the summary echoes it, in SI units: null (an unset optional), a number, an
// integer, a bool, a string (choices too), a list of numbers.
using SchemaValue =
    std::variant<std::monostate, double, long long, bool, std::string, std::vector<double>>;

enum class KeyType {
  kNumber,      // finite, within `range` (in the file's unit), times `scale` into the struct
  kInteger,     // within [int_lo, int_hi]
  kUint64,      // 0 .. 2^64-1
  kBool,        // true / false
  kString,      // any scalar, well-formed UTF-8
  kChoice,      // one of `choices` (executor.type: a registered executor)
  kNumberList,  // non-empty (or exactly `list_size`), each within `range`, times `scale`
  kMapping,     // a nested mapping (documented by its own SectionSpec)
  kList,        // a list of mappings or values (documented by its own SectionSpec)
};
const char* keyTypeName(KeyType type);  // "number", "integer", ...

struct KeySpec {
  std::string key;  // as written in the file
  KeyType type = KeyType::kNumber;
  std::string unit;    // of the value in the file: "m", "deg", "mm", "N", "s", "" for none
  double scale = 1.0;  // file unit -> the SI unit the struct holds
  Range range;         // kNumber, and each element of a kNumberList
  long long int_lo = 0;
  long long int_hi = 0;
  std::vector<std::string> choices;  // kChoice; empty: taken from the executor registry
  std::size_t list_size = 0;         // kNumberList: the exact length, 0 for any non-empty
  std::string list_what;             // what the elements are, for the length's message
  bool required = false;
  std::string default_text;  // a default the accessor cannot show ("the scene's"), or none
  std::string range_text;    // a constraint beyond `range` ("each 0 ... needle.arc_deg")
  std::string doc;           // one line
  // Where summary.json echoes the value: for a condition section's key, the key in
  // conditions[].config.SECTION (SI units); for a document key, its path in summary.json.
  // "" when it is not echoed.
  std::string echo;
  // Values of the section's discriminator (tracker.type) this key belongs to; empty: all.
  std::vector<std::string> variants;
  // Typed accessors into a condition's settings (condition sections only; empty for document
  // keys): the SI value, and setting it from one.
  std::function<SchemaValue(const ConditionSettings&)> get;
  std::function<void(ConditionSettings&, const SchemaValue&)> set;

  // Fluent modifiers used by the table.
  KeySpec& scaled(double factor) {
    scale = factor;
    return *this;
  }
  KeySpec& echoAs(std::string name) {
    echo = std::move(name);
    return *this;
  }
  KeySpec& only(std::vector<std::string> values) {
    variants = std::move(values);
    return *this;
  }
  KeySpec& defaultText(std::string text) {
    default_text = std::move(text);
    return *this;
  }
  KeySpec& rangeText(std::string text) {
    range_text = std::move(text);
    return *this;
  }
  KeySpec& isRequired() {
    required = true;
    return *this;
  }
  bool belongsTo(const std::string& variant) const;
  // What a value must be, for messages and the reference: "in [0.004, 0.03]", "> 0",
  // "injected, physical", "6 numbers, each in [0, 0.2]", ...
  std::string allowedText() const;
};

struct SectionSpec {
  std::string name;  // "needle"; document parts: "" (the top level), "report.control", ...
  std::string doc;
  std::string discriminator;    // the key choosing the variant ("type"), "" for none
  bool registry_keys = false;   // executor: the type's own keys come from the registry
  bool holds_sections = false;  // the condition sections may appear here ...
  std::size_t sections_at = 0;  // ... between keys[sections_at - 1] and keys[sections_at]
  std::vector<KeySpec> keys;

  const KeySpec* find(const std::string& key) const;
};

// The sections a condition (or a grid cell, or --set) may override, in the order they are
// applied: needle, grasp, grasp_set, planner, executor, simulation, motion, calibration,
// perturbation, scene, tracker, tolerance.
const std::vector<SectionSpec>& conditionSchema();
const SectionSpec* findConditionSection(const std::string& name);
std::vector<std::string> conditionSectionNames();
// The keys section `name` may hold; the executor's: `type`, `privileged` and every key some
// registered type declares (which of them a section may hold depends on its type).
std::vector<std::string> sectionKeys(const std::string& name,
                                     const execution::ExecutorRegistry& registry);

// The document around the sections: "" (the top level), "report", "report.control",
// "conditions[]", "conditions[].paper", "paper.failures", "grid", "paper_points[]" and
// "include" (a list file), each with its keys.
const std::vector<SectionSpec>& documentSchema();
const SectionSpec& documentSection(const std::string& name);
const KeySpec& documentKey(const std::string& section, const std::string& key);
// The keys mapping `name` of the document may hold, the condition sections included where
// they may appear.
std::vector<std::string> documentKeys(const std::string& name);

// Reads a document key of `s` as its KeySpec says (type, range); false when absent.
bool readDocumentKey(const Section& s, const KeySpec& k, int& out);
bool readDocumentKey(const Section& s, const KeySpec& k, std::string& out);
bool readDocumentKey(const Section& s, const KeySpec& k, std::uint64_t& out);

// Reads the keys present in `s`, the condition section `name`, into `c`.
void applySection(const std::string& name, const Section& s, ConditionSettings& c,
                  const execution::ExecutorRegistry& registry);
// Applies the condition sections present in `parent` (the document, one condition, one grid
// cell, one --set) onto `c`, then checks what spans keys (perturbation weights sum to 1, grasp
// positions on the needle's arc); errors point at what `parent` overrides.
void applySections(const Section& parent, ConditionSettings& c,
                   const execution::ExecutorRegistry& registry);

// What summary.json echoes of one condition: per condition section, in the table's order, the
// echoed keys (those of the discriminator's current variant) with their SI values; the
// executor's parameters follow `type` and `privileged`.
struct EchoedSection {
  std::string name;
  std::vector<std::pair<std::string, SchemaValue>> values;
};
std::vector<EchoedSection> echoCondition(const ConditionSettings& c);
// An executor parameter's value as a SchemaValue.
SchemaValue schemaValue(const execution::ParameterValue& v);

// The key reference of experiments/README.md (a Markdown table), for the executor types of
// `registry` (schema_markdown.cpp).
std::string schemaMarkdown(const execution::ExecutorRegistry& registry);

}  // namespace needlebench::description
