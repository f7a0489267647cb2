#include "description/schema.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "execution/registry.hpp"
#include "util/error.hpp"

namespace needlebench::description {

const char* keyTypeName(KeyType type) {
  switch (type) {
    case KeyType::kNumber:
      return "number";
    case KeyType::kInteger:
      return "integer";
    case KeyType::kUint64:
      return "uint64";
    case KeyType::kBool:
      return "bool";
    case KeyType::kString:
      return "string";
    case KeyType::kChoice:
      return "choice";
    case KeyType::kNumberList:
      return "number list";
    case KeyType::kMapping:
      return "mapping";
    case KeyType::kList:
      return "list";
  }
  return "?";
}

bool KeySpec::belongsTo(const std::string& variant) const {
  return variants.empty() || std::find(variants.begin(), variants.end(), variant) != variants.end();
}

std::string KeySpec::allowedText() const {
  if (!range_text.empty()) return range_text;
  switch (type) {
    case KeyType::kNumber:
      return range.text();
    case KeyType::kInteger:
      return "in [" + std::to_string(int_lo) + ", " + std::to_string(int_hi) + "]";
    case KeyType::kUint64:
      return "in [0, 2^64)";
    case KeyType::kBool:
      return "true or false";
    case KeyType::kString:
      return "UTF-8 text";
    case KeyType::kChoice:
      return joined(choices);
    case KeyType::kNumberList:
      return (list_size > 0 ? std::to_string(list_size) + " numbers" : std::string("non-empty")) +
             ", each " + range.text();
    case KeyType::kMapping:
    case KeyType::kList:
      return "";
  }
  return "";
}

const KeySpec* SectionSpec::find(const std::string& key) const {
  for (const KeySpec& k : keys) {
    if (k.key == key) return &k;
  }
  return nullptr;
}

namespace {

// "expected A or B" for two values, "expected one of A, B, C" otherwise and for a
// discriminator (it chooses a variant: the list grows).
std::string choiceMessage(const std::vector<std::string>& choices, bool discriminator,
                          const std::string& got) {
  const std::string list =
      choices.size() == 2 && !discriminator ? choices[0] + " or " + choices[1] : joined(choices);
  return std::string("expected ") + (choices.size() == 2 && !discriminator ? "" : "one of ") +
         list + ", got '" + got + "'";
}

// Reads key `k` of `s`, when present, into `c` through its accessor.
void readKey(const Section& s, const KeySpec& k, bool discriminator, ConditionSettings& c) {
  switch (k.type) {
    case KeyType::kNumber: {
      double v = 0;
      if (s.readDouble(k.key, v, k.range, k.scale)) k.set(c, v);
      return;
    }
    case KeyType::kInteger: {
      int v = 0;
      if (s.readInt(k.key, v, k.int_lo, k.int_hi)) k.set(c, static_cast<long long>(v));
      return;
    }
    case KeyType::kBool: {
      bool v = false;
      if (s.readBool(k.key, v)) k.set(c, v);
      return;
    }
    case KeyType::kString: {
      std::string v;
      if (s.readString(k.key, v)) k.set(c, v);
      return;
    }
    case KeyType::kChoice: {
      std::string v;
      if (!s.readString(k.key, v)) return;
      if (std::find(k.choices.begin(), k.choices.end(), v) == k.choices.end()) {
        s.fail(k.key, choiceMessage(k.choices, discriminator, v));
      }
      k.set(c, v);
      return;
    }
    case KeyType::kNumberList: {
      std::vector<double> v;
      if (!s.readNumberList(k.key, v, k.range, k.scale)) return;
      if (k.list_size > 0 && v.size() != k.list_size) {
        s.fail(k.key, "expected " + std::to_string(k.list_size) + " numbers (" + k.list_what +
                          "), got " + std::to_string(v.size()));
      }
      k.set(c, v);
      return;
    }
    case KeyType::kUint64:
    case KeyType::kMapping:
    case KeyType::kList:
      break;
  }
  throw std::logic_error("schema: key '" + k.key + "' has no reader");
}

// A section of the table: the discriminator first (keys of another variant beside an explicit
// one are an error; inherited ones are not), then every other key present.
void readTableSection(const SectionSpec& spec, const Section& s, ConditionSettings& c) {
  if (!spec.discriminator.empty() && s.has(spec.discriminator)) {
    const KeySpec& d = *spec.find(spec.discriminator);
    readKey(s, d, true, c);
    const std::string variant = std::get<std::string>(d.get(c));
    for (const KeySpec& k : spec.keys) {
      if (s.has(k.key) && !k.belongsTo(variant)) {
        s.fail(k.key, "not a key of the " + variant + " " + spec.name);
      }
    }
  }
  for (const KeySpec& k : spec.keys) {
    if (k.key != spec.discriminator) readKey(s, k, false, c);
  }
}

// A path value of an executor: relative to the experiment file's folder (to the working
// directory for --set), held absolute; the file must exist.
std::string resolvePath(const std::string& file, const std::string& value) {
  namespace fs = std::filesystem;
  fs::path p(value);
  if (p.is_relative()) {
    std::error_code ec;
    const fs::path base = fs::is_regular_file(file, ec) ? fs::path(file).parent_path() : fs::path();
    p = base / p;
  }
  return fs::absolute(p).lexically_normal().string();
}

bool sameKind(const execution::ParameterSpec& spec, const execution::ParameterValue& v) {
  using Kind = execution::ParameterSpec::Kind;
  switch (spec.kind) {
    case Kind::kNumber:
      return std::holds_alternative<double>(v);
    case Kind::kInteger:
      return std::holds_alternative<long long>(v);
    case Kind::kBool:
      return std::holds_alternative<bool>(v);
    case Kind::kString:
    case Kind::kPath:
      return std::holds_alternative<std::string>(v);
  }
  return false;
}

// The `executor:` mapping `s`: its type (or the inherited one) chosen from the registry, every
// other key checked against that type's parameters. A section that changes the type starts from
// the new type's defaults and keeps the inherited values of the parameters both types declare.
void readExecutor(const SectionSpec& spec, const Section& s, ConditionSettings& settings,
                  const execution::ExecutorRegistry& reg) {
  if (!s.defined()) return;
  ExecutorConfig& c = settings.executor;
  std::string type = c.type;
  const bool type_given = s.readString(spec.discriminator, type);
  const execution::ExecutorDescription* d = reg.find(type);
  if (!d) s.fail(spec.discriminator, choiceMessage(reg.names(), true, type));
  std::vector<std::string> allowed;
  for (const KeySpec& k : spec.keys) allowed.push_back(k.key);
  for (const execution::ParameterSpec& p : d->parameters) allowed.push_back(p.name);
  for (const auto& entry : s.node()) {
    const std::string& key = entry.first.Scalar();
    if (!spec.find(key) && !d->parameter(key)) {
      failAt(s.file(), entry.first.Mark(), s.keyPath(key),
             "unknown key (expected one of: " + joined(allowed) + ")");
    }
  }
  for (const KeySpec& k : spec.keys) {
    if (k.key != spec.discriminator) readKey(s, k, false, settings);
  }
  execution::ExecutorParameters values = c.parameters;
  if (type_given && type != c.type) {
    values = d->defaults();
    for (const auto& [key, v] : c.parameters.values()) {
      const execution::ParameterSpec* p = d->parameter(key);
      if (p && sameKind(*p, v)) values.set(key, v);
    }
  }
  using Kind = execution::ParameterSpec::Kind;
  for (const execution::ParameterSpec& p : d->parameters) {
    if (!s.has(p.name)) continue;
    switch (p.kind) {
      case Kind::kNumber: {
        double v = 0;
        s.readDouble(p.name, v,
                     Range{p.lo <= -1e308 ? -HUGE_VAL : p.lo, p.hi >= 1e308 ? HUGE_VAL : p.hi,
                           p.lo_open, false});
        values.set(p.name, v);
        break;
      }
      case Kind::kInteger: {
        int v = 0;
        s.readInt(p.name, v, static_cast<long long>(p.lo), static_cast<long long>(p.hi));
        values.set(p.name, static_cast<long long>(v));
        break;
      }
      case Kind::kBool: {
        bool v = false;
        s.readBool(p.name, v);
        values.set(p.name, v);
        break;
      }
      case Kind::kString: {
        std::string v;
        s.readString(p.name, v);
        values.set(p.name, v);
        break;
      }
      case Kind::kPath: {
        std::string v;
        s.readString(p.name, v);
        const std::string resolved = resolvePath(s.file(), v);
        std::error_code ec;
        if (!std::filesystem::is_regular_file(resolved, ec)) {
          s.fail(p.name, "no such file '" + v + "' (looked for " + resolved + ")");
        }
        values.set(p.name, resolved);
        break;
      }
    }
  }
  for (const execution::ParameterSpec& p : d->parameters) {
    if (!values.has(p.name)) {
      s.fail(p.name, "required key missing (executor type '" + type + "')");
    }
  }
  if (d->validate) {
    try {
      d->validate(values);
    } catch (const execution::ParameterError& e) {
      if (e.key.empty()) failAt(s.file(), s.mark(), s.path(), e.what());
      s.fail(e.key, e.what());
    }
  }
  c.type = type;
  c.parameters = std::move(values);
}

// The sub-section `name` of `parent`, key-checked.
Section subSection(const Section& parent, const std::string& name,
                   const execution::ExecutorRegistry& reg) {
  return Section(parent.file(), parent.get(name), parent.keyPath(name), sectionKeys(name, reg));
}

// Cross-field checks of a merged set of sections. `parent` is the mapping holding the sections
// that were just applied (the document or one condition); errors point at what it overrides.
void checkSections(const Section& parent, const ConditionSettings& c,
                   const execution::ExecutorRegistry& reg) {
  const Section pert = subSection(parent, "perturbation", reg);
  const double sum = c.perturbation.p_normal + c.perturbation.p_radial + c.perturbation.p_tangent;
  if (std::fabs(sum - 1.0) > 1e-9) {
    const YAML::Mark mark = pert.has("p_normal")    ? pert.mark("p_normal")
                            : pert.has("p_radial")  ? pert.mark("p_radial")
                            : pert.has("p_tangent") ? pert.mark("p_tangent")
                                                    : pert.mark();
    failAt(parent.file(), mark, pert.path(),
           "p_normal + p_radial + p_tangent must be 1, got " + formatNumber(sum));
  }
  const double arc = c.needle.arc_rad;
  for (double phi : c.grasp_set.arc_positions_rad) {
    if (phi > arc + 1e-12) {
      const Section grasp = subSection(parent, "grasp_set", reg);
      const Section needle = subSection(parent, "needle", reg);
      const bool on_grasp = grasp.has("arc_deg") || !needle.has("arc_deg");
      failAt(parent.file(), on_grasp ? grasp.mark("arc_deg") : needle.mark("arc_deg"),
             on_grasp ? grasp.keyPath("arc_deg") : needle.keyPath("arc_deg"),
             "grasp position " + formatNumber(phi / degToRad(1.0)) +
                 " deg lies beyond the needle's arc of " + formatNumber(arc / degToRad(1.0)) +
                 " deg");
    }
  }
}

}  // namespace

SchemaValue schemaValue(const execution::ParameterValue& v) {
  return std::visit([](const auto& x) -> SchemaValue { return x; }, v);
}

const SectionSpec* findConditionSection(const std::string& name) {
  for (const SectionSpec& s : conditionSchema()) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

std::vector<std::string> conditionSectionNames() {
  std::vector<std::string> names;
  for (const SectionSpec& s : conditionSchema()) names.push_back(s.name);
  return names;
}

std::vector<std::string> sectionKeys(const std::string& name,
                                     const execution::ExecutorRegistry& registry) {
  const SectionSpec* spec = findConditionSection(name);
  if (!spec) return {};
  std::vector<std::string> keys;
  for (const KeySpec& k : spec->keys) keys.push_back(k.key);
  if (spec->registry_keys) {
    // Every type's keys: which of them a section may hold depends on its type (readExecutor).
    for (const std::string& type : registry.names()) {
      for (const execution::ParameterSpec& p : registry.find(type)->parameters) {
        if (std::find(keys.begin(), keys.end(), p.name) == keys.end()) keys.push_back(p.name);
      }
    }
  }
  return keys;
}

const SectionSpec& documentSection(const std::string& name) {
  for (const SectionSpec& s : documentSchema()) {
    if (s.name == name) return s;
  }
  throw std::logic_error("schema: no document section '" + name + "'");
}

const KeySpec& documentKey(const std::string& section, const std::string& key) {
  const KeySpec* k = documentSection(section).find(key);
  if (!k) throw std::logic_error("schema: no key '" + key + "' in '" + section + "'");
  return *k;
}

std::vector<std::string> documentKeys(const std::string& name) {
  const SectionSpec& spec = documentSection(name);
  std::vector<std::string> keys;
  for (std::size_t i = 0; i < spec.keys.size(); ++i) {
    if (spec.holds_sections && i == spec.sections_at) {
      for (const std::string& s : conditionSectionNames()) keys.push_back(s);
    }
    keys.push_back(spec.keys[i].key);
  }
  if (spec.holds_sections && spec.sections_at >= spec.keys.size()) {
    for (const std::string& s : conditionSectionNames()) keys.push_back(s);
  }
  return keys;
}

bool readDocumentKey(const Section& s, const KeySpec& k, int& out) {
  return s.readInt(k.key, out, k.int_lo, k.int_hi);
}
bool readDocumentKey(const Section& s, const KeySpec& k, std::string& out) {
  return s.readString(k.key, out);
}
bool readDocumentKey(const Section& s, const KeySpec& k, std::uint64_t& out) {
  return s.readUint64(k.key, out);
}

void applySection(const std::string& name, const Section& s, ConditionSettings& c,
                  const execution::ExecutorRegistry& registry) {
  const SectionSpec* spec = findConditionSection(name);
  if (!spec) throw std::logic_error("schema: no condition section '" + name + "'");
  if (spec->registry_keys) {
    readExecutor(*spec, s, c, registry);
  } else {
    readTableSection(*spec, s, c);
  }
}

void applySections(const Section& parent, ConditionSettings& c,
                   const execution::ExecutorRegistry& registry) {
  for (const SectionSpec& spec : conditionSchema()) {
    if (spec.registry_keys) {
      // Which keys are known depends on the type: readExecutor checks them.
      std::vector<std::string> present;
      const YAML::Node node = parent.get(spec.name);
      if (node.IsDefined() && node.IsMap()) {
        for (const auto& entry : node) {
          if (entry.first.IsScalar()) present.push_back(entry.first.Scalar());
        }
      }
      applySection(spec.name, Section(parent.file(), node, parent.keyPath(spec.name), present), c,
                   registry);
      continue;
    }
    applySection(spec.name, subSection(parent, spec.name, registry), c, registry);
  }
  checkSections(parent, c, registry);
}

std::vector<EchoedSection> echoCondition(const ConditionSettings& c) {
  std::vector<EchoedSection> out;
  for (const SectionSpec& spec : conditionSchema()) {
    EchoedSection section{spec.name, {}};
    std::string variant;
    if (!spec.discriminator.empty()) {
      variant = std::get<std::string>(spec.find(spec.discriminator)->get(c));
    }
    for (const KeySpec& k : spec.keys) {
      if (k.echo.empty() || (!variant.empty() && !k.belongsTo(variant))) continue;
      section.values.emplace_back(k.echo, k.get(c));
    }
    if (spec.registry_keys) {
      for (const auto& [key, value] : c.executor.parameters.values()) {
        section.values.emplace_back(key, schemaValue(value));
      }
    }
    out.push_back(std::move(section));
  }
  return out;
}

}  // namespace needlebench::description
