#pragma once
// OUT/results.csv: one row per case in case order, columns
//   case, <one per varied key path>, status, melting_rate_g_per_min, melting_onset_s,
//   molten_mass_percent, wall_time_s, melted_rate_g_per_min, lost_rate_g_per_min
// (the last two: what melted and what left the domain as solid, which sum to the melting rate;
// a results.csv of an older meltsim lacks them)
// Parameter cells hold the values as the study wrote them ("2 rpm"); empty cells: no value.
#include <meltsim/studies/case_folder.hpp>
#include <meltsim/studies/study.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace meltsim::studies {

// results.csv as text: a header and the rows, read back for plots and the report.
struct ResultsTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::size_t parameters() const;  // the varied keys' columns: those between case and status
  std::size_t column(const std::string& name) const;            // throws StudyError
};

std::vector<std::string> results_header(const Study& study);
ResultsTable results_table(const Study& study, const std::vector<CaseResult>& results);
void write_results(const ResultsTable& table, const std::filesystem::path& file);
// Throws StudyError when the file is missing or not a results.csv.
ResultsTable read_results(const std::filesystem::path& file);

}  // namespace meltsim::studies
