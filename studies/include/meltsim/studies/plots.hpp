#pragma once
// Melting rate against each varied parameter, PNG via VTK charts (needs an X display:
// postprocess/display.hpp). One line per combination of the other parameters; values with a
// common unit ("1 rpm", "2 rpm") are plotted as numbers in that unit, other strings as categories.
#include <meltsim/postprocess/chart.hpp>
#include <meltsim/studies/results.hpp>

#include <filesystem>
#include <vector>

namespace meltsim::studies {

// The chart of rate against parameter `p` (0-based among the varied keys); `labels` name the
// parameters in the legend (one per varied key). Only cases with status ok and a rate appear.
postprocess::Chart rate_chart(const ResultsTable& table, const std::vector<std::string>& labels, std::size_t p);

// Writes DIR/rate_vs_<label>.png for every parameter; returns the files.
std::vector<std::filesystem::path> write_rate_plots(const ResultsTable& table, const std::vector<std::string>& labels,
                                                    const std::filesystem::path& dir);

}  // namespace meltsim::studies
