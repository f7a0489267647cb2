#include "render/renderer.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "geometry/needle_arc.hpp"
#include "render/camera.hpp"
#include "render/image_effects.hpp"
#include "render/image_io.hpp"
#include "render/needle_overlay.hpp"
#include "render/offscreen_context.hpp"
#include "render/presentation.hpp"
#include "sim/scene.hpp"
#include "sim/world.hpp"
#include "util/error.hpp"

namespace needlebench::render {
namespace {

using geometry::Pose;
using geometry::Vec3;

constexpr int kWidth = 320;
constexpr int kHeight = 240;
constexpr int kSegment = 2;  // the middle of the default 5-segment arc

// Everything one rendering test needs: GL context, scene, world and renderer. Built per test
// (no shared mutable state); a 320x240 software render takes a few tens of milliseconds.
struct Bench {
  OffscreenContext gl;
  std::shared_ptr<const sim::SceneModel> scene =
      std::make_shared<const sim::SceneModel>(sim::SceneSpec{});
  sim::World world{scene};
  Renderer renderer{world.model(), kWidth, kHeight};
  int camera = world.index().camera[0];

  Bench() {
    // Arms retracted (insertion 0 at qpos0) keep the needle unoccluded.
    world.setNeedlePose(defaultNeedlePose(scene->spec()));
    world.forward();
  }
  Frame render() { return renderer.render(world.model(), world.data(), camera); }
  PinholeCamera pinhole() const {
    return PinholeCamera::fromMujoco(world.model(), world.data(), camera, kWidth, kHeight);
  }
  double chord() const {
    const auto& shape = scene->spec().needle.shape;
    return 2.0 * shape.radius * std::sin(0.5 * shape.arc / shape.segments);
  }
  // The wire's axis at the middle of the segment's arc (the chord's midpoint lies inside it by
  // the sagitta, 0.6 mm on 5 segments), and the wire's direction there.
  geometry::Pose segmentMiddle(int segment) const {
    const auto& shape = scene->spec().needle.shape;
    return world.needlePose() *
           geometry::arcFrame(shape, (segment + 0.5) * shape.arc / shape.segments);
  }
  Vec3 segmentCentre(int segment) const { return segmentMiddle(segment).translation(); }
};

// Direction (world) of the ray through the centre of pixel (col, row).
Vec3 pixelRay(const PinholeCamera& cam, int col, int row) {
  const double f = cam.focalPixels();
  const Vec3 local((col + 0.5 - 0.5 * cam.width) / f, -(row + 0.5 - 0.5 * cam.height) / f, -1.0);
  return cam.world_T_camera.linear() * local.normalized();
}

// Nearest intersection (ray parameter) of the ray o + t*u with the infinite cylinder of radius r
// about the line through a with unit direction w.
std::optional<double> rayCylinder(const Vec3& o, const Vec3& u, const Vec3& a, const Vec3& w,
                                  double r) {
  const Vec3 d = u - u.dot(w) * w;
  const Vec3 e = (o - a) - (o - a).dot(w) * w;
  const double qa = d.squaredNorm();
  const double qb = 2.0 * d.dot(e);
  const double qc = e.squaredNorm() - r * r;
  const double disc = qb * qb - 4.0 * qa * qc;
  if (disc < 0.0) return std::nullopt;
  return (-qb - std::sqrt(disc)) / (2.0 * qa);
}

double colourDistance(const cv::Mat& a, const cv::Mat& b, int col, int row) {
  const auto& pa = a.at<cv::Vec3b>(row, col);
  const auto& pb = b.at<cv::Vec3b>(row, col);
  double sum = 0.0;
  for (int c = 0; c < 3; ++c) sum += std::abs(static_cast<double>(pa[c]) - pb[c]);
  return sum;
}

TEST(Renderer, FrameHasRequestedSizeAndTypes) {
  Bench b;
  const Frame frame = b.render();
  EXPECT_EQ(frame.width, kWidth);
  EXPECT_EQ(frame.height, kHeight);
  EXPECT_EQ(frame.rgb.type(), CV_8UC3);
  EXPECT_EQ(frame.rgb.cols, kWidth);
  EXPECT_EQ(frame.rgb.rows, kHeight);
  EXPECT_EQ(frame.depth.type(), CV_32F);
}

TEST(Renderer, NeedleSegmentAppearsAtItsProjectionWithMetricDepth) {
  Bench b;
  const PinholeCamera cam = b.pinhole();
  const Vec3 centre = b.segmentCentre(kSegment);
  const auto pixel = cam.project(centre);
  ASSERT_TRUE(pixel.has_value());
  ASSERT_TRUE(cam.inImage(*pixel));
  const int col = static_cast<int>(std::floor(pixel->x()));
  const int row = static_cast<int>(std::floor(pixel->y()));
  const Pose seg = b.segmentMiddle(kSegment);  // x along the wire
  const Frame with = b.render();

  // Same scene with the needle far below the table.
  b.world.setNeedlePose(Pose(Eigen::Translation3d(0.0, 0.0, -1.0)));
  b.world.forward();
  const Frame without = b.render();
  EXPECT_GT(colourDistance(with.rgb, without.rgb, col, row), 60.0)
      << "pixel (" << col << ", " << row << ") does not change when the needle leaves";

  // The true depth: where the ray through that pixel's centre meets the wire's surface, which
  // is nearer than the segment axis by about the wire radius.
  const Vec3 eye = cam.world_T_camera.translation();
  const Vec3 ray = pixelRay(cam, col, row);
  const double wire = b.scene->spec().needle.shape.wire_radius;
  const auto t = rayCylinder(eye, ray, seg.translation(), seg.linear().col(0), wire);
  ASSERT_TRUE(t.has_value()) << "pixel ray misses the wire";
  const Vec3 hit = eye + *t * ray;
  const double expected = cam.depth(hit);
  const double measured = with.depth.at<float>(row, col);
  EXPECT_NEAR(measured, expected, 1e-3);
  // Measured 15 um (a multisample's sub-pixel offset): tight enough to see the 0.4 mm radius.
  EXPECT_NEAR(measured, expected, 1e-4) << "depth linearisation or projection is off";
  EXPECT_LT(measured, cam.depth(centre) - 0.5 * wire) << "depth of the axis, not the surface";
}

// Checks the depth linearisation over the range the table spans (0.17-0.23 m), against the
// exact ray-plane intersection at the pixel centre.
TEST(Renderer, TableDepthMatchesRayPlaneIntersection) {
  Bench b;
  b.world.setNeedlePose(Pose(Eigen::Translation3d(0.0, 0.0, -1.0)));
  b.world.forward();
  RenderOptions single_sample;
  single_sample.multisamples = 0;
  Renderer exact(b.world.model(), kWidth, kHeight, single_sample);
  const Frame at_centres = exact.render(b.world.model(), b.world.data(), b.camera);
  const Frame multisampled = b.render();

  const PinholeCamera cam = b.pinhole();
  const double table_top = b.scene->spec().table_height;
  const Vec3 eye = cam.world_T_camera.translation();
  const auto plane_depth = [&](int col, int row) {
    const Vec3 ray = pixelRay(cam, col, row);
    return cam.depth(eye + (table_top - eye.z()) / ray.z() * ray);
  };
  for (const auto& [col, row] :
       {std::pair{160, 200}, std::pair{40, 230}, std::pair{300, 120}, std::pair{160, 20}}) {
    const double expected = plane_depth(col, row);
    EXPECT_NEAR(at_centres.depth.at<float>(row, col), expected, 2e-6) << col << ", " << row;
    // Multisampled depth comes from one sample within the pixel: off by at most half a row's
    // worth of depth change.
    const double per_row = 0.5 * std::abs(plane_depth(col, row + 1) - plane_depth(col, row - 1));
    EXPECT_NEAR(multisampled.depth.at<float>(row, col), expected, 0.5 * per_row)
        << col << ", " << row;
  }
}

TEST(Renderer, GhostNeedleIsDrawnWhereTheNeedleWouldBe) {
  Bench b;
  std::vector<Pose> segments;
  for (int s = 0; s < b.world.segments(); ++s) segments.push_back(b.world.segmentPose(s));
  const PinholeCamera cam = b.pinhole();
  // The ghost is drawn along each segment's chord.
  const auto pixel = cam.project(b.world.segmentPose(kSegment) * Vec3(0.5 * b.chord(), 0.0, 0.0));
  ASSERT_TRUE(pixel.has_value());
  const int col = static_cast<int>(std::floor(pixel->x()));
  const int row = static_cast<int>(std::floor(pixel->y()));

  b.world.setNeedlePose(Pose(Eigen::Translation3d(0.0, 0.0, -1.0)));
  b.world.forward();
  const Frame plain = b.render();
  b.renderer.addGhostNeedle(segments, b.scene->spec().needle.shape.wire_radius, b.chord(),
                            {0.2f, 1.0f, 0.2f, 0.6f});
  const Frame ghost = b.render();
  EXPECT_GT(colourDistance(plain.rgb, ghost.rgb, col, row), 30.0);
  // Green ghost over the pink table: green rises.
  EXPECT_GT(ghost.rgb.at<cv::Vec3b>(row, col)[1], plain.rgb.at<cv::Vec3b>(row, col)[1] + 20);
  b.renderer.clearOverlay();
  const Frame cleared = b.render();
  EXPECT_EQ(colourDistance(plain.rgb, cleared.rgb, col, row), 0.0);
}

// Share of pixels whose grey level differs by more than 24 between two frames.
double differingShare(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff, grey;
  cv::absdiff(a, b, diff);
  cv::cvtColor(diff, grey, cv::COLOR_RGB2GRAY);
  return static_cast<double>(cv::countNonZero(grey > 24)) / static_cast<double>(grey.total());
}

TEST(Renderer, AWindowRendersTheFullFramesPixels) {
  Bench b;
  const Frame full = b.render();
  const cv::Rect window(107, 76, 95, 69);
  const Frame part = b.renderer.render(b.world.model(), b.world.data(), b.camera, window);
  ASSERT_EQ(part.rgb.cols, window.width);
  ASSERT_EQ(part.rgb.rows, window.height);
  EXPECT_EQ(part.window, window);
  EXPECT_EQ(full.window, cv::Rect(0, 0, kWidth, kHeight));
  // The same rays through the same pixels; rasterisation may round a rare edge pixel apart.
  EXPECT_LT(differingShare(part.rgb, full.rgb(window)), 0.002);
  // ...and not just any crop: one pixel off differs along the needle's and tiles' edges.
  EXPECT_GT(differingShare(part.rgb, full.rgb(window + cv::Point(1, 0))), 0.005);
  EXPECT_THROW(
      b.renderer.render(b.world.model(), b.world.data(), b.camera, cv::Rect(300, 0, 50, 10)),
      std::invalid_argument);
}

// Leaving out the geoms outside the view changes no pixel, of a window or of the whole frame
// (the arms' bases, shafts and the far table edges are outside a window round the needle).
TEST(Renderer, GeomsOutsideTheViewAreLeftOutWithoutChangingAPixel) {
  Bench b;
  RenderOptions all;
  all.cull_outside_view = false;
  Renderer every(b.world.model(), kWidth, kHeight, all);
  const cv::Rect window(107, 76, 95, 69);
  for (const cv::Rect& w : {cv::Rect(0, 0, kWidth, kHeight), window}) {
    const Frame culled = b.renderer.render(b.world.model(), b.world.data(), b.camera, w);
    const Frame plain = every.render(b.world.model(), b.world.data(), b.camera, w);
    EXPECT_EQ(cv::norm(culled.rgb, plain.rgb, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(culled.depth, plain.depth, cv::NORM_INF), 0.0);
  }
}

// The trackers' coarser facets (28 slices, 6 stacks instead of 16): the needle stays where it
// was, a few of its edge pixels change.
TEST(Renderer, CoarserFacetsChangeOnlyAFewEdgePixels) {
  Bench b;
  RenderOptions coarse;
  coarse.slices = 28;
  coarse.stacks = 6;
  Renderer r(b.world.model(), kWidth, kHeight, coarse);
  const Frame fine = b.render();
  const Frame faceted = r.render(b.world.model(), b.world.data(), b.camera);
  const double share = differingShare(fine.rgb, faceted.rgb);
  std::printf("facets: %.5f of the pixels differ\n", share);
  EXPECT_LT(share, 0.002);
}

TEST(Renderer, SurfaceFinishAndDepthReadbackAreOptions) {
  Bench b;
  RenderOptions colour_only;
  colour_only.read_depth = false;
  colour_only.shadows = false;
  Renderer r(b.world.model(), kWidth, kHeight, colour_only);
  const Frame plain = r.render(b.world.model(), b.world.data(), b.camera);
  EXPECT_TRUE(plain.depth.empty());
  EXPECT_EQ(plain.rgb.type(), CV_8UC3);
  // A polished needle: highlights brighten some of its pixels, nothing else changes.
  const mjModel* m = b.world.model();
  for (int g = 0; g < m->ngeom; ++g) {
    for (const int body : b.world.index().segment_body) {
      if (m->geom_bodyid[g] == body) r.setSurfaceFinish(g, {1.0f, 0.9f});
    }
  }
  const Frame shiny = r.render(b.world.model(), b.world.data(), b.camera);
  cv::Mat brighter;
  cv::subtract(shiny.rgb, plain.rgb, brighter);
  EXPECT_GT(cv::countNonZero(brighter.reshape(1)), 0);
  r.clearSurfaceFinishes();
  const Frame again = r.render(b.world.model(), b.world.data(), b.camera);
  EXPECT_EQ(cv::norm(again.rgb, plain.rgb, cv::NORM_INF), 0.0);
}

// The tissue background as the endoscope sees it: the image's border (table only, the needle
// and arms are in the middle) is pinkish red, mottled (its brightness varies far more than the
// checkerboard's two reds do) and brightest near the centre, under the endoscope's spotlight.
TEST(Renderer, TheTissueBackgroundLooksLikeTissue) {
  OffscreenContext gl;
  const auto stats = [](const sim::SceneSpec& spec) {
    const auto scene = std::make_shared<const sim::SceneModel>(spec);
    sim::World world(scene);
    world.forward();
    Renderer renderer(world.model(), kWidth, kHeight);
    const Frame f = renderer.render(world.model(), world.data(), world.index().camera[0]);
    cv::Mat hsv;
    cv::cvtColor(f.rgb, hsv, cv::COLOR_RGB2HSV_FULL);
    // The left and right 40 columns: table, away from the arms, which hang in the middle.
    cv::Mat band;
    cv::hconcat(f.rgb.colRange(0, 40), f.rgb.colRange(kWidth - 40, kWidth), band);
    cv::Mat band_hsv;
    cv::hconcat(hsv.colRange(0, 40), hsv.colRange(kWidth - 40, kWidth), band_hsv);
    cv::Scalar mean, sigma, mean_hsv, sigma_hsv;
    cv::meanStdDev(band, mean, sigma);
    cv::meanStdDev(band_hsv, mean_hsv, sigma_hsv);
    const double centre = cv::mean(f.rgb(cv::Rect(kWidth / 2 - 20, 10, 40, 30)))[0];
    const double corner = cv::mean(f.rgb(cv::Rect(0, 0, 30, 30)))[0];
    return std::vector<double>{mean[0], mean[1], mean[2], sigma[0], mean_hsv[1] / 255.0,
                               centre,  corner};
  };
  sim::SceneSpec tissue_spec;
  tissue_spec.background = sim::Background::kTissue;
  const std::vector<double> checker = stats(sim::SceneSpec{});
  const std::vector<double> tissue = stats(tissue_spec);
  // Measured (320x240): tissue border mean RGB (80, 34, 31), red sigma 14.0, saturation 0.62,
  // red at the top centre 118 against 68 in the corner; checker: red sigma 9.3, saturation
  // 0.36, centre 174 against corner 173 (no falloff).
  EXPECT_GT(tissue[0], 1.8 * tissue[1]) << tissue[0] << ' ' << tissue[1];
  EXPECT_GT(tissue[0], 1.8 * tissue[2]) << tissue[0] << ' ' << tissue[2];
  EXPECT_GT(tissue[0], 60.0);
  EXPECT_GT(tissue[4], 0.4);
  EXPECT_GT(tissue[3], 1.3 * checker[3]) << tissue[3] << ' ' << checker[3];
  EXPECT_GT(tissue[4], checker[4] + 0.15);
  EXPECT_GT(tissue[5], 1.2 * tissue[6]) << tissue[5] << ' ' << tissue[6];
}

TEST(Renderer, UnknownCameraIsAnInputErrorListingCameras) {
  Bench b;
  try {
    b.renderer.render(b.world.model(), b.world.data(), "endo_middle");
    FAIL() << "no exception";
  } catch (const util::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("unknown camera 'endo_middle'"), std::string::npos) << what;
    EXPECT_NE(what.find("endo_left"), std::string::npos) << what;
    EXPECT_NE(what.find("endo_right"), std::string::npos) << what;
  }
  EXPECT_THROW(b.renderer.render(b.world.model(), b.world.data(), 99), util::InputError);
  EXPECT_EQ(cameraId(b.world.model(), "endo_right"), b.world.index().camera[1]);
}

TEST(Renderer, SizeBeyondTheModelsOffscreenBufferIsRejected) {
  Bench b;
  EXPECT_THROW(Renderer(b.world.model(), 1281, 480), util::InputError);
  EXPECT_THROW(Renderer(b.world.model(), 640, 1025), util::InputError);
  EXPECT_THROW(Renderer(b.world.model(), 0, 480), util::InputError);
}

TEST(LinearDepth, EndsOfTheDepthRangeMapToTheClipPlanes) {
  EXPECT_NEAR(linearDepth(0.0, 0.01, 5.0), 0.01, 1e-12);
  EXPECT_NEAR(linearDepth(1.0, 0.01, 5.0), 5.0, 1e-9);
  // Standard GL: d = (f/(f-n)) (1 - n/z) for eye depth z.
  const double n = 0.01, f = 5.0, z = 0.137;
  EXPECT_NEAR(linearDepth(f / (f - n) * (1.0 - n / z), n, f), z, 1e-12);
}

TEST(PinholeCamera, ProjectsTheOpticalAxisToTheImageCentreWithRowsDown) {
  PinholeCamera cam;
  cam.fovy_rad = 0.5;
  cam.width = 640;
  cam.height = 480;
  const auto centre = cam.project(Vec3(0.0, 0.0, -1.0));
  ASSERT_TRUE(centre.has_value());
  EXPECT_NEAR(centre->x(), 320.0, 1e-12);
  EXPECT_NEAR(centre->y(), 240.0, 1e-12);
  // Camera +y is image up: a point above the axis lands in a smaller row; the top edge of the
  // field of view lands on row 0.
  const auto top = cam.project(Vec3(0.0, std::tan(0.25), -1.0));
  ASSERT_TRUE(top.has_value());
  EXPECT_NEAR(top->y(), 0.0, 1e-9);
  EXPECT_FALSE(cam.project(Vec3(0.0, 0.0, 1.0)).has_value());  // behind
  EXPECT_DOUBLE_EQ(cam.depth(Vec3(0.3, 0.2, -2.0)), 2.0);
}

// The CLI's default configuration: each tool tip at its grasp point on the needle (PSM1 closed on
// the wire 5.5 mm from the pivot, PSM2 6 mm further back), jaws across the wire.
TEST(Presentation, ToolTipsMeetTheNeedle) {
  const auto scene = std::make_shared<const sim::SceneModel>(sim::SceneSpec{});
  sim::World world(scene);
  const Pose needle = defaultNeedlePose(scene->spec());
  const PresentationPose pose = presentationPose(world, needle);
  applyPresentationPose(world, pose);
  const auto& shape = scene->spec().needle.shape;
  constexpr double kPi = 3.14159265358979323846;
  const double grasp_angle[2] = {5.0 * kPi / 6.0, kPi / 6.0};
  const double pivot_to_wire[2] = {0.0055, 0.0115};
  for (int arm = 0; arm < sim::kArms; ++arm) {
    if (!pose.from_ik[static_cast<std::size_t>(arm)]) {
      GTEST_SKIP() << "IK not available for PSM" << arm + 1;
    }
    const Pose tip = world.toolTipPose(arm);
    const Pose at = needle * geometry::arcFrame(shape, grasp_angle[arm]);
    const Vec3 jaw_point = tip * Vec3(0.0, 0.0, pivot_to_wire[arm]);
    EXPECT_LT((jaw_point - at.translation()).norm(), 1e-6) << "PSM" << arm + 1;
    // The wire lies along the yaw axis x7.
    EXPECT_GT(std::abs(tip.linear().col(0).dot(at.linear().col(0))), 1.0 - 1e-9);
  }
}

TEST(ImageIo, PngKeepsRgbOrderAndDepthIsMillimetres) {
  cv::Mat rgb(2, 3, CV_8UC3, cv::Scalar(10, 20, 30));
  rgb.at<cv::Vec3b>(1, 2) = cv::Vec3b(200, 100, 50);
  const std::string dir = ::testing::TempDir();
  writePng(dir + "nb_render_rgb.png", rgb);
  const cv::Mat bgr = cv::imread(dir + "nb_render_rgb.png", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(bgr.type(), CV_8UC3);
  EXPECT_EQ(bgr.at<cv::Vec3b>(1, 2), cv::Vec3b(50, 100, 200));  // files are BGR for OpenCV

  cv::Mat depth(1, 3, CV_32F);
  depth.at<float>(0, 0) = 0.1374f;
  depth.at<float>(0, 1) = std::numeric_limits<float>::infinity();
  depth.at<float>(0, 2) = 70.0f;  // beyond 16 bits of millimetres
  writeDepthPng(dir + "nb_render_depth.png", depth);
  const cv::Mat mm = cv::imread(dir + "nb_render_depth.png", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(mm.type(), CV_16U);
  EXPECT_EQ(mm.at<std::uint16_t>(0, 0), 137);
  EXPECT_EQ(mm.at<std::uint16_t>(0, 1), 0);
  EXPECT_EQ(mm.at<std::uint16_t>(0, 2), 0);
  EXPECT_THROW(writePng("/nonexistent-dir/x.png", rgb), util::InputError);
}

TEST(ImageEffects, OffIsIdentityAndNoiseHasItsSigma) {
  cv::Mat flat(120, 160, CV_8UC3, cv::Scalar(100, 120, 140));
  util::Rng rng(5);
  const util::Rng before = rng;
  cv::Mat same = flat.clone();
  applyImageEffects(same, ImageEffects{}, rng);
  EXPECT_EQ(cv::norm(same, flat, cv::NORM_INF), 0.0);
  EXPECT_EQ(rng, before) << "no draws when off";

  ImageEffects noisy;
  noisy.noise_sigma = 6.0;
  cv::Mat a = flat.clone(), b = flat.clone();
  applyImageEffects(a, noisy, rng);
  applyImageEffects(b, noisy, rng);
  cv::Mat diff;
  a.convertTo(diff, CV_64FC3);
  diff -= cv::Scalar(100, 120, 140);
  cv::Scalar mean, sd;
  cv::meanStdDev(diff.reshape(1), mean, sd);
  EXPECT_NEAR(sd[0], 6.0, 0.3);  // 57600 samples, rounding to whole levels
  EXPECT_NEAR(mean[0], 0.0, 0.1);
  EXPECT_GT(cv::norm(a, b, cv::NORM_L1), 0.0) << "each call draws new noise";

  // Blur spreads an edge over a few pixels.
  cv::Mat edge(40, 40, CV_8UC3, cv::Scalar::all(0));
  edge.colRange(20, 40).setTo(cv::Scalar::all(200));
  ImageEffects blur;
  blur.blur_sigma_px = 2.0;
  applyImageEffects(edge, blur, rng);
  EXPECT_NEAR(edge.at<cv::Vec3b>(20, 19)[0], 100, 25);
  EXPECT_LT(edge.at<cv::Vec3b>(20, 12)[0], 10);
  EXPECT_THROW(applyImageEffects(edge, ImageEffects{-1.0, 0.0}, rng), std::invalid_argument);
}

TEST(NeedleOverlay, DrawsTheContourOnTheProjectedArc) {
  Bench b;
  const PinholeCamera cam = b.pinhole();
  cv::Mat image(kHeight, kWidth, CV_8UC3, cv::Scalar::all(0));
  drawNeedleContour(image, cam, b.scene->spec().needle.shape, b.world.needlePose(),
                    cv::Scalar(255, 0, 255));
  for (const double phi : {0.3, 1.5, 2.8}) {
    const auto uv = cam.project(
        b.world.needlePose() * geometry::arcFrame(b.scene->spec().needle.shape, phi).translation());
    ASSERT_TRUE(uv.has_value());
    const cv::Rect near(static_cast<int>(uv->x()) - 1, static_cast<int>(uv->y()) - 1, 3, 3);
    EXPECT_GT(cv::countNonZero(image(near).reshape(1)), 0) << phi;
  }
  // Thin: a few pixels wide along ~125 px of arc.
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_RGB2GRAY);
  EXPECT_LT(cv::countNonZero(grey), 2000);
}

}  // namespace
}  // namespace needlebench::render
