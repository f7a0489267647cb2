// A stable 64-bit content hash (FNV-1a): the same bytes give the same value on every host and
// build, so it can name content in files that outlive the binary (physics fingerprints, the
// hashes of an executor's files in a run manifest). Not cryptographic: it detects change, it
// does not resist forgery.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace needlebench::util {

inline constexpr std::uint64_t kFnvOffset = 0xcbf29ce484222325ULL;

// FNV-1a of `data`, continuing from `hash` (kFnvOffset to start).
std::uint64_t fnv1a64(std::string_view data, std::uint64_t hash = kFnvOffset);

// 16 lower-case hex digits.
std::string hex64(std::uint64_t value);

// hex64(fnv1a64(data)).
std::string contentHash(std::string_view data);

// contentHash of a file's bytes; throws std::runtime_error naming the file when it cannot be read.
std::string fileHash(const std::string& path);

}  // namespace needlebench::util
