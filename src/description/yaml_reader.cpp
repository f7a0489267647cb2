#include "description/yaml_reader.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <utility>

#include "util/error.hpp"

namespace needlebench::description {

std::string formatNumber(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", value);
  return buffer;
}

std::string location(const std::string& file, const YAML::Mark& mark) {
  if (mark.is_null()) return file;
  return file + ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
}

void failAt(const std::string& file, const YAML::Mark& mark, const std::string& key,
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

std::optional<std::size_t> invalidUtf8At(std::string_view text) {
  std::size_t i = 0;
  while (i < text.size()) {
    const auto b = static_cast<unsigned char>(text[i]);
    std::size_t length = 0;
    unsigned int code = 0;
    unsigned int min = 0;
    if (b < 0x80) {
      ++i;
      continue;
    } else if ((b & 0xE0) == 0xC0) {
      length = 2, code = b & 0x1Fu, min = 0x80;
    } else if ((b & 0xF0) == 0xE0) {
      length = 3, code = b & 0x0Fu, min = 0x800;
    } else if ((b & 0xF8) == 0xF0) {
      length = 4, code = b & 0x07u, min = 0x10000;
    } else {
      return i;
    }
    if (i + length > text.size()) return i;
    for (std::size_t k = 1; k < length; ++k) {
      const auto c = static_cast<unsigned char>(text[i + k]);
      if ((c & 0xC0) != 0x80) return i;
      code = (code << 6) | (c & 0x3Fu);
    }
    if (code < min || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) return i;
    i += length;
  }
  return std::nullopt;
}

std::string joined(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

std::string valueText(const YAML::Node& value) {
  YAML::Emitter out;
  out << YAML::Flow << value;
  return out.c_str();
}

std::string readText(const std::string& path) {
  // Only regular files of bounded size: a device (/dev/zero) or a FIFO would be read forever.
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) throw util::InputError(path + ": cannot open");
  if (!std::filesystem::is_regular_file(status)) {
    throw util::InputError(path + ": not a regular file");
  }
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw util::InputError(path + ": cannot open");
  if (size > kMaxInputBytes) {
    throw util::InputError(path + ": " + std::to_string(size) + " bytes, more than the " +
                           std::to_string(kMaxInputBytes) + " an experiment file may have");
  }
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

bool Range::contains(double v) const {
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (hi_open ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

std::string Range::text() const {
  if (std::isinf(lo) && std::isinf(hi)) return "finite";
  if (std::isinf(hi)) return std::string(lo_open ? "> " : ">= ") + formatNumber(lo);
  if (std::isinf(lo)) return std::string(hi_open ? "< " : "<= ") + formatNumber(hi);
  return std::string("in ") + (lo_open ? "(" : "[") + formatNumber(lo) + ", " + formatNumber(hi) +
         (hi_open ? ")" : "]");
}

Section::Section(const std::string& file, const YAML::Node& node, std::string path,
                 const std::vector<std::string>& allowed, std::string key_suffix)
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
      failAt(file_, key.Mark(), keyPath(name),
             "unknown key (expected one of: " + joined(allowed) + ")");
    }
  }
}

YAML::Node Section::get(const std::string& key) const {
  return node_.IsDefined() ? node_[key] : YAML::Node(YAML::NodeType::Undefined);
}

std::string Section::keyPath(const std::string& key) const {
  return (path_.empty() ? key : path_ + "." + key) + key_suffix_;
}

YAML::Mark Section::mark() const {
  return node_.IsDefined() ? node_.Mark() : YAML::Mark::null_mark();
}

YAML::Mark Section::mark(const std::string& key) const {
  return has(key) ? get(key).Mark() : mark();
}

void Section::fail(const std::string& key, const std::string& what) const {
  failAt(file_, mark(key), keyPath(key), what);
}

void Section::require(const std::string& key) const {
  if (!has(key)) fail(key, "required key missing");
}

bool Section::readDouble(const std::string& key, double& out, const Range& range,
                         double scale) const {
  if (!has(key)) return false;
  out = numberAt(get(key), keyPath(key), range) * scale;
  return true;
}

bool Section::readInt(const std::string& key, int& out, long long lo, long long hi) const {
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

bool Section::readUint64(const std::string& key, std::uint64_t& out) const {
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

bool Section::readBool(const std::string& key, bool& out) const {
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

bool Section::readString(const std::string& key, std::string& out) const {
  if (!has(key)) return false;
  const YAML::Node value = get(key);
  if (!value.IsScalar()) {
    failAt(file_, value.Mark(), keyPath(key), "expected a string, got " + describe(value));
  }
  // Refused here, at its line and column: the summaries are JSON, which holds UTF-8 only.
  if (const auto at = invalidUtf8At(value.Scalar())) {
    char byte[8];
    std::snprintf(byte, sizeof byte, "0x%02X", static_cast<unsigned char>(value.Scalar()[*at]));
    failAt(file_, value.Mark(), keyPath(key),
           std::string("not valid UTF-8 (byte ") + byte + " at offset " + std::to_string(*at) +
               " of the string)");
  }
  out = value.Scalar();
  return true;
}

bool Section::readNumberList(const std::string& key, std::vector<double>& out, const Range& range,
                             double scale) const {
  if (!has(key)) return false;
  const YAML::Node value = get(key);
  if (!value.IsSequence()) {
    failAt(file_, value.Mark(), keyPath(key), "expected a list of numbers, got " + describe(value));
  }
  if (value.size() == 0) failAt(file_, value.Mark(), keyPath(key), "must not be empty");
  out.clear();
  for (std::size_t i = 0; i < value.size(); ++i) {
    out.push_back(numberAt(value[i], keyPath(key) + "[" + std::to_string(i) + "]", range) * scale);
  }
  return true;
}

std::string Section::scalarText(const YAML::Node& value, const std::string& key,
                                const std::string& expected) const {
  if (!value.IsScalar() || isQuoted(value)) {
    failAt(file_, value.Mark(), key,
           "expected " + expected + ", got " + (isQuoted(value) ? "the string " : "") +
               describe(value));
  }
  return value.Scalar();
}

double Section::numberAt(const YAML::Node& value, const std::string& key,
                         const Range& range) const {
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

long long Section::toInteger(const YAML::Node& value, const std::string& key) const {
  const std::string text = scalarText(value, key, "an integer");
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno == ERANGE) {
    failAt(file_, value.Mark(), key, "expected an integer, got " + describe(value));
  }
  return v;
}

}  // namespace needlebench::description
