#include <cstdio>
#include <sstream>
#include <string>

#include "reports/report.hpp"

namespace needlebench::reports {

namespace {

std::string csvField(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string out = "\"";
  for (char ch : text) {
    if (ch == '"') out += '"';
    out += ch;
  }
  return out + "\"";
}

std::string number(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.10g", value);
  return buffer;
}

}  // namespace

std::string csvSummary(const ExperimentSummary& s) {
  // rate, wilson_low, wilson_high as fractions; change_pp in %-points; empty cell = unknown.
  std::ostringstream out;
  out << "experiment,condition,label,trials,n,successes";
  for (char code : description::kFailureCodes) out << ',' << code;
  out << ",rate,wilson_low,wilson_high,change_pp,control_label,control_source,control_rate,"
         "paper_trials,paper_successes";
  for (char code : description::kFailureCodes) out << ",paper_" << code;
  out << ",paper_rate,paper_change_pp,mean_handoffs,mean_perturbations,mean_corrections,"
         "mean_final_position_error,mean_final_rotation_error,mean_wall_time,perturbation_hold,"
         "injected,median_applied,share_below_half,share_stopped,share_below_half_free,"
         "share_normal,share_radial,share_tangent,physics_fingerprint,privileged,"
         "mean_reobservations,mean_reobservation_time\n";
  for (const ConditionSummary& c : s.conditions) {
    out << csvField(s.name) << ',' << c.index << ',' << csvField(c.label) << ',' << c.trials << ','
        << c.n << ',' << c.successes;
    for (int f : c.failures) out << ',' << f;
    out << ',' << number(c.rate) << ',' << number(c.wilson.low) << ',' << number(c.wilson.high)
        << ',' << (c.change_pp ? number(*c.change_pp) : "") << ','
        << (s.control ? csvField(s.control->label) : "") << ','
        << (s.control ? s.control->source : "") << ',' << (s.control ? number(s.control->rate) : "")
        << ',';
    if (c.paper) {
      out << c.paper->trials << ',' << c.paper->successes;
      for (int f : c.paper->failures) out << ',' << f;
      out << ',' << number(static_cast<double>(c.paper->successes) / c.paper->trials);
    } else {
      out << ',';
      for (std::size_t i = 0; i < description::kFailureCodes.size(); ++i) out << ',';
      out << ',';
    }
    out << ',' << (c.paper_change_pp ? number(*c.paper_change_pp) : "") << ','
        << number(c.means.handoffs) << ',' << number(c.means.perturbations) << ','
        << number(c.means.corrections) << ',' << number(c.means.final_position_error) << ','
        << number(c.means.final_rotation_error) << ',' << number(c.means.wall_time) << ','
        << uncertainty::toString(c.config.perturbation.hold) << ',' << c.perturbation.n << ','
        << number(c.perturbation.median_applied) << ',' << number(c.perturbation.below_half) << ','
        << number(c.perturbation.stopped) << ',' << number(c.perturbation.below_half_free) << ','
        << number(c.perturbation.normal) << ',' << number(c.perturbation.radial) << ','
        << number(c.perturbation.tangent) << ',' << c.physics_fingerprint << ','
        << (c.config.executor.privileged ? "true" : "false") << ',';
    // Empty cells: the condition does not re-observe.
    if (c.tracking.reobserving && c.n > 0) {
      out << number(c.tracking.reobservations / static_cast<double>(c.n)) << ','
          << number(c.tracking.reobservation_time / c.n);
    } else {
      out << ',';
    }
    out << '\n';
  }
  return out.str();
}

}  // namespace needlebench::reports
