#pragma once
// `meltsim report RUNDIR --out DIR`: a run's report for people who were not there.
//   DIR/report.html  self-contained (the images embedded as PNG data, the style inline): opens
//                    anywhere, can be mailed as one file
//   DIR/report.md    the same text, the images beside it in DIR/images/
// Key numbers from summary.json (with units), the images (render.hpp: rendered into DIR/images),
// the scene as the run resolved it (scene.resolved.json), and the software version.
#include <meltsim/postprocess/render.hpp>

#include <filesystem>
#include <string>

namespace meltsim::postprocess {

struct ReportFiles {
  std::filesystem::path html, markdown;
};

// Throws RenderInputError for a folder without summary.json or scene.resolved.json (and what
// render_run throws); needs an X display for the images (VirtualDisplay).
ReportFiles write_report(const std::filesystem::path& run_dir, const std::filesystem::path& out,
                         const std::string& version, const RenderOptions& images = {});

}  // namespace meltsim::postprocess
