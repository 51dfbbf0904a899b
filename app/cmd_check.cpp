// meltsim check SCENE: validate only, print what the scene describes.
#include "cli.hpp"

#include <meltsim/solver/scene.hpp>
#include <meltsim/solver/scene_geometry.hpp>

#include <iostream>

namespace meltsim::app {

Command add_check_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("check", "Validate a scene (schema, units, geometry parameters) without running it");
  auto opts = std::make_shared<SceneOptions>();
  opts->add_to(*cmd);
  auto print = std::make_shared<bool>(false);
  cmd->add_flag("--print", *print, "Print the resolved scene (SI units, defaults filled in)");
  return {cmd, [opts, print] {
            const auto scene = solver::load_scene(opts->scene, opts->overrides);
            solver::geometry_spec(scene);  // parameters that must fit together
            if (*print) {
              std::cout << scene.resolved.dump(2) << "\n";
            } else {
              const auto& r = scene.resolved;
              std::cout << opts->scene << ": OK (" << r["geometry"]["kind"].get<std::string>() << ", material "
                        << r["material"]["name"].get<std::string>() << ")\n";
            }
            return int(kOk);
          }};
}

}  // namespace meltsim::app
