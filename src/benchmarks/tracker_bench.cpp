// `needlebench bench --tracker N`: the stereo or the fused tracker against the truth. Each pose is
// the start state of a random problem (planning::generateProblem on the default condition's
// scene, seen with the chosen condition's background):
// the needle placed in the holding jaws, the other arm parked, nothing stepped. It is observed
// twice: so, and with both arms drawn back out of the view (the same needle unoccluded). The
// tracker is seeded as an executor would seed it after a perturbed handoff: from the holding
// jaw and the planned grasp, i.e. the truth turned about the grasp point by the perturbation
// (paper VI-A) of `prior_error` rad. The fused tracker is also told the holding jaw's believed
// tip (joint readings through the nominal kinematics) and looks kFusedLooks times at each held
// pose, the last look counted: the grasp offset it carries from the first looks on is what
// lets it keep a mostly hidden needle. Cost is per observation (the last look), render and fit.
#include "benchmarks/tracker_bench.hpp"

#include <stdlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "benchmarks/bench_setup.hpp"
#include "description/config.hpp"
#include "geometry/needle_arc.hpp"
#include "motion/handoff.hpp"
#include "planning/planner.hpp"
#include "render/image_io.hpp"
#include "render/needle_overlay.hpp"
#include "render/offscreen_context.hpp"
#include "render/render_rig.hpp"
#include "render/renderer.hpp"
#include "reports/stats.hpp"
#include "runner/tracker_factory.hpp"
#include "runner/trial.hpp"
#include "uncertainty/perturbation.hpp"
#include "util/error.hpp"
#include "util/seed.hpp"
#include "util/timing.hpp"
#include "vision/fused_tracker.hpp"
#include "vision/needle_fit.hpp"
#include "vision/needle_segmentation.hpp"
#include "vision/stereo_tracker.hpp"

namespace needlebench::benchmarks {
namespace {

constexpr int kFusedLooks = 3;  // looks of the fused tracker at each held pose

using geometry::Pose;
using geometry::Vec3;
using reports::quantile;

struct Sample {
  double depth = 0.0;    // m, |error along endo_left's viewing axis|
  double lateral = 0.0;  // m, error across it
  double rotation = 0.0;
  bool lost = false;
  double visible = 0.0;  // of the arc, in the view that sees less (see visibleFraction)
  double wall_s = 0.0;
  double cpu_s = 0.0;
  double render_s = 0.0;
  double vision_s = 0.0;
  double vision_cpu_s = 0.0;
  double render_cpu_s = 0.0;
};

// Fraction of the arc (points of the true pose) that the cameras see: inside the image, not
// behind anything (the truth renderer's depth) and clear of the tracker's instrument mask; the
// smaller of the two views.
double visibleFraction(render::Renderer& truth_renderer, sim::World& world,
                       const vision::StereoObservationDetail& d, const geometry::NeedleShape& shape,
                       const Pose& truth) {
  const vision::NeedleModelPoints model = vision::sampleNeedle(shape, 48, 0);
  double worst = 1.0;
  for (std::size_t v = 0; v < 2; ++v) {
    const int camera = world.index().camera[v];
    const render::Frame frame = truth_renderer.render(world.model(), world.data(), camera);
    const render::PinholeCamera cam = render::PinholeCamera::fromMujoco(
        world.model(), world.data(), camera, frame.width, frame.height);
    int visible = 0;
    for (const Vec3& p : model.wire) {
      const Vec3 x = truth * p;
      const auto uv = cam.project(x);
      if (!uv || !cam.inImage(*uv)) continue;
      const int col = static_cast<int>(uv->x()), row = static_cast<int>(uv->y());
      // The wire's near surface is a wire radius in front of its axis.
      if (frame.depth.at<float>(row, col) < cam.depth(x) - shape.wire_radius - 0.0005) continue;
      const cv::Mat& ex = d.excluded[v];
      if (!ex.empty() && ex.at<unsigned char>(row, col) != 0) continue;
      ++visible;
    }
    worst = std::min(worst, static_cast<double>(visible) / static_cast<double>(model.wire.size()));
  }
  return worst;
}

// Bounding box of the needle's projection, grown by `margin` px and clipped to the image.
cv::Rect needleBox(const render::PinholeCamera& camera, const geometry::NeedleShape& shape,
                   const Pose& needle, int margin) {
  std::vector<cv::Point> points;
  for (const Vec3& p : vision::sampleNeedle(shape, 24, 0).wire) {
    const auto uv = camera.project(needle * p);
    if (uv) points.emplace_back(static_cast<int>(uv->x()), static_cast<int>(uv->y()));
  }
  cv::Rect box =
      points.empty() ? cv::Rect(0, 0, camera.width, camera.height) : cv::boundingRect(points);
  box -= cv::Point(margin, margin);
  box += cv::Size(2 * margin, 2 * margin);
  box &= cv::Rect(0, 0, camera.width, camera.height);
  return box.area() > 0 ? box : cv::Rect(0, 0, camera.width, camera.height);
}

// Per view: the frame with the prior (orange), the truth (green) and the estimate (magenta),
// and the masks (wire white, tip blue, instruments grey); each cropped around the needle and
// enlarged 3x, side by side.
void dumpObservation(const std::string& dir, int index, const vision::StereoObservationDetail& d,
                     const geometry::NeedleShape& shape, const Pose& truth, const Pose& estimate,
                     const Pose& prior) {
  constexpr int kZoom = 3;
  std::vector<cv::Mat> tiles;
  for (std::size_t v = 0; v < 2; ++v) {
    const render::PinholeCamera& cam = d.believed_cameras[v];
    const cv::Rect box = needleBox(cam, shape, truth, 25);
    cv::Mat frame, masks(d.masks[v].wire.size(), CV_8UC3, cv::Scalar(0, 0, 0));
    cv::resize(d.frames[v].rgb(box), frame, cv::Size(), kZoom, kZoom, cv::INTER_NEAREST);
    if (!d.excluded[v].empty()) masks.setTo(cv::Scalar(70, 70, 70), d.excluded[v]);
    masks.setTo(cv::Scalar(255, 255, 255), d.masks[v].wire);
    masks.setTo(cv::Scalar(60, 90, 255), d.masks[v].tip);
    cv::resize(masks(box), masks, cv::Size(), kZoom, kZoom, cv::INTER_NEAREST);
    // The crop as a camera of its own: shift the principal point by scaling the whole image.
    render::PinholeCamera zoomed = cam;
    zoomed.width = kZoom * cam.width;
    zoomed.height = kZoom * cam.height;
    for (cv::Mat* tile : {&frame, &masks}) {
      cv::Mat full(zoomed.height, zoomed.width, CV_8UC3, cv::Scalar(0, 0, 0));
      const cv::Rect at(kZoom * box.x, kZoom * box.y, tile->cols, tile->rows);
      tile->copyTo(full(at));
      render::drawNeedleContour(full, zoomed, shape, prior, cv::Scalar(255, 160, 0), 1);
      render::drawNeedleContour(full, zoomed, shape, truth, cv::Scalar(0, 255, 0), 1);
      render::drawNeedleContour(full, zoomed, shape, estimate, cv::Scalar(255, 0, 255), 1);
      tiles.push_back(full(at).clone());
    }
  }
  int height = 0;
  for (const cv::Mat& t : tiles) height = std::max(height, t.rows);
  for (cv::Mat& t : tiles) {
    cv::copyMakeBorder(t, t, 0, height - t.rows, 0, 4, cv::BORDER_CONSTANT, cv::Scalar(0, 0, 0));
  }
  cv::Mat sheet;
  cv::hconcat(tiles, sheet);
  char name[64];
  std::snprintf(name, sizeof(name), "pose_%03d.png", index);
  render::writePng((std::filesystem::path(dir) / name).string(), sheet);
}

}  // namespace

BenchFigures benchTracker(const TrackerBenchOptions& o, const execution::ExecutorRegistry& registry,
                          std::FILE* out) {
  BenchFigures figures;
  if (o.poses < 1) throw util::InputError("--tracker must be >= 1");
  if (!(o.prior_error >= 0.0) || !std::isfinite(o.prior_error)) {
    throw util::InputError("--tracker-prior-error must be >= 0");
  }
  const description::ResolvedCondition chosen =
      benchCondition(o.file, o.condition, o.settings, registry, true);
  const description::TrackerConfig& tracker_config = chosen.tracker;
  if (!o.dump_dir.empty()) makeDumpDirectory(o.dump_dir);
  // The default condition's scene, needle and planner, seen as the chosen condition's scene.
  description::ResolvedCondition condition;
  condition.scene = chosen.scene;
  const runner::ConditionScene setup(condition);
  const planning::PlannerConfig planner = condition.planner;
  const geometry::NeedleShape& shape = setup.scene->spec().needle.shape;
  sim::World world(setup.scene);
  const grasp::ClosureSettings closure = runner::closureSettingsFor(condition.grasp);

  // The truth's own view (depth), for how much of the needle each observation could see. Its
  // context is made first; the tracker makes its own current whenever it renders.
  render::OffscreenContext truth_gl;
  render::RenderOptions truth_options;
  truth_options.multisamples = 0;
  truth_options.shadows = false;
  render::Renderer truth_renderer(world.model(), tracker_config.width, tracker_config.height,
                                  truth_options);

  // One rig (GL context, renderer) for all; a tracker per pose, seeded as a trial's, so that
  // each pose gets its own calibration error.
  const auto rig = std::make_shared<render::RenderRig>();
  const bool fused = tracker_config.type == description::TrackerType::kFused;
  const char* type_name = description::trackerTypeName(tracker_config.type);
  std::fprintf(stderr, "needlebench bench: %s tracker on %d random held-needle poses...\n",
               type_name, o.poses);
  const uncertainty::PerturbationSpec prior_spec{
      true, o.prior_error, 0.01, 0.5, 0.25, 0.25, uncertainty::PerturbationHold::kContact};

  // Each pose twice: as held (the holding jaws and instruments in view) and with both arms
  // retracted out of the view (the unoccluded needle at the same pose).
  std::vector<Sample> held, clear;
  int placed = 0;
  double first_s = 0.0;
  const auto observe = [&](const Pose& truth, const vision::TrackingHint& hint,
                           std::vector<Sample>& samples, const Pose& prior, std::uint64_t seed) {
    util::Rng tracker_rng = util::makeStream(seed, "tracker");
    runner::TrackerKit kit =
        runner::makeTracker(tracker_config, setup.scene->spec(), world, tracker_rng, rig);
    const std::unique_ptr<vision::NeedleTracker> tracker = std::move(kit.tracker);
    const vision::SensorView view(world, kit.sensors);
    // The fused tracker's first looks at a held needle, uncounted.
    for (int look = 1; fused && hint.holding_tip && look < kFusedLooks; ++look) {
      tracker->track(view, hint);
    }
    const double cpu0 = util::processCpuSeconds();
    const auto t0 = util::WallClock::now();
    const vision::NeedleObservation obs = tracker->track(view, hint);
    const double wall = util::secondsSince(t0);
    const double cpu = util::processCpuSeconds() - cpu0;
    if (first_s == 0.0) {
      // The first observation makes the GL context and uploads the scene: not a steady cost.
      first_s = wall;
      return;
    }
    const vision::StereoObservationDetail& d =
        fused ? dynamic_cast<const vision::FusedTracker&>(*tracker).stereo().lastDetail()
              : dynamic_cast<const vision::StereoTracker&>(*tracker).lastDetail();
    Sample s;
    const Vec3 axis = -d.believed_cameras[0].world_T_camera.linear().col(2);
    const Vec3 error = obs.needle.translation() - truth.translation();
    s.depth = std::abs(error.dot(axis));
    s.lateral = (error - error.dot(axis) * axis).norm();
    s.rotation = geometry::poseError(obs.needle, truth).rotation;
    s.lost = obs.lost;
    truth_gl.makeCurrent();
    s.visible = visibleFraction(truth_renderer, world, d, shape, truth);
    s.wall_s = wall;
    s.cpu_s = cpu;
    s.render_s = d.render_s;
    s.vision_s = d.vision_s;
    s.vision_cpu_s = d.vision_cpu_s;
    s.render_cpu_s = d.render_cpu_s;
    samples.push_back(s);
    const int index = static_cast<int>(held.size() + clear.size()) - 1;
    if (!o.dump_dir.empty() && index < o.dump) {
      dumpObservation(o.dump_dir, index, d, shape, truth, obs.needle, prior);
    }
  };
  for (int i = 0; i < o.poses; ++i) {
    const std::uint64_t seed = util::trialSeed(1, 0, i);
    util::Rng problem_rng = util::makeStream(seed, "problem");
    util::Rng prior_rng = util::makeStream(seed, "perturbation");
    const auto problem = planning::generateProblem(*setup.validity, planner, problem_rng);
    if (!problem) continue;
    const grasp::Grasp& g = setup.grasps[problem->start.grasp];
    if (!motion::placeHeldNeedle(world, setup.arms, setup.grasps, closure, problem->start.arm, g,
                                 problem->start.needle)) {
      continue;
    }
    ++placed;
    const Pose truth = world.needlePose();
    const Pose grasp_frame = truth * geometry::arcFrame(shape, g.arc_angle);
    const Pose prior = uncertainty::applyPerturbation(
        truth, uncertainty::drawPerturbation(prior_spec, grasp_frame, prior_rng));
    vision::TrackingHint hint;
    hint.prior = prior;
    hint.holding_arm = problem->start.arm;
    if (fused) {
      hint.holding_tip = setup.arms.base[static_cast<std::size_t>(hint.holding_arm)] *
                         setup.arms.kinematics.forward(world.armJoints(hint.holding_arm));
    }
    observe(truth, hint, held, prior, seed);
    // Insertion 0 (qpos0) draws both tools back to their RCMs, above the view.
    for (int arm = 0; arm < sim::kArms; ++arm) {
      world.setArmJoints(arm, robot::JointVector::Zero());
    }
    world.forward();
    hint.holding_arm = -1;
    hint.holding_tip.reset();
    observe(truth, hint, clear, prior, seed);
  }
  if (held.empty() || clear.empty()) throw std::runtime_error("bench: no pose could be placed");

  const char* threads = std::getenv("LP_NUM_THREADS");
  double load[1] = {0.0};
  const bool have_load = getloadavg(load, 1) == 1;
  std::fprintf(
      out,
      "%s tracker: %d random held-needle poses (of %d drawn), each observed held and with "
      "the arms retracted; %dx%d; prior: the truth turned %.2f rad about the grasp point\n",
      type_name, placed, o.poses, tracker_config.width, tracker_config.height, o.prior_error);
  std::fprintf(
      out,
      "  image noise %.1f, blur %.1f px, hand-eye %.4f rad / %.4f m, particles %d; background "
      "%s\n",
      tracker_config.image_noise, tracker_config.blur, tracker_config.hand_eye_rotation,
      tracker_config.hand_eye_translation, tracker_config.particles,
      condition.scene.background == sim::Background::kTissue ? "tissue" : "checker");
  if (fused) {
    std::fprintf(
        out,
        "  fused: %d looks at each held pose, the last counted; the retracted one is a free "
        "needle (tracked as by the stereo tracker)\n",
        kFusedLooks);
  }
  std::fprintf(out,
               "  %u hardware threads, LP_NUM_THREADS=%s, load average %s; the first "
               "observation (%.0f ms, GL setup) is not counted\n\n",
               std::thread::hardware_concurrency(), threads != nullptr ? threads : "(unset)",
               have_load ? std::to_string(load[0]).substr(0, 4).c_str() : "unknown", 1e3 * first_s);
  std::fprintf(out, "| %-34s | %5s | %-24s | %-24s | %-27s | %-6s |\n", "error, median / p90 / p95",
               "n", "depth mm", "lateral mm", "rotation rad", "lost");
  std::fprintf(out, "|%s|%s|%s|%s|%s|%s|\n", std::string(36, '-').c_str(),
               std::string(7, '-').c_str(), std::string(26, '-').c_str(),
               std::string(26, '-').c_str(), std::string(29, '-').c_str(),
               std::string(8, '-').c_str());
  figures["bench"] = "tracker";
  figures["tracker"] = type_name;
  figures["poses"] = placed;
  figures["load_average"] = have_load ? load[0] : -1.0;
  figures["errors"] = BenchFigures::array();
  // Errors of the tracked observations (of the lost ones when `of_lost`).
  const auto line = [&figures, out](const char* name, const std::vector<Sample>& all,
                                    double min_visible, double max_visible, bool of_lost = false) {
    std::vector<double> depth, lateral, rotation;
    int n = 0, lost = 0;
    for (const Sample& s : all) {
      if (s.visible < min_visible || s.visible >= max_visible) continue;
      ++n;
      lost += s.lost;
      if (s.lost != of_lost) continue;
      depth.push_back(s.depth);
      lateral.push_back(s.lateral);
      rotation.push_back(s.rotation);
    }
    std::fprintf(out,
                 "| %-34s | %5d | %6.2f / %6.2f / %6.2f | %6.2f / %6.2f / %6.2f | %7.4f / %7.4f / "
                 "%7.4f | %5.1f%% |\n",
                 name, of_lost ? static_cast<int>(depth.size()) : n, 1e3 * quantile(depth, 0.5),
                 1e3 * quantile(depth, 0.9), 1e3 * quantile(depth, 0.95),
                 1e3 * quantile(lateral, 0.5), 1e3 * quantile(lateral, 0.9),
                 1e3 * quantile(lateral, 0.95), quantile(rotation, 0.5), quantile(rotation, 0.9),
                 quantile(rotation, 0.95), 100.0 * lost / std::max(1, n));
    figures["errors"].push_back({{"views", name},
                                 {"n", of_lost ? static_cast<int>(depth.size()) : n},
                                 {"depth_mm",
                                  {{"median", 1e3 * quantile(depth, 0.5)},
                                   {"p90", 1e3 * quantile(depth, 0.9)},
                                   {"p95", 1e3 * quantile(depth, 0.95)}}},
                                 {"lateral_mm",
                                  {{"median", 1e3 * quantile(lateral, 0.5)},
                                   {"p90", 1e3 * quantile(lateral, 0.9)},
                                   {"p95", 1e3 * quantile(lateral, 0.95)}}},
                                 {"rotation_rad",
                                  {{"median", quantile(rotation, 0.5)},
                                   {"p90", quantile(rotation, 0.9)},
                                   {"p95", quantile(rotation, 0.95)}}},
                                 {"lost_share", static_cast<double>(lost) / std::max(1, n)}});
  };
  line("arms retracted (unoccluded)", clear, 0.0, 2.0);
  line("held, all", held, 0.0, 2.0);
  line("held, >= 75 % of the arc visible", held, 0.75, 2.0);
  line("held, 50-75 % visible", held, 0.5, 0.75);
  line("held, < 50 % visible", held, 0.0, 0.5);
  line("held, the lost ones' estimates", held, 0.0, 2.0, true);
  std::fprintf(out,
               "  (errors of the tracked observations, last row of the lost ones; 'lost' of all;\n"
               "  visible: of the arc in the view that sees less, not behind anything nor in the\n"
               "  instrument mask)\n");
  int flipped = 0;
  for (const auto* set : {&held, &clear}) {
    for (const Sample& s : *set) flipped += !s.lost && s.rotation > 1.5;
  }
  std::fprintf(out, "  tracked but turned end for end (rotation error > 1.5 rad): %d\n", flipped);
  std::vector<Sample> all = held;
  all.insert(all.end(), clear.begin(), clear.end());
  const auto column = [&](auto field) {
    std::vector<double> v;
    for (const Sample& s : all) v.push_back(field(s));
    return v;
  };
  const auto wall = column([](const Sample& s) { return s.wall_s; });
  const auto cpu = column([](const Sample& s) { return s.cpu_s; });
  const auto render_s = column([](const Sample& s) { return s.render_s; });
  const auto vision_s = column([](const Sample& s) { return s.vision_s; });
  const auto vision_cpu_s = column([](const Sample& s) { return s.vision_cpu_s; });
  std::fprintf(
      out,
      "  per observation (%zu): wall median %.1f ms, p95 %.1f ms; CPU (all threads) median "
      "%.1f ms, p95 %.1f ms\n",
      all.size(), 1e3 * quantile(wall, 0.5), 1e3 * quantile(wall, 0.95), 1e3 * quantile(cpu, 0.5),
      1e3 * quantile(cpu, 0.95));
  std::fprintf(
      out,
      "    render + image effects: wall median %.1f ms; vision + fit: wall median %.1f ms, CPU "
      "median %.1f ms, p95 %.1f ms\n",
      1e3 * quantile(render_s, 0.5), 1e3 * quantile(vision_s, 0.5),
      1e3 * quantile(vision_cpu_s, 0.5), 1e3 * quantile(vision_cpu_s, 0.95));
  // The held observations alone: the fused tracker's look (the filter's), the cost a trial pays
  // at each observation of a held needle.
  const auto held_column = [&](auto field) {
    std::vector<double> v;
    for (const Sample& s : held) v.push_back(1e3 * field(s));
    return v;
  };
  const auto held_cpu = held_column([](const Sample& s) { return s.cpu_s; });
  const auto held_render = held_column([](const Sample& s) { return s.render_cpu_s; });
  const auto held_vision = held_column([](const Sample& s) { return s.vision_cpu_s; });
  std::fprintf(out,
               "  held, per %s (%zu): CPU median %.1f ms, p90 %.1f ms; of it render + image "
               "effects (all threads) median %.1f ms, vision + fit median %.1f ms\n",
               fused ? "look" : "observation", held.size(), quantile(held_cpu, 0.5),
               quantile(held_cpu, 0.9), quantile(held_render, 0.5), quantile(held_vision, 0.5));
  figures["held_look_ms"] = {{"n", held.size()},
                             {"cpu_median", quantile(held_cpu, 0.5)},
                             {"cpu_p90", quantile(held_cpu, 0.9)},
                             {"render_cpu_median", quantile(held_render, 0.5)},
                             {"vision_cpu_median", quantile(held_vision, 0.5)}};
  if (!o.dump_dir.empty()) {
    std::fprintf(out, "  the first %d observations' frames and masks in %s\n", o.dump,
                 o.dump_dir.c_str());
  }
  figures["flipped"] = flipped;
  figures["per_observation_ms"] = {{"n", all.size()},
                                   {"wall_median", 1e3 * quantile(wall, 0.5)},
                                   {"wall_p95", 1e3 * quantile(wall, 0.95)},
                                   {"cpu_median", 1e3 * quantile(cpu, 0.5)},
                                   {"cpu_p95", 1e3 * quantile(cpu, 0.95)},
                                   {"render_wall_median", 1e3 * quantile(render_s, 0.5)},
                                   {"vision_wall_median", 1e3 * quantile(vision_s, 0.5)},
                                   {"vision_cpu_median", 1e3 * quantile(vision_cpu_s, 0.5)},
                                   {"vision_cpu_p95", 1e3 * quantile(vision_cpu_s, 0.95)}};
  return figures;
}

}  // namespace needlebench::benchmarks
