#include <fstream>

#include "cli/commands.hpp"
#include "sim/scene.hpp"
#include "sim/world.hpp"
#include "util/error.hpp"

namespace needlebench::cli {

void addModelCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("model", "Write the dual-PSM scene MJCF (default parameters)");
  auto out = std::make_shared<std::string>("models/dual_psm_scene.xml");
  cmd->add_option("--out", *out, "Output MJCF file")->capture_default_str();
  cmd->callback([out] {
    const sim::SceneSpec spec;
    const std::string xml = sim::buildSceneXml(spec);
    sim::SceneModel check(spec);  // refuse to write a scene MuJoCo does not compile
    const std::string tmp = *out + ".tmp";
    {
      std::ofstream f(tmp);
      if (!f) throw util::InputError(*out + ": cannot write");
      f << xml;
    }
    if (std::rename(tmp.c_str(), out->c_str()) != 0)
      throw util::InputError(*out + ": cannot write");
  });
}

}  // namespace needlebench::cli
