// `needlebench bench --tools N`: tool localization against the truth. At each calibration level
// of experiments/physical_snap.yaml, N start states of random problems (the needle placed in the
// holding jaws by the true, erroneous arms, the other arm parked), each arm's error drawn as a
// trial draws it (stream `calibration`). A fresh localizer (with the hand-eye error of the
// condition's tracker, if it has one) looks `looks` times; the last look counts. The residual is
// the corrected tool tip's distance from the true one as the camera sees them (the corrected tip
// in the believed camera frame against the true tip in the true camera frame: in the world, the
// hand-eye error comes on top, as it does for the needle). Only the holding arm is scored (the
// parked one is mostly out of view).
#include "benchmarks/tool_bench.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "benchmarks/bench_setup.hpp"
#include "motion/handoff.hpp"
#include "planning/planner.hpp"
#include "render/image_io.hpp"
#include "reports/stats.hpp"
#include "runner/tracker_audit.hpp"
#include "runner/tracker_factory.hpp"
#include "runner/trial.hpp"
#include "uncertainty/calibration.hpp"
#include "util/error.hpp"
#include "util/seed.hpp"
#include "util/timing.hpp"
#include "vision/tool_localization.hpp"

namespace needlebench::benchmarks {
namespace {

using geometry::Pose;
using geometry::Vec3;
using reports::quantile;

struct Level {
  const char* label;
  uncertainty::CalibrationSpec spec;
};

// experiments/physical_snap.yaml's levels (by the mean tool-tip error they cause): its 1 mm
// pattern scaled, as Experiment IV's calibration.scale does.
std::vector<Level> levels() {
  const auto level = [](const char* label, double scale) {
    description::CalibrationConfig c;
    c.sigma_base_rotation = 0.004;
    c.sigma_base_translation = 0.0004;
    c.sigma_joint_offset = {0.002, 0.002, 0.0004, 0.01, 0.01, 0.01};
    c.scale = scale;
    return Level{label, runner::calibrationSpecFor(c)};
  };
  return {level("exact", 0.0), level("0.5 mm", 0.5), level("1 mm", 1.0), level("2 mm", 2.0),
          level("3 mm", 3.0)};
}

struct Sample {
  double uncorrected = 0.0;  // m, believed tip vs true tip (world)
  double residual = 0.0;     // m, corrected vs true, camera frame
  double depth = 0.0;        // m, along the camera's axis
  double lateral = 0.0;
  double rotation = 0.0;  // rad, tool frame
  bool localized = false;
  double cpu_s = 0.0;
  double render_s = 0.0;
};

void dumpLook(const std::string& dir, int index, const vision::ToolLookDetail& d) {
  std::vector<cv::Mat> views;
  for (std::size_t v = 0; v < 2; ++v) {
    cv::Mat frame = d.frames[v].clone();
    cv::Mat edges;
    cv::morphologyEx(d.masks[v], edges, cv::MORPH_GRADIENT, cv::Mat());
    frame.setTo(cv::Scalar(255, 255, 0), edges);
    for (std::size_t arm = 0; arm < d.contours.size(); ++arm) {
      for (const cv::Point2f& p : d.contours[arm][v]) {
        cv::circle(frame, p, 1, arm == 0 ? cv::Scalar(0, 255, 0) : cv::Scalar(255, 0, 255), -1);
      }
    }
    views.push_back(frame);
  }
  cv::Mat sheet;
  cv::hconcat(views, sheet);
  char name[64];
  std::snprintf(name, sizeof(name), "tools_%03d.png", index);
  render::writePng((std::filesystem::path(dir) / name).string(), sheet);
}

}  // namespace

BenchFigures benchTools(const ToolBenchOptions& o, const execution::ExecutorRegistry& registry,
                        std::FILE* out) {
  BenchFigures figures{{"bench", "tools"}, {"poses", o.poses}, {"looks", o.looks}};
  figures["levels"] = BenchFigures::array();
  if (o.poses < 1) throw util::InputError("--tools must be >= 1");
  if (o.looks < 1) throw util::InputError("--tools-looks must be >= 1");
  description::TrackerConfig config = benchTrackerConfig(o.file, o.condition, registry, false);
  if (!o.condition) config.type = description::TrackerType::kGaussian;  // clean images
  config.tools = true;
  if (!o.dump_dir.empty()) makeDumpDirectory(o.dump_dir);
  const description::ResolvedCondition condition;
  const runner::ConditionScene setup(condition);
  const planning::PlannerConfig planner = condition.planner;
  sim::World world(setup.scene);
  const grasp::ClosureSettings closure = runner::closureSettingsFor(condition.grasp);
  const auto rig = std::make_shared<render::RenderRig>();
  const vision::ToolLocalizationSettings settings = runner::toolLocalizationSettingsFor(config);
  const Pose world_T_true_left = sim::endoscopeCameraPose(setup.scene->spec(), 0);
  std::fprintf(stderr, "needlebench bench: tool localization on %d held-needle poses a level...\n",
               o.poses);

  std::fprintf(
      out,
      "tool localization: %d random held-needle poses a calibration level (the holding arm "
      "scored), %d look(s) each, the last counted; %dx%d, image noise %.1f, blur %.1f px, "
      "hand-eye %.4f rad / %.4f m\n\n",
      o.poses, o.looks, settings.width, settings.height, settings.effects.noise_sigma,
      settings.effects.blur_sigma_px,
      runner::looksAtImages(config.type) ? config.hand_eye_rotation : 0.0,
      runner::looksAtImages(config.type) ? config.hand_eye_translation : 0.0);
  std::fprintf(out, "| %-11s | %4s | %-17s | %-17s | %-13s | %-13s | %-11s | %-9s |\n",
               "calibration", "n", "uncorrected mm", "corrected mm", "depth mm", "lateral mm",
               "rotation", "not found");
  std::fprintf(
      out, "|%s|%s|%s|%s|%s|%s|%s|%s|\n", std::string(13, '-').c_str(), std::string(6, '-').c_str(),
      std::string(19, '-').c_str(), std::string(19, '-').c_str(), std::string(15, '-').c_str(),
      std::string(15, '-').c_str(), std::string(13, '-').c_str(), std::string(11, '-').c_str());
  std::vector<Sample> all;
  int dumped = 0;
  const std::vector<Level> table = levels();
  for (std::size_t l = 0; l < table.size(); ++l) {
    std::vector<Sample> samples;
    for (int i = 0; i < o.poses; ++i) {
      const std::uint64_t seed = util::trialSeed(1, static_cast<int>(l), i);
      util::Rng problem_rng = util::makeStream(seed, "problem");
      util::Rng calibration_rng = util::makeStream(seed, "calibration");
      util::Rng tracker_rng = util::makeStream(seed, "tracker");
      util::Rng tools_rng = util::makeStream(seed, "tools");
      const auto problem = planning::generateProblem(*setup.validity, planner, problem_rng);
      if (!problem) continue;
      runner::drawTrueArms(world, table[l].spec, calibration_rng);
      const int arm = problem->start.arm;
      if (!motion::placeHeldNeedle(world, setup.arms, setup.grasps, closure, arm,
                                   setup.grasps[problem->start.grasp], problem->start.needle)) {
        continue;
      }
      const runner::TrackerKit kit =
          runner::makeTracker(config, setup.scene->spec(), world, tracker_rng, rig);
      const vision::SensorView view(world, kit.sensors);
      const auto localizer = runner::makeToolLocalizer(config, tools_rng);
      Sample s;
      for (int look = 0; look < o.looks; ++look) {
        const double cpu0 = util::threadCpuSeconds();
        localizer->localize(view);
        s.cpu_s = util::threadCpuSeconds() - cpu0;
      }
      s.render_s = localizer->lastDetail().render_s;
      const runner::ToolTipResidual residual = runner::toolTipResidual(
          *localizer, world, setup.arms, arm, world_T_true_left, kit.sensors.hand_eye_error);
      s.uncorrected = residual.uncorrected;
      s.residual = residual.error.norm();
      s.depth = std::abs(residual.error.z());
      s.lateral = residual.error.head<2>().norm();
      s.rotation = residual.rotation;
      s.localized = localizer->estimate(arm).localized;
      if (!o.dump_dir.empty() && dumped < o.dump) {
        dumpLook(o.dump_dir, dumped++, localizer->lastDetail());
      }
      samples.push_back(s);
      all.push_back(s);
    }
    std::vector<double> unc, res, dep, lat, rot;
    int missing = 0;
    for (const Sample& s : samples) {
      unc.push_back(s.uncorrected);
      if (!s.localized) {
        ++missing;
        continue;
      }
      res.push_back(s.residual);
      dep.push_back(s.depth);
      lat.push_back(s.lateral);
      rot.push_back(s.rotation);
    }
    std::fprintf(out,
                 "| %-11s | %4zu | %6.2f / %6.2f | %6.2f / %6.2f | %5.2f / %5.2f | %5.2f / %5.2f | "
                 "%.4f | %9d |\n",
                 table[l].label, samples.size(), 1e3 * quantile(unc, 0.5),
                 1e3 * quantile(unc, 0.95), 1e3 * quantile(res, 0.5), 1e3 * quantile(res, 0.95),
                 1e3 * quantile(dep, 0.5), 1e3 * quantile(dep, 0.95), 1e3 * quantile(lat, 0.5),
                 1e3 * quantile(lat, 0.95), quantile(rot, 0.5), missing);
    std::fflush(out);
    const auto medianAndP95 = [](const std::vector<double>& v, double scale) {
      return BenchFigures{{"median", scale * quantile(v, 0.5)}, {"p95", scale * quantile(v, 0.95)}};
    };
    figures["levels"].push_back({{"calibration", table[l].label},
                                 {"n", samples.size()},
                                 {"uncorrected_mm", medianAndP95(unc, 1e3)},
                                 {"corrected_mm", medianAndP95(res, 1e3)},
                                 {"depth_mm", medianAndP95(dep, 1e3)},
                                 {"lateral_mm", medianAndP95(lat, 1e3)},
                                 {"rotation_rad_median", quantile(rot, 0.5)},
                                 {"not_found", missing}});
  }
  std::vector<double> cpu, render_s;
  for (const Sample& s : all) {
    cpu.push_back(s.cpu_s);
    render_s.push_back(s.render_s);
  }
  std::fprintf(
      out,
      "  (median / p95 over the poses; corrected, depth, lateral and rotation of the localized "
      "ones; depth along the camera's axis)\n"
      "  per look (%zu): CPU on the looking thread median %.1f ms, p95 %.1f ms; render wall "
      "median %.1f ms\n",
      all.size(), 1e3 * quantile(cpu, 0.5), 1e3 * quantile(cpu, 0.95),
      1e3 * quantile(render_s, 0.5));
  figures["per_look_ms"] = {{"n", all.size()},
                            {"cpu_median", 1e3 * quantile(cpu, 0.5)},
                            {"cpu_p95", 1e3 * quantile(cpu, 0.95)},
                            {"render_wall_median", 1e3 * quantile(render_s, 0.5)}};
  return figures;
}

}  // namespace needlebench::benchmarks
