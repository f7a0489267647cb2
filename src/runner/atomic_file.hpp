// Durable writes of the run's files (trials.jsonl, manifests, summaries): a file is replaced
// whole or not at all, and what was written is on disk before the run goes on.
#pragma once

#include <filesystem>
#include <string>

namespace needlebench::runner {

// Writes `content` to a temporary file next to `path`, fsyncs it, renames it over `path` and
// fsyncs the directory: after a crash `path` holds the old content or the new. On any failure
// (a full disk) the temporary file is removed and std::runtime_error names it.
void writeFileAtomic(const std::filesystem::path& path, const std::string& content);
// Writes all of `data` to the descriptor `fd`, through short writes and EINTR; false (errno set)
// on an error.
bool writeAll(int fd, const std::string& data);
// fsync of a directory (its entries: a rename, a new file), best effort.
void syncDirectory(const std::filesystem::path& dir);

}  // namespace needlebench::runner
