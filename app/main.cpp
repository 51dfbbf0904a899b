// meltsim: granules melting in processing equipment. This file only wires subcommands together.
#include "cli.hpp"

#include <meltsim/solver/scene.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

namespace meltsim::app {

void SceneOptions::add_to(CLI::App& cmd, bool required) {
  cmd.add_option("scene", scene, "Scene file (JSON)")->required(required);
  cmd.add_option("--set", overrides, "Override a scene key: --set physics.melting.shells=10 (repeatable)")
      ->type_name("KEY=VALUE");
}

void prepare_output_dir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw UsageError("--out " + dir + ": cannot create the folder (" + ec.message() + ")");
  const auto probe = std::filesystem::path(dir) / ".meltsim-write-test";
  {
    std::ofstream f(probe);
    if (!f) throw UsageError("--out " + dir + ": the folder is not writable");
  }
  std::filesystem::remove(probe, ec);
}

}  // namespace meltsim::app

int main(int argc, char** argv) {
  using namespace meltsim::app;
  CLI::App app{"meltsim " MELTSIM_VERSION ": simulate plastic granules melting in processing equipment.\n"
               "Scenes are JSON files (see shared/SCENE.md); meltsim check SCENE validates one."};
  app.set_version_flag("--version", MELTSIM_VERSION);
  app.require_subcommand(1);
  std::vector<Command> commands{add_geometry_command(app), add_check_command(app), add_materials_command(app),
                               add_run_command(app), add_render_command(app),
                               add_report_command(app), add_study_command(app)};
  if (argc > 1 && argv[1][0] != '-') {
    bool known = false;
    std::string names;
    for (const auto& c : commands) {
      known = known || c.cli->get_name() == argv[1];
      names += (names.empty() ? "" : ", ") + c.cli->get_name();
    }
    if (!known) {
      std::cerr << "error: unknown command '" << argv[1] << "'. Valid: " << names << "\n";
      return kBadInput;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "error: " << e.what() << " (see meltsim --help)\n";
    return kBadInput;
  }
  for (auto& c : commands) {
    if (!c.cli->parsed()) continue;
    try {
      return c.run();
    } catch (const meltsim::solver::SceneError& e) {
      std::cerr << "error: " << e.what() << "\n";
      return kBadInput;
    } catch (const UsageError& e) {
      std::cerr << "error: " << e.what() << "\n";
      return kBadInput;
    } catch (const std::exception& e) {
      std::cerr << "error: " << e.what() << "\n";
      return kFailed;
    } catch (...) {
      std::cerr << "error: unexpected failure\n";
      return kFailed;
    }
  }
  return kBadInput;
}
