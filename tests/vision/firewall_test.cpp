// The vision module's truth firewall: its trackers learn the world through rendered images and
// joint readings only. The World's truth accessors (the needle's and the arms' true poses, the
// calibration error) appear in no file of src/vision but the Gaussian tracker's (the truth plus
// noise, by definition), and the raw physics state is handed to the renderer alone (by the
// stereo tracker and tool localization, which then look at the images).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace needlebench::vision {
namespace {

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
    // needle tracker's and tool localization's.
    const bool renders = name == "stereo_tracker.cpp" || name == "tool_localization.cpp";
    EXPECT_EQ(count(text, "world.data()"), renders ? 1U : 0U) << name;
    EXPECT_EQ(count(text, "->qpos") + count(text, "->xpos") + count(text, "->xquat"),
              name == "instrument_mask.cpp" ? 2U : 0U)
        << name << " reads or writes the physics state";
  }
  EXPECT_GE(files, 10);
}

}  // namespace
}  // namespace needlebench::vision
