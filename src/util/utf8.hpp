// Text that needlebench writes: UTF-8 validity of what goes into JSON (manifests, summaries,
// trials.jsonl: the experiment files' text, --set settings), and messages kept to one line.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

namespace needlebench::util {

// The offset of the first byte that does not begin or continue a well-formed UTF-8 sequence
// (RFC 3629: no overlong forms, no surrogates, nothing above U+10FFFF); nullopt when `text` is
// valid UTF-8.
std::optional<std::size_t> firstInvalidUtf8(const std::string& text);

// `text` as one line: newlines, carriage returns and the other ASCII control characters shown
// as \n, \r, \xNN (an error message quoting bad input stays the one line the CLI promises).
std::string oneLine(const std::string& text);

// "LINE:COL" (1-based; COL counts bytes) of byte `offset` of `text`.
std::string lineColumnOf(const std::string& text, std::size_t offset);

}  // namespace needlebench::util
