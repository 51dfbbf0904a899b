#pragma once
// The pieces every subcommand shares: exit codes, the scene options, error reporting.
#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace meltsim::app {

enum ExitCode : int { kOk = 0, kFailed = 1, kBadInput = 2 };

// Bad input found by the app itself (an option, an output folder): exit 2 with this message.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct SceneOptions {
  std::string scene;
  std::vector<std::string> overrides;  // --set KEY=VALUE
  void add_to(CLI::App& cmd, bool required = true);
};

// Each subcommand registers itself and sets `run` to its action.
struct Command {
  CLI::App* cli = nullptr;
  std::function<int()> run;
};

Command add_geometry_command(CLI::App& app);
Command add_check_command(CLI::App& app);
Command add_materials_command(CLI::App& app);
Command add_run_command(CLI::App& app);
Command add_render_command(CLI::App& app);
Command add_report_command(CLI::App& app);
Command add_study_command(CLI::App& app);

// Creates `dir` (and parents) and checks that files can be written there.
void prepare_output_dir(const std::string& dir);

}  // namespace meltsim::app
