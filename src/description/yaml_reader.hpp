// The strict YAML reader of experiment files: one mapping at a time, every key checked against
// a list, every value read into a typed, range-checked C++ value. Each error is a
// util::InputError of one line, "FILE:LINE:COL: key 'a.b[2]': what" (1-based line and column of
// the offending node), so that the CLI exits 2 before any trial runs. Nothing here knows the
// experiment's keys: the schema (description/schema.hpp) does.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace needlebench::description {

// "%g" of `value`: how messages and generated documentation print numbers.
std::string formatNumber(double value);

// "FILE:LINE:COL" of `mark` (1-based), or FILE for a null mark.
std::string location(const std::string& file, const YAML::Mark& mark);

// Throws util::InputError "FILE:LINE:COL: key 'KEY': WHAT".
[[noreturn]] void failAt(const std::string& file, const YAML::Mark& mark, const std::string& key,
                         const std::string& what);

// What a node is, for messages: "nothing", "null", "a list", "a mapping", "'text'".
std::string describe(const YAML::Node& node);

// A scalar written in quotes ("0.01"): a string, never a number or a bool.
bool isQuoted(const YAML::Node& node);

// The offset of the first byte of `text` that is not part of well-formed UTF-8 (overlong forms,
// surrogates and code points above U+10FFFF are not), or nothing when all of it is.
std::optional<std::size_t> invalidUtf8At(std::string_view text);

// "a, b, c".
std::string joined(const std::vector<std::string>& items);

// A value as a grid label shows it (flow style): "0.2", "lpc", "[3, 4]".
std::string valueText(const YAML::Node& value);

// The whole content of `path`; InputError "PATH: cannot open".
// Largest experiment or list file read (bytes); the committed ones are a few kB.
inline constexpr std::uintmax_t kMaxInputBytes = 16u << 20;
// The text of a regular file (exit-2 errors: missing, not a regular file, too large).
std::string readText(const std::string& path);

// `text` parsed; InputError "SOURCE:LINE:COL: YAML syntax error: ..." when it is not YAML.
YAML::Node parseYaml(const std::string& source, const std::string& text);

// A closed, half-open or open interval of allowed values; infinite ends mean "no bound".
struct Range {
  double lo = -HUGE_VAL;
  double hi = HUGE_VAL;
  bool lo_open = false;
  bool hi_open = false;

  static Range closed(double a, double b) { return {a, b, false, false}; }
  static Range positive() { return {0.0, HUGE_VAL, true, false}; }
  static Range nonNegative() { return {0.0, HUGE_VAL, false, false}; }
  static Range any() { return {}; }

  bool contains(double v) const;
  // "> 0", ">= 0", "in [0.004, 0.03]", "in (0, 1]": what messages say a value must be.
  std::string text() const;
};

// One YAML mapping of the file: rejects duplicate and unknown keys on construction, then reads
// typed, range-checked values. An absent section (undefined node) reads as empty. `path` is the
// mapping's key path ("conditions[1].needle", "" for the document); `key_suffix` follows every
// key in messages: "[2]" names the list element a grid value came from.
class Section {
 public:
  Section(const std::string& file, const YAML::Node& node, std::string path,
          const std::vector<std::string>& allowed, std::string key_suffix = "");

  const std::string& file() const { return file_; }
  const YAML::Node& node() const { return node_; }
  bool defined() const { return node_.IsDefined(); }
  bool has(const std::string& key) const { return node_.IsDefined() && node_[key].IsDefined(); }
  YAML::Node get(const std::string& key) const;
  // "path.key" + suffix: the key as messages name it.
  std::string keyPath(const std::string& key) const;
  const std::string& path() const { return path_; }
  // The mark of the mapping, or of its key `key` when present (else the mapping's).
  YAML::Mark mark() const;
  YAML::Mark mark(const std::string& key) const;

  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  void require(const std::string& key) const;  // "required key missing"

  // Each reader returns false (and leaves `out` alone) when the key is absent, and throws
  // InputError at the value's line:column when it is not what the reader reads.
  // Numbers: `scale` converts the file's unit to SI after the range check in the file's unit.
  bool readDouble(const std::string& key, double& out, const Range& range,
                  double scale = 1.0) const;
  bool readInt(const std::string& key, int& out, long long lo, long long hi) const;
  bool readUint64(const std::string& key, std::uint64_t& out) const;
  bool readBool(const std::string& key, bool& out) const;
  // Any scalar, quoted or not; it must be well-formed UTF-8 (every summary is JSON).
  bool readString(const std::string& key, std::string& out) const;
  // A non-empty list of numbers, each checked against `range` and scaled.
  bool readNumberList(const std::string& key, std::vector<double>& out, const Range& range,
                      double scale) const;

 private:
  std::string scalarText(const YAML::Node& value, const std::string& key,
                         const std::string& expected) const;
  double numberAt(const YAML::Node& value, const std::string& key, const Range& range) const;
  long long toInteger(const YAML::Node& value, const std::string& key) const;

  std::string file_;
  YAML::Node node_;
  std::string path_;
  std::string key_suffix_;
};

}  // namespace needlebench::description
