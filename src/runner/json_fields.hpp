// Typed reads of the JSON files needlebench reads back (trials.jsonl lines, run and shard
// manifests) that name the key when a field is missing or of the wrong type or range, so that a
// corrupt file is refused with one line naming the file and key ("key 'experiments[0].trials':
// expected an integer in [1, 100000], got string"), never with the JSON library's raw message.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace needlebench::runner {

// What a field read found wrong; what() is "key 'PATH': expected ..., got ...". Callers prefix
// the file (and line) it came from.
class JsonFieldError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace json_fields {

using Json = nlohmann::ordered_json;

inline std::string typeOf(const Json& j) {
  if (j.is_number_integer() || j.is_number_unsigned()) return "integer " + j.dump();
  if (j.is_number_float()) return "number " + j.dump();
  return j.type_name();
}

[[noreturn]] inline void fail(const std::string& key, const std::string& expected,
                              const Json& got) {
  throw JsonFieldError("key '" + key + "': expected " + expected + ", got " + typeOf(got));
}

// j[key], which must be there ("PATH" of the message: prefix + key).
inline const Json& at(const Json& j, const std::string& prefix, const char* key) {
  if (!j.is_object()) fail(prefix.empty() ? "(top level)" : prefix, "an object", j);
  const auto it = j.find(key);
  if (it == j.end()) throw JsonFieldError("key '" + prefix + key + "': missing");
  return *it;
}

inline std::string text(const Json& j, const std::string& prefix, const char* key) {
  const Json& v = at(j, prefix, key);
  if (!v.is_string()) fail(prefix + key, "a string", v);
  return v.get<std::string>();
}

inline long long integer(const Json& j, const std::string& prefix, const char* key, long long lo,
                         long long hi) {
  const Json& v = at(j, prefix, key);
  const std::string range =
      "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (v.is_number_unsigned()) {
    if (v.get<std::uint64_t>() > static_cast<std::uint64_t>(hi)) fail(prefix + key, range, v);
    return static_cast<long long>(v.get<std::uint64_t>());
  }
  if (!v.is_number_integer()) fail(prefix + key, range, v);
  const long long x = v.get<long long>();
  if (x < lo || x > hi) fail(prefix + key, range, v);
  return x;
}

inline int integer32(const Json& j, const std::string& prefix, const char* key, int lo, int hi) {
  return static_cast<int>(integer(j, prefix, key, lo, hi));
}

inline std::uint64_t unsigned64(const Json& j, const std::string& prefix, const char* key) {
  const Json& v = at(j, prefix, key);
  if (v.is_number_unsigned()) return v.get<std::uint64_t>();
  if (v.is_number_integer() && v.get<long long>() >= 0) {
    return static_cast<std::uint64_t>(v.get<long long>());
  }
  fail(prefix + key, "an integer in [0, 2^64 - 1]", v);
}

// A number; null reads as NaN (how NaN is written).
inline double number(const Json& j, const std::string& prefix, const char* key) {
  const Json& v = at(j, prefix, key);
  if (v.is_null()) return std::numeric_limits<double>::quiet_NaN();
  if (!v.is_number()) fail(prefix + key, "a number", v);
  return v.get<double>();
}

inline bool boolean(const Json& j, const std::string& prefix, const char* key) {
  const Json& v = at(j, prefix, key);
  if (!v.is_boolean()) fail(prefix + key, "true or false", v);
  return v.get<bool>();
}

inline const Json& array(const Json& j, const std::string& prefix, const char* key) {
  const Json& v = at(j, prefix, key);
  if (!v.is_array()) fail(prefix + key, "an array", v);
  return v;
}

inline std::vector<std::string> texts(const Json& j, const std::string& prefix, const char* key) {
  std::vector<std::string> out;
  const Json& v = array(j, prefix, key);
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_string()) fail(prefix + key + "[" + std::to_string(i) + "]", "a string", v[i]);
    out.push_back(v[i].get<std::string>());
  }
  return out;
}

// "prefix" of the i-th element of array `key`: "KEY[i]."
inline std::string element(const std::string& prefix, const char* key, std::size_t i) {
  return prefix + key + "[" + std::to_string(i) + "].";
}

}  // namespace json_fields
}  // namespace needlebench::runner
