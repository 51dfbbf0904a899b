#pragma once
// An x-y line chart with markers as a PNG (VTK charts, off-screen; hold a VirtualDisplay), for
// plots that are not of one run, e.g. a study's melting rate against a parameter.
#include <filesystem>
#include <string>
#include <vector>

namespace meltsim::postprocess {

struct ChartSeries {
  std::string name;
  std::vector<double> x, y;
  bool points_only = false;  // markers without the line (a scatter)
};

struct Chart {
  std::string title, x_title, y_title;
  std::vector<ChartSeries> series;
  std::vector<std::string> x_labels;  // categories: tick k at x = k with this label (empty: numeric axis)
  int width = 960, height = 720;      // px
};

// Writes the chart to `file` atomically; throws std::runtime_error when VTK cannot render or write.
void write_chart_png(const Chart& chart, const std::filesystem::path& file);

}  // namespace meltsim::postprocess
