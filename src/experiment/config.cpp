#include "experiment/config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <utility>

#include "execution/registry.hpp"
#include "util/error.hpp"

namespace needlebench::experiment {

ExecutorConfig::ExecutorConfig()
    : parameters(execution::ExecutorRegistry::builtins().find("lpc")->defaults()) {}

const char* trackerTypeName(TrackerType type) {
  if (type == TrackerType::kFused) return "fused";
  return type == TrackerType::kStereo ? "stereo" : "gaussian";
}

namespace {

std::string formatNumber(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", value);
  return buffer;
}

std::string location(const std::string& file, const YAML::Mark& mark) {
  if (mark.is_null()) return file;
  return file + ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
}

[[noreturn]] void failAt(const std::string& file, const YAML::Mark& mark, const std::string& key,
                         const std::string& what) {
  throw util::InputError(location(file, mark) + ": key '" + key + "': " + what);
}

std::string describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Undefined:
      return "nothing";
    case YAML::NodeType::Null:
      return "null";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a mapping";
    case YAML::NodeType::Scalar:
      return "'" + node.Scalar() + "'";
  }
  return "something else";
}

bool isQuoted(const YAML::Node& node) { return node.Tag() == "!"; }

// A closed, half-open or open interval of allowed values; infinite ends mean "no bound".
struct Range {
  double lo = -HUGE_VAL;
  double hi = HUGE_VAL;
  bool lo_open = false;
  bool hi_open = false;

  static Range closed(double a, double b) { return {a, b, false, false}; }
  static Range positive() { return {0.0, HUGE_VAL, true, false}; }
  static Range nonNegative() { return {0.0, HUGE_VAL, false, false}; }

  bool contains(double v) const {
    if (lo_open ? !(v > lo) : !(v >= lo)) return false;
    if (hi_open ? !(v < hi) : !(v <= hi)) return false;
    return true;
  }
  std::string text() const {
    if (std::isinf(hi)) return std::string(lo_open ? "> " : ">= ") + formatNumber(lo);
    if (std::isinf(lo)) return std::string(hi_open ? "< " : "<= ") + formatNumber(hi);
    return std::string("in ") + (lo_open ? "(" : "[") + formatNumber(lo) + ", " + formatNumber(hi) +
           (hi_open ? ")" : "]");
  }
};

// One YAML mapping of the file: rejects duplicate and unknown keys on construction, then reads
// typed, range-checked values. An absent section (undefined node) reads as empty. `key_suffix`
// follows every key in messages: "[2]" names the list element a grid value came from.
class Section {
 public:
  Section(const std::string& file, const YAML::Node& node, std::string path,
          const std::vector<std::string>& allowed, std::string key_suffix = "")
      : file_(file), node_(node), path_(std::move(path)), key_suffix_(std::move(key_suffix)) {
    if (!node_.IsDefined()) return;
    if (!node_.IsMap()) {
      failAt(file_, node_.Mark(), path_.empty() ? "(document)" : path_,
             "expected a mapping, got " + describe(node_));
    }
    std::set<std::string> seen;
    for (const auto& entry : node_) {
      const YAML::Node& key = entry.first;
      if (!key.IsScalar()) failAt(file_, key.Mark(), path_, "expected a key name");
      const std::string& name = key.Scalar();
      if (!seen.insert(name).second) failAt(file_, key.Mark(), keyPath(name), "duplicate key");
      bool known = false;
      for (const std::string& a : allowed) known = known || name == a;
      if (!known) {
        std::string expected;
        for (const std::string& a : allowed) expected += (expected.empty() ? "" : ", ") + a;
        failAt(file_, key.Mark(), keyPath(name), "unknown key (expected one of: " + expected + ")");
      }
    }
  }

  const std::string& file() const { return file_; }
  const YAML::Node& node() const { return node_; }
  bool defined() const { return node_.IsDefined(); }
  bool has(const std::string& key) const { return node_.IsDefined() && node_[key].IsDefined(); }
  YAML::Node get(const std::string& key) const {
    return node_.IsDefined() ? node_[key] : YAML::Node(YAML::NodeType::Undefined);
  }
  std::string keyPath(const std::string& key) const {
    return (path_.empty() ? key : path_ + "." + key) + key_suffix_;
  }
  const std::string& path() const { return path_; }
  YAML::Mark mark() const { return node_.IsDefined() ? node_.Mark() : YAML::Mark::null_mark(); }
  YAML::Mark mark(const std::string& key) const { return has(key) ? get(key).Mark() : mark(); }

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    failAt(file_, mark(key), keyPath(key), what);
  }

  void require(const std::string& key) const {
    if (!has(key)) fail(key, "required key missing");
  }

  // Numbers: `scale` converts the file's unit to SI after the range check in the file's unit.
  bool readDouble(const std::string& key, double& out, const Range& range,
                  double scale = 1.0) const {
    if (!has(key)) return false;
    out = numberAt(get(key), keyPath(key), range) * scale;
    return true;
  }

  bool readInt(const std::string& key, int& out, long long lo, long long hi) const {
    if (!has(key)) return false;
    const YAML::Node value = get(key);
    const long long v = toInteger(value, keyPath(key));
    if (v < lo || v > hi) {
      failAt(file_, value.Mark(), keyPath(key),
             "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
                 std::to_string(v));
    }
    out = static_cast<int>(v);
    return true;
  }

  bool readUint64(const std::string& key, std::uint64_t& out) const {
    if (!has(key)) return false;
    const YAML::Node value = get(key);
    const std::string text = scalarText(value, keyPath(key), "a non-negative integer");
    errno = 0;
    char* end = nullptr;
    const unsigned long long v = std::strtoull(text.c_str(), &end, 10);
    if (text.empty() || text[0] == '-' || text[0] == '+' || *end != '\0' || errno == ERANGE) {
      failAt(file_, value.Mark(), keyPath(key),
             "expected a non-negative integer below 2^64, got " + describe(value));
    }
    out = static_cast<std::uint64_t>(v);
    return true;
  }

  bool readBool(const std::string& key, bool& out) const {
    if (!has(key)) return false;
    const YAML::Node value = get(key);
    const std::string text = scalarText(value, keyPath(key), "true or false");
    if (text == "true" || text == "True" || text == "TRUE") {
      out = true;
    } else if (text == "false" || text == "False" || text == "FALSE") {
      out = false;
    } else {
      failAt(file_, value.Mark(), keyPath(key), "expected true or false, got " + describe(value));
    }
    return true;
  }

  bool readString(const std::string& key, std::string& out) const {
    if (!has(key)) return false;
    const YAML::Node value = get(key);
    if (!value.IsScalar()) {
      failAt(file_, value.Mark(), keyPath(key), "expected a string, got " + describe(value));
    }
    out = value.Scalar();
    return true;
  }

  bool readNumberList(const std::string& key, std::vector<double>& out, const Range& range,
                      double scale) const {
    if (!has(key)) return false;
    const YAML::Node value = get(key);
    if (!value.IsSequence()) {
      failAt(file_, value.Mark(), keyPath(key),
             "expected a list of numbers, got " + describe(value));
    }
    if (value.size() == 0) failAt(file_, value.Mark(), keyPath(key), "must not be empty");
    out.clear();
    for (std::size_t i = 0; i < value.size(); ++i) {
      out.push_back(numberAt(value[i], keyPath(key) + "[" + std::to_string(i) + "]", range) *
                    scale);
    }
    return true;
  }

 private:
  std::string scalarText(const YAML::Node& value, const std::string& key,
                         const std::string& expected) const {
    if (!value.IsScalar() || isQuoted(value)) {
      failAt(file_, value.Mark(), key,
             "expected " + expected + ", got " + (isQuoted(value) ? "the string " : "") +
                 describe(value));
    }
    return value.Scalar();
  }

  double numberAt(const YAML::Node& value, const std::string& key, const Range& range) const {
    const std::string text = scalarText(value, key, "a number");
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || *end != '\0' || !std::isfinite(v)) {
      failAt(file_, value.Mark(), key, "expected a finite number, got " + describe(value));
    }
    if (!range.contains(v)) {
      failAt(file_, value.Mark(), key, "must be " + range.text() + ", got " + formatNumber(v));
    }
    return v;
  }

  long long toInteger(const YAML::Node& value, const std::string& key) const {
    const std::string text = scalarText(value, key, "an integer");
    errno = 0;
    char* end = nullptr;
    const long long v = std::strtoll(text.c_str(), &end, 10);
    if (text.empty() || *end != '\0' || errno == ERANGE) {
      failAt(file_, value.Mark(), key, "expected an integer, got " + describe(value));
    }
    return v;
  }

  std::string file_;
  YAML::Node node_;
  std::string path_;
  std::string key_suffix_;
};

void parseNeedle(const Section& s, NeedleConfig& c) {
  s.readDouble("radius", c.radius, Range::closed(0.004, 0.03));
  s.readDouble("arc_deg", c.arc_rad, Range::closed(90, 300), degToRad(1.0));
  s.readDouble("wire_diameter", c.wire_diameter, Range::closed(0.0002, 0.002));
  s.readInt("segments", c.segments, 4, 64);
  s.readDouble("youngs_modulus_gpa", c.youngs_modulus, Range::positive(), 1e9);
}

void parseGrasp(const Section& s, GraspConfig& c) {
  s.readDouble("squeeze", c.squeeze, Range::closed(0.1, 50));
  s.readDouble("friction", c.friction, Range::closed(0.05, 2));
  s.readDouble("min_normal_force", c.min_normal_force, Range::positive());
  s.readDouble("close_command", c.close_command, Range::closed(-0.7, 0));
  s.readDouble("open_command", c.open_command, Range::closed(0.1, 1.396));
  s.readDouble("close_time", c.close_time, Range::positive());
  s.readDouble("open_time", c.open_time, Range::positive());
  s.readDouble("jaw_still_angle", c.jaw_still_angle, Range::positive());
  s.readDouble("jaw_still_time", c.jaw_still_time, Range::positive());
  s.readDouble("slip_position", c.slip_position, Range::positive());
  s.readDouble("slip_rotation", c.slip_rotation, Range::positive());
  s.readDouble("drop_time", c.drop_time, Range::positive());
}

void parseSimulation(const Section& s, SimulationConfig& c) {
  s.readDouble("timestep", c.timestep, Range::closed(0.0001, 0.002));
  s.readInt("solver_iterations", c.solver_iterations, 1, 1000);
  s.readDouble("solver_tolerance", c.solver_tolerance, Range::positive());
}

void parseMotion(const Section& s, MotionConfig& c) {
  s.readDouble("linear_speed", c.linear_speed, Range::closed(0.001, 0.2));
  s.readDouble("angular_speed", c.angular_speed, Range::closed(0.01, 5));
  s.readDouble("outer_joint_speed", c.outer_joint_speed, Range::closed(0.01, 5));
  s.readDouble("insertion_speed", c.insertion_speed, Range::closed(0.001, 0.5));
  s.readDouble("wrist_joint_speed", c.wrist_joint_speed, Range::closed(0.01, 10));
  s.readDouble("settle_time", c.settle_time, Range::closed(0, 1));
}

void parseCalibration(const Section& s, CalibrationConfig& c) {
  s.readDouble("sigma_base_rotation", c.sigma_base_rotation, Range::closed(0, 0.2));
  s.readDouble("sigma_base_translation", c.sigma_base_translation, Range::closed(0, 0.02));
  std::vector<double> joints;
  if (s.readNumberList("sigma_joint_offset", joints, Range::closed(0, 0.2), 1.0)) {
    if (joints.size() != c.sigma_joint_offset.size()) {
      s.fail("sigma_joint_offset",
             "expected 6 numbers (one per arm joint), got " + std::to_string(joints.size()));
    }
    std::copy(joints.begin(), joints.end(), c.sigma_joint_offset.begin());
  }
}

void parseGraspSet(const Section& s, GraspSetConfig& c) {
  s.readNumberList("depth_mm", c.depths_m, Range::closed(0, 5), 1e-3);
  s.readNumberList("tilt_deg", c.tilts_rad, Range::closed(-90, 90), degToRad(1.0));
  s.readNumberList("roll_deg", c.rolls_rad, Range::closed(0, 360), degToRad(1.0));
  s.readNumberList("arc_deg", c.arc_positions_rad, Range::closed(0, 360), degToRad(1.0));
}

void parsePlanner(const Section& s, PlannerConfig& c) {
  s.readDouble("time_limit", c.time_limit, Range::positive());
  s.readDouble("range", c.range, Range::positive());
  s.readDouble("handoff_probability", c.handoff_probability, Range::closed(0, 1));
  s.readBool("simplify", c.simplify);
  s.readDouble("workspace_half_extent", c.workspace_half_extent, Range::positive());
  s.readInt("max_iterations", c.max_iterations, 10, 10000000);
}

std::string joined(const std::vector<std::string>& items);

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
void parseExecutor(const Section& s, ExecutorConfig& c, const execution::ExecutorRegistry& reg) {
  if (!s.defined()) return;
  std::string type = c.type;
  const bool type_given = s.readString("type", type);
  const execution::ExecutorDescription* d = reg.find(type);
  if (!d) s.fail("type", "expected one of " + joined(reg.names()) + ", got '" + type + "'");
  std::vector<std::string> allowed{"type", "privileged"};
  for (const execution::ParameterSpec& p : d->parameters) allowed.push_back(p.name);
  for (const auto& entry : s.node()) {
    const std::string& key = entry.first.Scalar();
    if (key != "type" && key != "privileged" && !d->parameter(key)) {
      failAt(s.file(), entry.first.Mark(), s.keyPath(key),
             "unknown key (expected one of: " + joined(allowed) + ")");
    }
  }
  s.readBool("privileged", c.privileged);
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

void parsePerturbation(const Section& s, PerturbationConfig& c) {
  std::string mode;
  if (s.readString("mode", mode)) {
    if (mode == "injected") {
      c.mode = PerturbationMode::kInjected;
    } else if (mode == "physical") {
      c.mode = PerturbationMode::kPhysical;
    } else {
      s.fail("mode", "expected injected or physical, got '" + mode + "'");
    }
  }
  std::string hold;
  if (s.readString("hold", hold)) {
    if (hold == "contact") {
      c.hold = uncertainty::PerturbationHold::kContact;
    } else if (hold == "attach") {
      c.hold = uncertainty::PerturbationHold::kAttach;
    } else {
      s.fail("hold", "expected contact or attach, got '" + hold + "'");
    }
  }
  s.readBool("enabled", c.enabled);
  s.readDouble("magnitude", c.magnitude, Range::closed(0, 1.5));
  s.readDouble("jitter", c.jitter, Range::closed(0, 0.5));
  s.readDouble("p_normal", c.p_normal, Range::closed(0, 1));
  s.readDouble("p_radial", c.p_radial, Range::closed(0, 1));
  s.readDouble("p_tangent", c.p_tangent, Range::closed(0, 1));
}

// Keys only one of the two trackers reads.
std::vector<std::string> gaussianTrackerKeys() {
  return {"sigma_rotation", "sigma_depth", "sigma_lateral"};
}
std::vector<std::string> stereoTrackerKeys() {
  return {"width",
          "height",
          "image_noise",
          "blur",
          "specular",
          "shininess",
          "hand_eye_rotation",
          "hand_eye_translation",
          "mask_instruments",
          "particles",
          "lost_below",
          "retries",
          "retry_wait"};
}
// The fused tracker reads the stereo tracker's keys and these.
std::vector<std::string> fusedOnlyTrackerKeys() {
  return {"min_confidence",         "max_sigma_position",     "max_sigma_rotation",
          "process_sigma_position", "process_sigma_rotation", "handoff_sigma_rotation"};
}

void parseTracker(const Section& s, TrackerConfig& c) {
  std::string type;
  if (s.readString("type", type)) {
    if (type == "gaussian") {
      c.type = TrackerType::kGaussian;
    } else if (type == "stereo") {
      c.type = TrackerType::kStereo;
    } else if (type == "fused") {
      c.type = TrackerType::kFused;
    } else {
      s.fail("type", "expected one of gaussian, stereo, fused, got '" + type + "'");
    }
    // Keys of the other tracker beside an explicit type are a mistake; inherited ones are not.
    std::vector<std::string> foreign =
        c.type == TrackerType::kGaussian ? stereoTrackerKeys() : gaussianTrackerKeys();
    if (c.type != TrackerType::kFused) {
      for (const std::string& key : fusedOnlyTrackerKeys()) foreign.push_back(key);
    }
    for (const std::string& key : foreign) {
      if (s.has(key)) {
        s.fail(key, std::string("not a key of the ") + trackerTypeName(c.type) + " tracker");
      }
    }
  }
  s.readDouble("sigma_rotation", c.sigma_rotation, Range::closed(0, 0.5));
  s.readDouble("sigma_depth", c.sigma_depth, Range::closed(0, 0.02));
  s.readDouble("sigma_lateral", c.sigma_lateral, Range::closed(0, 0.02));
  s.readInt("width", c.width, 64, 1280);
  s.readInt("height", c.height, 48, 1024);
  s.readDouble("image_noise", c.image_noise, Range::closed(0, 64));
  s.readDouble("blur", c.blur, Range::closed(0, 10));
  double specular = 0.0;
  if (s.readDouble("specular", specular, Range::closed(0, 1))) c.specular = specular;
  s.readDouble("shininess", c.shininess, Range::closed(0, 1));
  s.readDouble("hand_eye_rotation", c.hand_eye_rotation, Range::closed(0, 0.2));
  s.readDouble("hand_eye_translation", c.hand_eye_translation, Range::closed(0, 0.02));
  s.readBool("mask_instruments", c.mask_instruments);
  s.readInt("particles", c.particles, 1, 4096);
  s.readDouble("lost_below", c.lost_below, Range::closed(0, 1));
  s.readInt("retries", c.retries, 0, 100);
  s.readDouble("retry_wait", c.retry_wait, Range::closed(0, 10));
  s.readDouble("min_confidence", c.min_confidence, Range::closed(0.01, 1));
  s.readDouble("max_sigma_position", c.max_sigma_position, Range::closed(0.0001, 0.05));
  s.readDouble("max_sigma_rotation", c.max_sigma_rotation, Range::closed(0.001, 1.5));
  s.readDouble("process_sigma_position", c.process_sigma_position, Range::closed(0, 0.01));
  s.readDouble("process_sigma_rotation", c.process_sigma_rotation, Range::closed(0, 0.5));
  s.readDouble("handoff_sigma_rotation", c.handoff_sigma_rotation, Range::closed(0, 1.5));
}

void parseTolerance(const Section& s, ToleranceConfig& c) {
  s.readDouble("position", c.position, Range::positive());
  s.readDouble("rotation", c.rotation, Range::positive());
}

// The sections a condition (or a grid key) may override, in the order they are applied.
const std::vector<std::string>& overridableSections() {
  static const std::vector<std::string> names{
      "needle", "grasp",       "grasp_set",    "planner", "executor", "simulation",
      "motion", "calibration", "perturbation", "tracker", "tolerance"};
  return names;
}

// The keys of a mapping that holds the overridable sections between `before` and `after`.
std::vector<std::string> keysAround(std::vector<std::string> before,
                                    const std::vector<std::string>& after) {
  const auto& sections = overridableSections();
  before.insert(before.end(), sections.begin(), sections.end());
  before.insert(before.end(), after.begin(), after.end());
  return before;
}

// Keys of each section a condition may override.
std::vector<std::string> sectionKeys(const std::string& section,
                                     const execution::ExecutorRegistry& reg) {
  if (section == "needle") {
    return {"radius", "arc_deg", "wire_diameter", "segments", "youngs_modulus_gpa"};
  }
  if (section == "grasp") {
    return {"squeeze",        "friction",      "min_normal_force", "close_command",
            "open_command",   "close_time",    "open_time",        "jaw_still_angle",
            "jaw_still_time", "slip_position", "slip_rotation",    "drop_time"};
  }
  if (section == "simulation") return {"timestep", "solver_iterations", "solver_tolerance"};
  if (section == "motion") {
    return {"linear_speed",    "angular_speed",     "outer_joint_speed",
            "insertion_speed", "wrist_joint_speed", "settle_time"};
  }
  if (section == "calibration") {
    return {"sigma_base_rotation", "sigma_base_translation", "sigma_joint_offset"};
  }
  if (section == "grasp_set") return {"depth_mm", "tilt_deg", "roll_deg", "arc_deg"};
  if (section == "planner") {
    return {"time_limit",    "range", "handoff_probability", "simplify", "workspace_half_extent",
            "max_iterations"};
  }
  if (section == "executor") {
    // Every type's keys: which of them a section may hold depends on its type (parseExecutor).
    std::vector<std::string> keys{"type"};
    for (const std::string& name : reg.names()) {
      for (const execution::ParameterSpec& p : reg.find(name)->parameters) {
        if (std::find(keys.begin(), keys.end(), p.name) == keys.end()) keys.push_back(p.name);
      }
    }
    return keys;
  }
  if (section == "perturbation") {
    return {"mode", "hold", "enabled", "magnitude", "jitter", "p_normal", "p_radial", "p_tangent"};
  }
  if (section == "tracker") {
    std::vector<std::string> keys{"type"};
    for (const auto& k : gaussianTrackerKeys()) keys.push_back(k);
    for (const auto& k : stereoTrackerKeys()) keys.push_back(k);
    for (const auto& k : fusedOnlyTrackerKeys()) keys.push_back(k);
    return keys;
  }
  if (section == "tolerance") return {"position", "rotation"};
  return {};
}

// The sub-section `name` of `parent`, key-checked.
Section subSection(
    const Section& parent, const std::string& name,
    const execution::ExecutorRegistry& reg = execution::ExecutorRegistry::builtins()) {
  return Section(parent.file(), parent.get(name), parent.keyPath(name), sectionKeys(name, reg));
}

// Cross-field checks of a merged set of sections. `parent` is the mapping holding the sections
// that were just applied (the document or one condition); errors point at what it overrides.
void checkSections(const Section& parent, const ConditionSettings& c) {
  const Section pert = subSection(parent, "perturbation");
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
      const Section grasp = subSection(parent, "grasp_set");
      const Section needle = subSection(parent, "needle");
      const bool on_grasp = grasp.has("arc_deg") || !needle.has("arc_deg");
      failAt(parent.file(), on_grasp ? grasp.mark("arc_deg") : needle.mark("arc_deg"),
             on_grasp ? grasp.keyPath("arc_deg") : needle.keyPath("arc_deg"),
             "grasp position " + formatNumber(phi / degToRad(1.0)) +
                 " deg lies beyond the needle's arc of " + formatNumber(arc / degToRad(1.0)) +
                 " deg");
    }
  }
}

// Reads the keys present in `s`, the section named `name`, into its part of `c`.
void applySection(const std::string& name, const Section& s, ConditionSettings& c,
                  const execution::ExecutorRegistry& reg) {
  if (name == "needle") parseNeedle(s, c.needle);
  if (name == "grasp") parseGrasp(s, c.grasp);
  if (name == "grasp_set") parseGraspSet(s, c.grasp_set);
  if (name == "planner") parsePlanner(s, c.planner);
  if (name == "executor") parseExecutor(s, c.executor, reg);
  if (name == "simulation") parseSimulation(s, c.simulation);
  if (name == "motion") parseMotion(s, c.motion);
  if (name == "calibration") parseCalibration(s, c.calibration);
  if (name == "perturbation") parsePerturbation(s, c.perturbation);
  if (name == "tracker") parseTracker(s, c.tracker);
  if (name == "tolerance") parseTolerance(s, c.tolerance);
}

// Applies the sections present in `parent` (experiment level, one condition or one grid cell)
// onto `c`.
void applySections(const Section& parent, ConditionSettings& c,
                   const execution::ExecutorRegistry& reg) {
  for (const std::string& name : overridableSections()) {
    if (name == "executor") {
      // Which keys are known depends on the type: parseExecutor checks them.
      std::vector<std::string> present;
      const YAML::Node node = parent.get(name);
      if (node.IsDefined() && node.IsMap()) {
        for (const auto& entry : node) {
          if (entry.first.IsScalar()) present.push_back(entry.first.Scalar());
        }
      }
      applySection(name, Section(parent.file(), node, parent.keyPath(name), present), c, reg);
      continue;
    }
    applySection(name, subSection(parent, name, reg), c, reg);
  }
  checkSections(parent, c);
}

PaperFigures parsePaper(const Section& s, int default_trials) {
  PaperFigures p;
  p.trials = default_trials;
  s.readInt("trials", p.trials, 1, kMaxTrials);
  s.require("successes");
  s.readInt("successes", p.successes, 0, p.trials);
  const Section failures(s.file(), s.get("failures"), s.keyPath("failures"),
                         {"F", "I", "M", "D", "T", "E"});
  int sum = 0;
  for (std::size_t i = 0; i < kFailureCodes.size(); ++i) {
    failures.readInt(std::string(1, kFailureCodes[i]), p.failures[i], 0, kMaxTrials);
    sum += p.failures[i];
  }
  if (sum > p.trials - p.successes) {
    failAt(s.file(), failures.mark(), failures.path(),
           "failures sum to " + std::to_string(sum) + " but only " +
               std::to_string(p.trials - p.successes) + " trials failed");
  }
  return p;
}

void parseReport(const Section& s, ReportConfig& r) {
  s.readString("column", r.column);
  if (s.has("control")) {
    const Section c(s.file(), s.get("control"), s.keyPath("control"),
                    {"label", "successes", "trials", "experiment", "condition"});
    ControlConfig control;
    c.require("label");
    c.readString("label", control.label);
    c.require("trials");
    c.readInt("trials", control.trials, 1, kMaxTrials);
    c.require("successes");
    c.readInt("successes", control.successes, 0, control.trials);
    std::string experiment;
    if (c.readString("experiment", experiment)) control.experiment = experiment;
    c.readInt("condition", control.condition, 0, kMaxConditions - 1);
    r.control = control;
  }
  if (s.has("control_condition")) {
    if (r.control) s.fail("control_condition", "give either 'control' or 'control_condition'");
    int index = 0;
    s.readInt("control_condition", index, 0, kMaxConditions - 1);
    r.control_condition = index;
  }
}

bool validName(const std::string& name) {
  if (name.empty() || name == "." || name == ".." || name == "plots") return false;
  for (char ch : name) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') ||
                    (ch >= '0' && ch <= '9') || ch == '_' || ch == '-' || ch == '.';
    if (!ok) return false;
  }
  return true;
}

std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw util::InputError(path + ": cannot open");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

YAML::Node parseYaml(const std::string& source, const std::string& text) {
  try {
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw util::InputError(location(source, e.mark) + ": YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw util::InputError(location(source, e.mark) + ": YAML error: " + e.msg);
  }
}

std::string joined(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

// A key of `grid:` ("section.key") and its list of values.
struct GridKey {
  std::string section;
  std::string key;
  YAML::Node values;  // a non-empty sequence

  std::string name() const { return section + "." + key; }
};

// A grid value as a label shows it: "0.2", "lpc", "[3, 4]".
std::string valueText(const YAML::Node& value) {
  YAML::Emitter out;
  out << YAML::Flow << value;
  return out.c_str();
}

// Reads `grid:` and checks every value as the same key written in a condition; a bad value is
// named by its list index and points at its own line and column.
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
  for (const auto& entry : grid) {
    const YAML::Node& name = entry.first;
    if (!name.IsScalar()) failAt(file, name.Mark(), "grid", "expected a key name");
    const std::string path = "grid." + name.Scalar();
    if (!seen.insert(name.Scalar()).second) failAt(file, name.Mark(), path, "duplicate key");
    const std::size_t dot = name.Scalar().find('.');
    GridKey k;
    k.section = name.Scalar().substr(0, dot);
    k.key = dot == std::string::npos ? "" : name.Scalar().substr(dot + 1);
    const std::vector<std::string>& sections = overridableSections();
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
      applySection(k.section,
                   Section(file, one, "grid." + k.section, allowed, "[" + std::to_string(j) + "]"),
                   scratch, reg);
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

// The conditions of a grid, first key varying slowest: each cell is a YAML override node
// {section: {key: value, ...}, ...} applied like a condition's sections.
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
    applySections(Section(top.file(), overrides, "grid", overridableSections()), settings, reg);
    conditions.push_back(std::move(c));
  }
  return conditions;
}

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

// `paper_points:` attaches the paper's figures to cells of the grid.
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
                        {"at", "successes", "trials", "failures"});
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
                     keysAround({"label"}, {"paper"}));
    ResolvedCondition c;
    c.index = static_cast<int>(k);
    cs.require("label");
    cs.readString("label", c.label);
    if (c.label.empty()) cs.fail("label", "must not be empty");
    ConditionSettings& settings = c;
    settings = base;
    applySections(cs, settings, reg);
    if (cs.has("paper")) {
      c.paper = parsePaper(
          Section(file, cs.get("paper"), cs.keyPath("paper"), {"successes", "trials", "failures"}),
          trials);
    }
    conditions.push_back(std::move(c));
  }
  return conditions;
}

ExperimentConfig parseExperiment(const std::string& file, const std::string& text,
                                 const YAML::Node& root, const execution::ExecutorRegistry& reg) {
  if (!root.IsMap()) {
    throw util::InputError(location(file, root.Mark()) +
                           ": expected a mapping with 'name' and 'conditions', got " +
                           describe(root));
  }
  const Section top(file, root, "",
                    keysAround({"name", "title", "master_seed", "trials"},
                               {"report", "conditions", "grid", "paper_points"}));
  ExperimentConfig config;
  config.source = file;
  config.source_text = text;
  top.require("name");
  top.readString("name", config.name);
  if (!validName(config.name)) {
    top.fail("name", "'" + config.name +
                         "' is not a valid directory name (letters, digits, '_', '-', '.')");
  }
  config.title = config.name;
  top.readString("title", config.title);
  top.readUint64("master_seed", config.master_seed);
  top.readInt("trials", config.trials, 1, kMaxTrials);

  ConditionSettings base;
  applySections(top, base, reg);

  if (top.has("grid")) {
    if (top.has("conditions")) {
      top.fail("conditions", "give either 'conditions' or 'grid', not both");
    }
    const std::vector<GridKey> keys = readGridKeys(top, base, reg);
    config.conditions = expandGrid(top, keys, base, reg);
    for (const GridKey& k : keys) {
      GridAxis axis{k.name(), {}};
      for (const YAML::Node& v : k.values) axis.values.push_back(valueText(v));
      config.grid.push_back(std::move(axis));
    }
    if (top.has("paper_points")) readPaperPoints(top, keys, config);
  } else {
    if (top.has("paper_points")) {
      top.fail("paper_points", "belongs to a 'grid' (a condition has its own 'paper')");
    }
    if (!top.has("conditions")) top.fail("conditions", "required key missing (or give 'grid')");
    config.conditions = readConditions(top, base, config.trials, reg);
  }

  const Section report(file, top.get("report"), "report",
                       {"column", "control", "control_condition"});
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

}  // namespace

ExperimentConfig loadExperiment(const std::string& path, const execution::ExecutorRegistry& reg) {
  const std::string text = readText(path);
  const YAML::Node root = parseYaml(path, text);
  if (root.IsMap() && root["include"].IsDefined()) {
    throw util::InputError(location(path, root["include"].Mark()) +
                           ": key 'include': this is a list file; load it as a list");
  }
  return parseExperiment(path, text, root, reg);
}

ExperimentConfig parseExperimentText(const std::string& source, const std::string& text,
                                     const execution::ExecutorRegistry& reg) {
  const YAML::Node root = parseYaml(source, text);
  if (root.IsMap() && root["include"].IsDefined()) {
    throw util::InputError(location(source, root["include"].Mark()) +
                           ": key 'include': this is a list file, not an experiment");
  }
  return parseExperiment(source, text, root, reg);
}

std::vector<ExperimentConfig> loadExperimentList(const std::string& path,
                                                 const execution::ExecutorRegistry& reg) {
  const std::string text = readText(path);
  const YAML::Node root = parseYaml(path, text);
  if (!(root.IsMap() && root["include"].IsDefined())) {
    return {parseExperiment(path, text, root, reg)};
  }
  const Section top(path, root, "", {"include"});
  const YAML::Node include = top.get("include");
  if (!include.IsSequence() || include.size() == 0) {
    top.fail("include", "expected a non-empty list of experiment files, got " + describe(include));
  }
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  std::vector<ExperimentConfig> list;
  std::set<std::string> names;
  for (std::size_t i = 0; i < include.size(); ++i) {
    const std::string key = "include[" + std::to_string(i) + "]";
    if (!include[i].IsScalar()) {
      failAt(path, include[i].Mark(), key, "expected a file name, got " + describe(include[i]));
    }
    const std::string file = (dir / include[i].Scalar()).string();
    const std::string sub_text = readText(file);
    const YAML::Node sub = parseYaml(file, sub_text);
    if (sub.IsMap() && sub["include"].IsDefined()) {
      failAt(path, include[i].Mark(), key, "'" + file + "' is itself a list file");
    }
    ExperimentConfig config = parseExperiment(file, sub_text, sub, reg);
    if (!names.insert(config.name).second) {
      failAt(path, include[i].Mark(), key,
             "experiment name '" + config.name + "' appears twice in the list");
    }
    list.push_back(std::move(config));
  }
  return list;
}

void applySetting(ExperimentConfig& config, const std::string& assignment,
                  const execution::ExecutorRegistry& reg) {
  const std::string where = "--set " + assignment;
  const auto eq = assignment.find('=');
  const auto dot = assignment.find('.');
  if (eq == std::string::npos || dot == std::string::npos || dot > eq || dot == 0 ||
      dot + 1 == eq) {
    throw util::InputError(where + ": expected SECTION.KEY=VALUE, e.g. simulation.timestep=0.001");
  }
  const std::string section = assignment.substr(0, dot);
  const std::string key = assignment.substr(dot + 1, eq - dot - 1);
  YAML::Node value;
  try {
    value = YAML::Load(assignment.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    throw util::InputError(where + ": YAML syntax error in the value: " + e.msg);
  }
  YAML::Node root;
  root[section][key] = value;
  const std::vector<std::string> overridable = {
      "needle", "grasp",       "grasp_set",    "planner", "executor", "simulation",
      "motion", "calibration", "perturbation", "tracker", "tolerance"};
  for (ResolvedCondition& c : config.conditions) {
    const Section parent(where, root, "", overridable);
    applySections(parent, c, reg);
  }
}

ExperimentConfig loadExperiment(const std::string& path) {
  return loadExperiment(path, execution::ExecutorRegistry::builtins());
}
ExperimentConfig parseExperimentText(const std::string& source, const std::string& text) {
  return parseExperimentText(source, text, execution::ExecutorRegistry::builtins());
}
std::vector<ExperimentConfig> loadExperimentList(const std::string& path) {
  return loadExperimentList(path, execution::ExecutorRegistry::builtins());
}
void applySetting(ExperimentConfig& config, const std::string& assignment) {
  applySetting(config, assignment, execution::ExecutorRegistry::builtins());
}

void applyTrialsOverride(ExperimentConfig& config, int trials) {
  if (trials < 1 || trials > kMaxTrials) {
    throw util::InputError("--trials: must be in [1, " + std::to_string(kMaxTrials) + "], got " +
                           std::to_string(trials));
  }
  config.trials = trials;
}

void applySeedOverride(ExperimentConfig& config, std::uint64_t master_seed) {
  config.master_seed = master_seed;
}

void applyOverrides(ExperimentConfig& config, std::optional<int> trials,
                    std::optional<std::uint64_t> master_seed) {
  if (trials) applyTrialsOverride(config, *trials);
  if (master_seed) applySeedOverride(config, *master_seed);
}

}  // namespace needlebench::experiment
