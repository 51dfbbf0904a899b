#pragma once
// `meltsim report STUDYDIR`: a study's report, like a run's (postprocess/report.hpp):
//   DIR/report.html  self-contained (the plots embedded)
//   DIR/report.md    the same text, the plots beside it in DIR/images/
// The study (name, base scene, the varied keys), the results table and the rate plots.
#include <filesystem>
#include <string>

namespace meltsim::studies {

// A folder that meltsim study wrote (study.resolved.json and results.csv).
bool is_study_folder(const std::filesystem::path& dir);

struct StudyReportFiles {
  std::filesystem::path html, markdown;
};

// Throws StudyError for a folder without study.resolved.json or results.csv; needs an X display.
StudyReportFiles write_study_report(const std::filesystem::path& study_dir, const std::filesystem::path& out,
                                    const std::string& version);

}  // namespace meltsim::studies
