// The key reference of experiments/README.md, generated from the schema (schema.hpp).
#include <algorithm>
#include <sstream>

#include "description/schema.hpp"
#include "execution/registry.hpp"

namespace needlebench::description {
namespace {

std::string cell(const std::string& text) {
  std::string out;
  for (char ch : text) {
    if (ch == '|') out += '\\';
    out += (ch == '\n') ? ' ' : ch;
  }
  return out;
}

std::string code(const std::string& text) { return text.empty() ? "" : "`" + text + "`"; }

// A value in the file's unit: the SI value divided by the key's scale.
std::string fileValue(const SchemaValue& v, double scale) {
  struct Visitor {
    double scale;
    std::string operator()(std::monostate) const { return "none"; }
    std::string operator()(double x) const { return formatNumber(x / scale); }
    std::string operator()(long long x) const { return std::to_string(x); }
    std::string operator()(bool x) const { return x ? "true" : "false"; }
    std::string operator()(const std::string& x) const { return "`" + x + "`"; }
    std::string operator()(const std::vector<double>& x) const {
      std::string out = "[";
      for (std::size_t i = 0; i < x.size(); ++i) {
        out += (i == 0 ? "" : ", ") + formatNumber(x[i] / scale);
      }
      return out + "]";
    }
  };
  return std::visit(Visitor{scale}, v);
}

std::string defaultOf(const KeySpec& k) {
  if (!k.default_text.empty()) return k.default_text;
  if (k.get) return fileValue(k.get(ConditionSettings{}), k.scale);
  return "";
}

std::string keyCell(const KeySpec& k) {
  std::string text = code(k.key);
  if (k.required) text += " **required**";
  return text;
}

void row(std::ostringstream& out, const std::vector<std::string>& cells) {
  out << "|";
  for (const std::string& c : cells) out << " " << cell(c) << " |";
  out << "\n";
}

std::string variantsText(const KeySpec& k) {
  if (k.variants.empty()) return "";
  std::string out;
  for (const std::string& v : k.variants) out += (out.empty() ? "" : ", ") + code(v);
  return out + " only: ";
}

std::string parameterDefault(const execution::ParameterSpec& p) {
  if (!p.default_value) return "";
  return fileValue(schemaValue(*p.default_value), 1.0);
}

const char* parameterType(const execution::ParameterSpec& p) {
  using Kind = execution::ParameterSpec::Kind;
  switch (p.kind) {
    case Kind::kNumber:
      return "number";
    case Kind::kInteger:
      return "integer";
    case Kind::kBool:
      return "bool";
    case Kind::kString:
      return "string";
    case Kind::kPath:
      return "path";
  }
  return "?";
}

void documentRows(std::ostringstream& out, const std::string& name,
                  const std::vector<std::string>& sections) {
  const SectionSpec& spec = documentSection(name);
  if (!name.empty()) {
    row(out, {"**`" + name + ":`**", "", "", "", "", "", spec.doc});
  }
  for (std::size_t i = 0; i < spec.keys.size(); ++i) {
    if (spec.holds_sections && i == spec.sections_at) {
      std::string list;
      for (const std::string& s : sections) list += (list.empty() ? "" : ", ") + code(s);
      row(out, {list, "mapping", "", "", "the keys below", "",
                name.empty() ? "the experiment level of every condition"
                             : "partial overrides of the experiment level, same keys and checks"});
    }
    const KeySpec& k = spec.keys[i];
    row(out, {keyCell(k), keyTypeName(k.type), defaultOf(k), k.unit, k.allowedText(), code(k.echo),
              k.doc});
  }
}

}  // namespace

std::string schemaMarkdown(const execution::ExecutorRegistry& registry) {
  std::ostringstream out;
  out << "| key | type | default | unit | allowed | summary.json | meaning |\n"
         "|---|---|---|---|---|---|---|\n";
  const std::vector<std::string> sections = conditionSectionNames();
  documentRows(out, "", sections);
  for (const SectionSpec& spec : conditionSchema()) {
    row(out, {"**`" + spec.name + ":`**", "mapping", "", "", "",
              code("conditions[].config." + spec.name), spec.doc});
    for (const KeySpec& k : spec.keys) {
      std::string allowed = k.allowedText();
      if (spec.registry_keys && k.key == spec.discriminator) allowed = joined(registry.names());
      row(out, {keyCell(k), keyTypeName(k.type), defaultOf(k), k.unit, allowed, code(k.echo),
                variantsText(k) + k.doc});
    }
    if (!spec.registry_keys) continue;
    // The executor types' own keys, each once, with the types that take it.
    std::vector<std::string> done;
    for (const std::string& type : registry.names()) {
      for (const execution::ParameterSpec& p : registry.find(type)->parameters) {
        if (std::find(done.begin(), done.end(), p.name) != done.end()) continue;
        done.push_back(p.name);
        std::vector<std::string> takers;
        for (const std::string& t : registry.names()) {
          if (registry.find(t)->parameter(p.name)) takers.push_back(code(t));
        }
        const bool all = takers.size() == registry.names().size();
        KeySpec k;
        k.key = p.name;
        k.required = !p.default_value.has_value();
        row(out, {keyCell(k), parameterType(p), parameterDefault(p), "", p.rangeText(),
                  code(p.name), (all ? "" : joined(takers) + " only: ") + p.doc});
      }
    }
  }
  for (const char* name : {"report", "report.control", "conditions[]", "paper", "paper.failures",
                           "grid", "paper_points[]", "include"}) {
    documentRows(out, name, sections);
  }
  return out.str();
}

}  // namespace needlebench::description
