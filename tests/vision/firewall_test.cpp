// The vision module's truth firewall. At compile time: every tracker's and tool localization's
// entry point takes a vision::SensorView, not the World; the view has no accessible member that
// returns the World, its mjModel or mjData, the render rig (whose scratch data copies the true
// state) or the hand-eye error, and converts to none of them. At run time: the scene the view
// hands out is the nominal one, not the world's (whose arm bases carry the calibration error).
// And, in the sources: no file of src/vision calls the World's truth accessors but the Gaussian
// tracker (the runner's simulated sensor, given the truth at construction) and the view itself
// (readings and time), and only the view hands the physics state to the renderer.
#include <gtest/gtest.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "../execution/scene_bench.hpp"
#include "render/render_rig.hpp"
#include "sim/world.hpp"
#include "vision/fused_tracker.hpp"
#include "vision/sensor_view.hpp"
#include "vision/stereo_tracker.hpp"
#include "vision/tool_localization.hpp"
#include "vision/tracker.hpp"

namespace needlebench::vision {
namespace {

// A type through which the truth could be read.
template <typename T>
constexpr bool kTruthType = [] {
  using U = std::remove_cv_t<std::remove_pointer_t<std::decay_t<T>>>;
  return std::is_same_v<U, sim::World> || std::is_same_v<U, mjModel> || std::is_same_v<U, mjData> ||
         std::is_same_v<U, render::RenderRig> || std::is_same_v<U, SensorSetup> ||
         std::is_same_v<U, std::shared_ptr<render::RenderRig>>;
}();

// C++17 detection: whether `view.name(args...)` (or `view.name`) is accessible from here, as
// from user code. A private member is a substitution failure, so it counts as absent.
#define NB_DETECT(name)                                                                           \
  template <typename T, typename = void>                                                          \
  struct Has_##name : std::false_type {};                                                         \
  template <typename T>                                                                           \
  struct Has_##name<T, std::void_t<decltype(std::declval<const T&>().name())>> : std::true_type { \
  };                                                                                              \
  template <typename T, typename = void>                                                          \
  struct HasField_##name : std::false_type {};                                                    \
  template <typename T>                                                                           \
  struct HasField_##name<T, std::void_t<decltype(std::declval<const T&>().name)>>                 \
      : std::true_type {};                                                                        \
  static_assert(!Has_##name<SensorView>::value && !HasField_##name<SensorView>::value,            \
                "SensorView must not give user code `" #name "`")
NB_DETECT(world);
NB_DETECT(world_);
NB_DETECT(model);
NB_DETECT(data);
NB_DETECT(scratch);
NB_DETECT(rig);
NB_DETECT(rig_);
NB_DETECT(renderer);
NB_DETECT(truth);
NB_DETECT(setup);
NB_DETECT(sensors);
NB_DETECT(handEyeError);
NB_DETECT(hand_eye_error);
NB_DETECT(hand_eye_error_);
NB_DETECT(index);
#undef NB_DETECT

// What the view does give: none of it a way to the truth.
using View = const SensorView&;
static_assert(
    std::is_same_v<decltype(std::declval<View>().cameras(RenderRequest{})), StereoCameras>);
static_assert(std::is_same_v<decltype(std::declval<View>().render(RenderRequest{})),
                             std::array<render::Frame, 2>>);
static_assert(std::is_same_v<decltype(std::declval<View>().readings()), ArmReadings>);
static_assert(std::is_same_v<decltype(std::declval<View>().time()), double>);
static_assert(std::is_same_v<decltype(std::declval<View>().nominal()), const sim::SceneModel&>);
static_assert(!kTruthType<decltype(std::declval<View>().nominal())>);
static_assert(!std::is_convertible_v<View, const sim::World&>);
static_assert(!std::is_convertible_v<View, const mjModel*>);
static_assert(!std::is_convertible_v<View, const mjData*>);
static_assert(!std::is_convertible_v<View, const render::RenderRig&>);
// Nothing can be made a view of but a World (the runner's or a test's).
static_assert(!std::is_default_constructible_v<SensorView>);
static_assert(!std::is_copy_constructible_v<SensorView>);
// Self-check of the trait.
static_assert(kTruthType<const sim::World&> && kTruthType<mjData*> && kTruthType<const mjModel*>);

// The trackers' and tool localization's entry points take the view.
static_assert(
    std::is_same_v<decltype(&NeedleTracker::track),
                   NeedleObservation (NeedleTracker::*)(const SensorView&, const TrackingHint&)>);
static_assert(std::is_same_v<decltype(&NeedleTracker::observe),
                             geometry::Pose (NeedleTracker::*)(const SensorView&)>);
static_assert(std::is_same_v<decltype(&StereoTracker::look),
                             NeedleObservation (StereoTracker::*)(
                                 const SensorView&, const std::vector<geometry::Pose>&,
                                 const std::optional<geometry::Pose>&)>);
static_assert(
    std::is_same_v<decltype(&ToolLocalizer::localize), void (ToolLocalizer::*)(const SensorView&)>);

// And none of them can be called with the World.
template <typename T, typename Arg, typename = void>
struct Tracks : std::false_type {};
template <typename T, typename Arg>
struct Tracks<T, Arg, std::void_t<decltype(std::declval<T&>().track(std::declval<Arg>()))>>
    : std::true_type {};
template <typename T, typename Arg, typename = void>
struct Localizes : std::false_type {};
template <typename T, typename Arg>
struct Localizes<T, Arg, std::void_t<decltype(std::declval<T&>().localize(std::declval<Arg>()))>>
    : std::true_type {};
static_assert(Tracks<NeedleTracker, const SensorView&>::value);
static_assert(!Tracks<NeedleTracker, const sim::World&>::value);
static_assert(!Tracks<StereoTracker, const sim::World&>::value);
static_assert(!Tracks<FusedTracker, const sim::World&>::value);
static_assert(Localizes<ToolLocalizer, const SensorView&>::value);
static_assert(!Localizes<ToolLocalizer, const sim::World&>::value);

TEST(VisionFirewall, TheViewsSceneIsTheNominalOneNotTheWorlds) {
  execution::SceneBench b;
  sim::ArmError error;
  error.base.translation() = geometry::Vec3(0.003, -0.002, 0.001);
  b.world.setArmError(0, error);
  const SensorView view(b.world);
  const mjModel* nominal = view.nominal().model();
  EXPECT_NE(nominal, b.world.model());
  const int rcm = b.world.index().arm[0].rcm_body;
  ASSERT_GE(rcm, 0);
  // The world's model has the true base; the view's scene has none of it. (The base may be an
  // ancestor of the RCM body: compare every body's position.)
  bool differs = false;
  for (int i = 0; i < 3 * nominal->nbody; ++i) {
    differs = differs || nominal->body_pos[i] != b.world.model()->body_pos[i];
  }
  EXPECT_TRUE(differs);
  for (int i = 0; i < 3 * nominal->nbody; ++i) {
    ASSERT_EQ(nominal->body_pos[i], b.scene->model()->body_pos[i]) << "body_pos[" << i << "]";
  }
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(VisionFirewall, NoTrackerButTheGaussianReadsTheTruth) {
  const std::filesystem::path dir = std::filesystem::path(NB_SOURCE_DIR) / "src" / "vision";
  const std::vector<std::string> truth{"needlePose(",       "segmentPose(",        "toolTipPose(",
                                       "rcmPose(",          "yawLinkPose(",        "armError(",
                                       "needleShapeError(", "otherNeedleContacts("};
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    std::ifstream in(entry.path());
    std::stringstream buffer;
    buffer << in.rdbuf();
    const std::string text = buffer.str();
    const std::string name = entry.path().filename().string();
    ++files;
    for (const std::string& call : truth) {
      const std::size_t allowed = name == "tracker.cpp" && call == "needlePose(" ? 1 : 0;
      EXPECT_EQ(count(text, call), allowed) << name << " calls " << call;
    }
    // The physics state goes to the renderer (which draws the image) and nowhere else: the
    // view's, for everyone.
    const bool view = name == "sensor_view.cpp";
    EXPECT_EQ(count(text, "world.data()") + count(text, "world_.data()"), view ? 1U : 0U) << name;
    EXPECT_EQ(count(text, "world.model()") + count(text, "world_.model()"), view ? 3U : 0U) << name;
    EXPECT_EQ(count(text, "scratch()"), view ? 3U : 0U) << name;
    EXPECT_EQ(count(text, "->qpos") + count(text, "->xpos") + count(text, "->xquat"),
              name == "instrument_mask.cpp" ? 2U : 0U)
        << name << " reads or writes the physics state";
    // The view befriends nobody, nor does anything else here.
    EXPECT_FALSE(std::regex_search(text, std::regex("\\bfriend\\b"))) << name;
  }
  EXPECT_GE(files, 12);
}

}  // namespace
}  // namespace needlebench::vision
