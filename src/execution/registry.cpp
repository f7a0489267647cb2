#include "execution/registry.hpp"

#include <cmath>
#include <cstdio>

namespace needlebench::execution {
namespace {

std::string formatNumber(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", value);
  return buffer;
}

}  // namespace

ParameterSpec ParameterSpec::number(std::string name, double default_value, double lo, double hi,
                                    bool lo_open, std::string doc) {
  ParameterSpec s;
  s.name = std::move(name);
  s.kind = Kind::kNumber;
  s.default_value = default_value;
  s.lo = lo;
  s.hi = hi;
  s.lo_open = lo_open;
  s.doc = std::move(doc);
  return s;
}

ParameterSpec ParameterSpec::integer(std::string name, long long default_value, long long lo,
                                     long long hi, std::string doc) {
  ParameterSpec s;
  s.name = std::move(name);
  s.kind = Kind::kInteger;
  s.default_value = default_value;
  s.lo = static_cast<double>(lo);
  s.hi = static_cast<double>(hi);
  s.doc = std::move(doc);
  return s;
}

ParameterSpec ParameterSpec::flag(std::string name, bool default_value, std::string doc) {
  ParameterSpec s;
  s.name = std::move(name);
  s.kind = Kind::kBool;
  s.default_value = default_value;
  s.doc = std::move(doc);
  return s;
}

ParameterSpec ParameterSpec::text(std::string name, std::optional<std::string> default_value,
                                  std::string doc) {
  ParameterSpec s;
  s.name = std::move(name);
  s.kind = Kind::kString;
  if (default_value) s.default_value = *default_value;
  s.doc = std::move(doc);
  return s;
}

ParameterSpec ParameterSpec::path(std::string name, std::string doc) {
  ParameterSpec s;
  s.name = std::move(name);
  s.kind = Kind::kPath;
  s.doc = std::move(doc);
  return s;
}

std::string ParameterSpec::rangeText() const {
  switch (kind) {
    case Kind::kBool:
      return "true or false";
    case Kind::kString:
      return "a string";
    case Kind::kPath:
      return "a path to an existing file";
    case Kind::kNumber:
    case Kind::kInteger:
      break;
  }
  const bool no_hi = hi >= 1e308;
  if (no_hi) return std::string(lo_open ? "> " : ">= ") + formatNumber(lo);
  return std::string("in ") + (lo_open ? "(" : "[") + formatNumber(lo) + ", " + formatNumber(hi) +
         "]";
}

bool ExecutorParameters::has(const std::string& name) const {
  for (const auto& [key, v] : values_) {
    if (key == name) return true;
  }
  return false;
}

const ParameterValue& ExecutorParameters::value(const std::string& name) const {
  for (const auto& [key, v] : values_) {
    if (key == name) return v;
  }
  throw std::out_of_range("executor parameter '" + name + "' is not declared");
}

double ExecutorParameters::number(const std::string& name) const {
  return std::get<double>(value(name));
}
long long ExecutorParameters::integer(const std::string& name) const {
  return std::get<long long>(value(name));
}
bool ExecutorParameters::flag(const std::string& name) const { return std::get<bool>(value(name)); }
const std::string& ExecutorParameters::text(const std::string& name) const {
  return std::get<std::string>(value(name));
}

void ExecutorParameters::set(const std::string& name, ParameterValue v) {
  for (auto& [key, old] : values_) {
    if (key == name) {
      old = std::move(v);
      return;
    }
  }
  values_.emplace_back(name, std::move(v));
}

const ParameterSpec* ExecutorDescription::parameter(const std::string& key) const {
  for (const ParameterSpec& p : parameters) {
    if (p.name == key) return &p;
  }
  return nullptr;
}

ExecutorParameters ExecutorDescription::defaults() const {
  ExecutorParameters values;
  for (const ParameterSpec& p : parameters) {
    if (p.default_value) values.set(p.name, *p.default_value);
  }
  return values;
}

void ExecutorRegistry::add(ExecutorDescription description) {
  if (description.name.empty()) throw std::invalid_argument("executor without a name");
  if (find(description.name)) {
    throw std::invalid_argument("executor '" + description.name + "' registered twice");
  }
  if (!description.make) {
    throw std::invalid_argument("executor '" + description.name + "' has no factory");
  }
  for (const ParameterSpec& p : description.parameters) {
    if (p.name == "type" || p.name.empty()) {
      throw std::invalid_argument("executor '" + description.name + "': bad parameter name '" +
                                  p.name + "'");
    }
  }
  entries_.push_back(std::move(description));
}

const ExecutorDescription* ExecutorRegistry::find(const std::string& name) const {
  for (const ExecutorDescription& d : entries_) {
    if (d.name == name) return &d;
  }
  return nullptr;
}

std::vector<std::string> ExecutorRegistry::names() const {
  std::vector<std::string> out;
  for (const ExecutorDescription& d : entries_) out.push_back(d.name);
  return out;
}

std::unique_ptr<Executor> ExecutorRegistry::make(const std::string& name,
                                                 const ExecutorParameters& parameters,
                                                 const ExecutorSeed& seed) const {
  const ExecutorDescription* d = find(name);
  if (!d) throw std::invalid_argument("no executor named '" + name + "' in this registry");
  return d->make(parameters, seed);
}

std::vector<ParameterSpec> commonParameters() {
  using P = ParameterSpec;
  return {P::number("epsilon_position", 0.001, 0, 1e308, true, "m, LPC's \"same pose\""),
          P::number("epsilon_rotation", 0.02, 0, 1e308, true, "rad"),
          P::number("same_rs_rotation", 0.02, 0, 1e308, true, "rad, SameRS, revolute joints"),
          P::number("same_rs_insertion", 0.001, 0, 1e308, true, "m, SameRS, insertion joint"),
          P::number("step_length", 0.01, 0, 1e308, true, "m per CorrectTransfer step"),
          P::number("step_rotation", 0.25, 0, 1e308, true, "rad per CorrectTransfer step"),
          P::integer("max_iterations", 50, 1, 1000, "CorrectTransfer iterations per call")};
}

ExecutorParams commonParametersFrom(const ExecutorParameters& v) {
  ExecutorParams p;
  auto number = [&](const char* name, double& out) {
    if (v.has(name)) out = v.number(name);
  };
  number("epsilon_position", p.epsilon_position);
  number("epsilon_rotation", p.epsilon_rotation);
  number("same_rs_rotation", p.same_rs_rotation);
  number("same_rs_insertion", p.same_rs_insertion);
  number("step_length", p.step_length);
  number("step_rotation", p.step_rotation);
  if (v.has("max_iterations")) p.max_iterations = static_cast<int>(v.integer("max_iterations"));
  return p;
}

std::vector<ParameterSpec> reobserveParameters() {
  using P = ParameterSpec;
  const ReobservePolicy d;
  return {P::flag("reobserve", d.enabled,
                  "re-observation: a look at the held needle with low confidence (or lost) first "
                  "has the holding arm turn the needle into view and looks again "
                  "(`src/execution/reobserve.hpp`)"),
          P::number("reobserve_below", d.below, 0, 1, false,
                    "the tracker's confidence under which a look re-observes"),
          P::integer("reobserve_max", d.max, 1, 10, "re-observation motions per look"),
          P::number("reobserve_angle", d.angle, 0, 1, false,
                    "rad, the candidate turns of the needle about the grasp point (and half)"),
          P::number("reobserve_shift", d.shift, 0, 0.02, false,
                    "m, the candidate shifts across the view (0: none)"),
          P::number("reobserve_min_gain", d.min_gain, 0, 1, false,
                    "the predicted visible share a motion must add to be made"),
          P::flag("reobserve_back", d.go_back,
                  "after the look the arm goes back where it was, the estimate carried with the "
                  "jaws (false: the executor goes on from the new pose)")};
}

ReobservePolicy reobservePolicyFrom(const ExecutorParameters& v) {
  ReobservePolicy p;
  if (v.has("reobserve")) p.enabled = v.flag("reobserve");
  if (v.has("reobserve_below")) p.below = v.number("reobserve_below");
  if (v.has("reobserve_max")) p.max = static_cast<int>(v.integer("reobserve_max"));
  if (v.has("reobserve_angle")) p.angle = v.number("reobserve_angle");
  if (v.has("reobserve_shift")) p.shift = v.number("reobserve_shift");
  if (v.has("reobserve_min_gain")) p.min_gain = v.number("reobserve_min_gain");
  if (v.has("reobserve_back")) p.go_back = v.flag("reobserve_back");
  return p;
}

ExecutorRegistry ExecutorRegistry::withBuiltins() {
  ExecutorRegistry r;
  auto builtin = [&](const char* name, const char* summary,
                     std::unique_ptr<Executor> (*factory)()) {
    ExecutorDescription d;
    d.name = name;
    d.summary = summary;
    d.parameters = commonParameters();
    d.make = [factory](const ExecutorParameters&, const ExecutorSeed&) { return factory(); };
    r.add(std::move(d));
  };
  builtin("open_loop", "the planned trajectories, whatever the needle does (Experiment I)",
          &makeOpenLoopExecutor);
  ExecutorDescription lpc;
  lpc.name = "lpc";
  lpc.summary = "local path correction, Algorithms 1-3 of the paper";
  lpc.parameters = commonParameters();
  for (ParameterSpec& p : reobserveParameters()) lpc.parameters.push_back(std::move(p));
  lpc.make = [](const ExecutorParameters& p, const ExecutorSeed&) {
    return makeLpcExecutor(reobservePolicyFrom(p));
  };
  r.add(std::move(lpc));
  builtin("global_replan", "on a perturbation, plan from the observed state to the goal",
          &makeGlobalReplanExecutor);
  return r;
}

const ExecutorRegistry& ExecutorRegistry::builtins() {
  static const ExecutorRegistry registry = withBuiltins();
  return registry;
}

}  // namespace needlebench::execution
