// The parameters an executor type declares and the values a condition gives them
// (execution/registry.hpp). Light on purpose: the experiment configuration holds them.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace needlebench::execution {

using ParameterValue = std::variant<double, long long, bool, std::string>;

// One key of an executor's YAML section besides `type`.
struct ParameterSpec {
  enum class Kind {
    kNumber,   // a finite number within [lo, hi] (lo excluded when lo_open)
    kInteger,  // an integer within [lo, hi]
    kBool,
    kString,
    kPath,  // a file that must exist, relative to the experiment file's folder; held absolute
  };
  std::string name;
  Kind kind = Kind::kNumber;
  std::optional<ParameterValue> default_value;  // none: the key is required
  double lo = -1e308;
  double hi = 1e308;
  bool lo_open = false;
  std::string doc;  // one line, with the unit

  static ParameterSpec number(std::string name, double default_value, double lo, double hi,
                              bool lo_open, std::string doc);
  static ParameterSpec integer(std::string name, long long default_value, long long lo,
                               long long hi, std::string doc);
  static ParameterSpec flag(std::string name, bool default_value, std::string doc);
  static ParameterSpec text(std::string name, std::optional<std::string> default_value,
                            std::string doc);
  static ParameterSpec path(std::string name, std::string doc);  // required
  // "> 0", "in [1, 1000]", "true or false", ...: what the loader says a value must be.
  std::string rangeText() const;
};

// The values of one condition's `executor:` section: every parameter of its type, in the
// type's declaration order, defaults filled in. Accessors throw std::out_of_range for a name
// the type does not declare and std::bad_variant_access for the wrong kind.
class ExecutorParameters {
 public:
  bool has(const std::string& name) const;
  double number(const std::string& name) const;
  long long integer(const std::string& name) const;
  bool flag(const std::string& name) const;
  const std::string& text(const std::string& name) const;  // kString and kPath
  const ParameterValue& value(const std::string& name) const;
  void set(const std::string& name, ParameterValue v);  // replaces or appends
  const std::vector<std::pair<std::string, ParameterValue>>& values() const { return values_; }
  bool operator==(const ExecutorParameters& o) const { return values_ == o.values_; }

 private:
  std::vector<std::pair<std::string, ParameterValue>> values_;
};

// Thrown by ExecutorDescription::validate: `key` is the parameter at fault ("" for the section).
struct ParameterError : std::runtime_error {
  ParameterError(std::string key_name, const std::string& what)
      : std::runtime_error(what), key(std::move(key_name)) {}
  std::string key;
};

}  // namespace needlebench::execution
