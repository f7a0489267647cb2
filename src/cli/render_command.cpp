// `needlebench render`: one off-screen frame of the scene from an endoscope camera.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "render/camera.hpp"
#include "render/image_io.hpp"
#include "render/offscreen_context.hpp"
#include "render/presentation.hpp"
#include "render/renderer.hpp"
#include "sim/scene.hpp"
#include "sim/world.hpp"
#include "util/error.hpp"

namespace needlebench::cli {
namespace {

struct RenderArgs {
  std::string camera = "endo_left";
  std::string out;
  int width = 640;
  int height = 480;
  std::string depth_out;
  std::string depth_format = "mm16";
  std::string model;
  std::vector<std::string> joints;
  std::string needle;
  std::string label;
  bool markers = false;
  std::string background = "checker";
};

bool parseDouble(const std::string& text, double& value) {
  if (text.empty()) return false;
  char* end = nullptr;
  value = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size() && std::isfinite(value);
}

geometry::Pose parseNeedle(const std::string& text) {
  std::istringstream in(text);
  std::vector<double> v;
  std::string token;
  while (in >> token) {
    double x = 0.0;
    if (!parseDouble(token, x)) {
      throw util::InputError("--needle '" + text + "': '" + token + "' is not a number");
    }
    v.push_back(x);
  }
  if (v.size() != 7) {
    throw util::InputError("--needle '" + text +
                           "': expected 7 numbers \"x y z qw qx qy qz\", got " +
                           std::to_string(v.size()));
  }
  const geometry::Quat q(v[3], v[4], v[5], v[6]);
  if (q.norm() < 1e-6) throw util::InputError("--needle '" + text + "': zero quaternion");
  return geometry::makePose(geometry::Vec3(v[0], v[1], v[2]), q.normalized());
}

std::string someJointNames(const mjModel* m) {
  constexpr int kShown = 6;
  std::string names;
  int shown = 0;
  int settable = 0;
  for (int j = 0; j < m->njnt; ++j) {
    if (m->jnt_type[j] != mjJNT_HINGE && m->jnt_type[j] != mjJNT_SLIDE) continue;
    ++settable;
    if (shown < kShown) {
      names += (shown > 0 ? ", " : "") + std::string(mj_id2name(m, mjOBJ_JOINT, j));
      ++shown;
    }
  }
  if (settable > shown) names += ", ... (" + std::to_string(settable) + " in all)";
  return names;
}

// Applies one NAME=VALUE override to a hinge or slide joint.
void applyJoint(const mjModel* m, mjData* d, const std::string& arg) {
  const std::string where = "--joint '" + arg + "'";
  const auto eq = arg.find('=');
  if (eq == std::string::npos || eq == 0) throw util::InputError(where + ": expected NAME=VALUE");
  const std::string name = arg.substr(0, eq);
  double value = 0.0;
  if (!parseDouble(arg.substr(eq + 1), value)) {
    throw util::InputError(where + ": '" + arg.substr(eq + 1) + "' is not a number");
  }
  const int j = mj_name2id(m, mjOBJ_JOINT, name.c_str());
  if (j < 0) {
    throw util::InputError(where + ": unknown joint '" + name + "' (joints: " + someJointNames(m) +
                           ")");
  }
  if (m->jnt_type[j] != mjJNT_HINGE && m->jnt_type[j] != mjJNT_SLIDE) {
    throw util::InputError(where + ": only hinge and slide joints can be set");
  }
  if (m->jnt_limited[j] && (value < m->jnt_range[2 * j] || value > m->jnt_range[2 * j + 1])) {
    std::ostringstream range;
    range << "[" << m->jnt_range[2 * j] << ", " << m->jnt_range[2 * j + 1] << "]";
    throw util::InputError(where + ": outside the joint range " + range.str());
  }
  d->qpos[m->jnt_qposadr[j]] = value;
}

void runRender(const RenderArgs& args) {
  render::DepthPngFormat depth_format = render::DepthPngFormat::kMillimetres16;
  if (args.depth_format == "visual") {
    depth_format = render::DepthPngFormat::kVisual8;
  } else if (args.depth_format != "mm16") {
    throw util::InputError("--depth-format '" + args.depth_format + "': expected mm16 or visual");
  }
  sim::SceneSpec spec;
  if (args.background == "tissue") {
    spec.background = sim::Background::kTissue;
  } else if (args.background != "checker") {
    throw util::InputError("--background '" + args.background + "': expected checker or tissue");
  }
  const std::shared_ptr<const sim::SceneModel> scene =
      args.model.empty() ? std::make_shared<const sim::SceneModel>(spec)
                         : sim::SceneModel::fromFile(args.model, spec);
  sim::World world(scene);
  const int camera = render::cameraId(world.model(), args.camera);  // fail before any GL work

  const geometry::Pose needle =
      args.needle.empty() ? render::defaultNeedlePose(spec) : parseNeedle(args.needle);
  const render::PresentationPose pose = render::presentationPose(world, needle);
  for (int arm = 0; arm < sim::kArms; ++arm) {
    if (!pose.from_ik[static_cast<std::size_t>(arm)]) {
      std::fprintf(stderr,
                   "needlebench render: note: PSM%d cannot reach the needle (IK failed); "
                   "using fallback joints\n",
                   arm + 1);
    }
  }
  render::applyPresentationPose(world, pose);
  for (const std::string& joint : args.joints) applyJoint(world.model(), world.data(), joint);
  world.forward();

  render::OffscreenContext gl;
  render::RenderOptions options;
  options.hide_markers = !args.markers;
  render::Renderer renderer(world.model(), args.width, args.height, options);
  render::Frame frame = renderer.render(world.model(), world.data(), camera);
  if (!args.label.empty()) render::drawText(frame.rgb, args.label, cv::Point(8, 20));
  render::writePng(args.out, frame.rgb);
  if (!args.depth_out.empty()) render::writeDepthPng(args.depth_out, frame.depth, depth_format);
  std::printf("wrote %s (%s, %dx%d)%s%s\n", args.out.c_str(), args.camera.c_str(), args.width,
              args.height, args.depth_out.empty() ? "" : ", depth ", args.depth_out.c_str());
}

}  // namespace

void addRenderCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("render", "Render one off-screen frame of the scene (OSMesa)");
  auto args = std::make_shared<RenderArgs>();
  cmd->add_option("--camera", args->camera, "Camera name (endo_left, endo_right)")
      ->capture_default_str();
  cmd->add_option("--out", args->out, "Output image (PNG)")->required();
  cmd->add_option("--width", args->width, "Image width in pixels")->capture_default_str();
  cmd->add_option("--height", args->height, "Image height in pixels")->capture_default_str();
  cmd->add_option("--depth-out", args->depth_out, "Also write the depth image (PNG)");
  cmd->add_option("--depth-format", args->depth_format,
                  "mm16: 16-bit millimetres, 0 = no surface; visual: 8-bit, near = bright")
      ->capture_default_str();
  cmd->add_option("--model", args->model, "MJCF scene file instead of the generated default");
  cmd->add_option("--joint", args->joints,
                  "NAME=VALUE: set a hinge/slide joint (rad or m) after the default pose; "
                  "repeatable");
  cmd->add_option(
      "--needle", args->needle,
      "Needle pose \"x y z qw qx qy qz\" (world, m); the arms follow it where IK allows");
  cmd->add_option("--label", args->label, "Text drawn in the top-left corner");
  cmd->add_option("--background", args->background,
                  "checker or tissue (as scene.background in an experiment file)")
      ->capture_default_str();
  cmd->add_flag("--markers", args->markers,
                "Show the debug markers (geom/site group 2: RCMs, tool-tip and needle sites)");
  cmd->callback([args] { runRender(*args); });
}

}  // namespace needlebench::cli
