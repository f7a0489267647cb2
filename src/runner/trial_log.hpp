// trials.jsonl, the runner's record of a run: one JSON line per finished trial (the format is
// batch.hpp's), written append-only under a lock and read back for --resume and merge.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "description/config.hpp"
#include "runner/outcome.hpp"

namespace needlebench::runner {

// The finished trials recorded in `file` for `config` (sorted; trials beyond config.trials are
// skipped). Throws util::InputError when a record belongs to another experiment, condition label
// or seed, a trial is recorded twice (FILE:LINE names the second), or a line before the last is
// corrupt. A torn last line is ignored; with `repair` the file is truncated to its last complete
// line.
std::vector<TrialRecord> readTrials(const std::filesystem::path& file,
                                    const description::ExperimentConfig& config,
                                    bool repair = false);

// One line of trials.jsonl (without the newline), and back. parseTrialRecord throws
// std::runtime_error on a malformed line; `experiment` and `label` receive those fields.
std::string trialRecordJson(const TrialRecord& record, const std::string& experiment,
                            const std::string& label);
TrialRecord parseTrialRecord(const std::string& line, std::string* experiment = nullptr,
                             std::string* label = nullptr);

// The log's order: by condition, then trial.
bool byConditionTrial(const TrialRecord& a, const TrialRecord& b);

// The append-only trial log: one O_APPEND descriptor under an exclusive advisory lock, so that a
// second needlebench process cannot interleave lines into the same file. Throws util::InputError
// when the file cannot be opened or another process holds the lock.
class TrialLog {
 public:
  explicit TrialLog(const std::filesystem::path& path);
  ~TrialLog();
  TrialLog(const TrialLog&) = delete;
  TrialLog& operator=(const TrialLog&) = delete;

  // Appends `line` and a newline, on disk (fdatasync) before it returns; std::runtime_error on a
  // failed write.
  void append(const std::string& line);

 private:
  std::filesystem::path path_;
  int fd_ = -1;
};

}  // namespace needlebench::runner
