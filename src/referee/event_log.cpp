#include "referee/event_log.hpp"

namespace needlebench::referee {

void EventLog::add(const sim::World& world, std::string text, bool truth) {
  add(world.time(), std::move(text), truth);
}

void EventLog::add(double time, std::string text, bool truth) {
  events_.push_back({time, std::move(text), truth});
}

}  // namespace needlebench::referee
