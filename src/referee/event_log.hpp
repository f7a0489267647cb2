// The trial's event log: what the executor reports (ExecutionContext::log) and what the referee
// writes. The referee's lines that carry the simulation's truth (the injected perturbation's
// values, the needle's measured motion at closures and releases) are marked `truth`: a record
// keeps them, and only a privileged reader is shown them.
#pragma once

#include <string>
#include <vector>

#include "sim/world.hpp"

namespace needlebench::referee {

struct Event {
  double time = 0;  // s of simulated time
  std::string text;
  bool truth = false;  // written by the referee from the simulation's truth
};

class EventLog {
 public:
  void add(const sim::World& world, std::string text, bool truth = false);
  void add(double time, std::string text, bool truth = false);  // stamped with `time` (s)
  const std::vector<Event>& events() const { return events_; }

 private:
  std::vector<Event> events_;
};

}  // namespace needlebench::referee
