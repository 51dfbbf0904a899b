// meltsim report RUNDIR --out DIR: report.html (self-contained) and report.md with the images.
#include "cli.hpp"

#include <meltsim/postprocess/display.hpp>
#include <meltsim/postprocess/report.hpp>
#include <meltsim/studies/study.hpp>
#include <meltsim/studies/study_report.hpp>

#include <cstdio>

namespace meltsim::app {

Command add_report_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("report", "Write a run's or a study's report: report.html (self-contained) and report.md with images");
  auto run_dir = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  cmd->add_option("rundir", *run_dir, "A run folder (what meltsim run --out wrote) or a study folder (meltsim study --out)")->required();
  cmd->add_option("--out", *out, "Folder for the report (default: RUNDIR/report)");
  return {cmd, [=] {
            const std::string dir = out->empty() ? *run_dir + "/report" : *out;
            if (studies::is_study_folder(*run_dir)) {
              try {
                prepare_output_dir(dir);
                postprocess::VirtualDisplay display;
                const auto files = studies::write_study_report(*run_dir, dir, MELTSIM_VERSION);
                std::printf("report: %s\n        %s\n", files.html.c_str(), files.markdown.c_str());
              } catch (const studies::StudyError& e) {
                throw UsageError(e.what());
              }
              return int(kOk);
            }
            try {
              postprocess::check_render_inputs(*run_dir, {});  // before an X server is started
              prepare_output_dir(dir);
              postprocess::VirtualDisplay display;
              const auto files = postprocess::write_report(*run_dir, dir, MELTSIM_VERSION);
              std::printf("report: %s\n        %s\n", files.html.c_str(), files.markdown.c_str());
            } catch (const postprocess::RenderInputError& e) {
              throw UsageError(e.what());
            }
            return int(kOk);
          }};
}

}  // namespace meltsim::app
