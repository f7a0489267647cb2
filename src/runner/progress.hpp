// The progress line of a batch on stderr, "[NAME] F/T trials  R trials/s  ETA D", redrawn in
// place at most every 0.2 s (runBatch draws it when stderr is a terminal and not --quiet).
#pragma once

#include <chrono>
#include <string>

namespace needlebench::runner {

class ProgressLine {
 public:
  using Clock = std::chrono::steady_clock;
  // `total` trials selected, `done_before` of them found finished; the rate counts from `start`.
  ProgressLine(std::string name, int total, int done_before, Clock::time_point start);
  // `ran` trials run by this call so far; without `force`, nothing within 0.2 s of the last draw.
  void draw(int ran, bool force);
  // The last draw, then the newline.
  void finish(int ran);

 private:
  std::string name_;
  int total_;
  int done_before_;
  Clock::time_point start_;
  Clock::time_point last_draw_;
};

}  // namespace needlebench::runner
