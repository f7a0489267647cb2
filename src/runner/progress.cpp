#include "runner/progress.hpp"

#include <cstdio>
#include <limits>
#include <utility>

#include "util/duration.hpp"

namespace needlebench::runner {

namespace {

double seconds(ProgressLine::Clock::duration d) { return std::chrono::duration<double>(d).count(); }

std::string formatEta(double s) { return s < 0 ? "?" : util::formatDuration(s); }

}  // namespace

ProgressLine::ProgressLine(std::string name, int total, int done_before, Clock::time_point start)
    : name_(std::move(name)),
      total_(total),
      done_before_(done_before),
      start_(start),
      last_draw_(start) {}

void ProgressLine::draw(int ran, bool force) {
  const Clock::time_point now = Clock::now();
  if (!force && seconds(now - last_draw_) < 0.2) return;
  last_draw_ = now;
  const double elapsed = seconds(now - start_);
  const double rate = elapsed > 0 ? ran / elapsed : 0.0;
  const int finished = done_before_ + ran;
  const double eta =
      rate > 0 ? (total_ - finished) / rate : std::numeric_limits<double>::infinity();
  std::fprintf(stderr, "\r[%s] %d/%d trials  %.1f trials/s  ETA %s\033[K", name_.c_str(), finished,
               total_, rate, formatEta(eta).c_str());
  std::fflush(stderr);
}

void ProgressLine::finish(int ran) {
  draw(ran, true);
  std::fprintf(stderr, "\n");
}

}  // namespace needlebench::runner
