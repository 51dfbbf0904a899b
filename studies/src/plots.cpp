#include <meltsim/studies/plots.hpp>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <map>

namespace meltsim::studies {

namespace {
// "2", "2 rpm", "4 mm": the number and the unit ("" for a bare number); nullopt for other text.
std::optional<std::pair<double, std::string>> quantity(const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end == text.c_str()) return std::nullopt;
  std::string unit(end);
  unit.erase(0, unit.find_first_not_of(' '));
  return std::pair{v, unit};
}

struct Axis {
  std::vector<double> x;              // per row
  std::vector<std::string> categories;  // empty: numeric
  std::string unit;
};

Axis axis_of(const ResultsTable& t, std::size_t column) {
  Axis a;
  bool numeric = true;
  std::optional<std::string> unit;
  for (const auto& row : t.rows) {
    const auto q = quantity(row[column]);
    if (!q || (unit && *unit != q->second)) numeric = false;
    if (q && !unit) unit = q->second;
    if (numeric) a.x.push_back(q->first);
  }
  if (numeric) {
    a.unit = unit.value_or("");
    return a;
  }
  a.x.clear();
  for (const auto& row : t.rows) {
    auto it = std::find(a.categories.begin(), a.categories.end(), row[column]);
    if (it == a.categories.end()) a.categories.push_back(row[column]), it = a.categories.end() - 1;
    a.x.push_back(double(it - a.categories.begin()));
  }
  return a;
}
}  // namespace

postprocess::Chart rate_chart(const ResultsTable& t, const std::vector<std::string>& labels, std::size_t p) {
  const std::size_t column = 1 + p, status = t.column("status");
  // The melting rate (melted + solid carried out, shared/SCENE.md) and, when results.csv has it,
  // what melted alone: a series of each per combination of the other parameters.
  std::vector<std::pair<std::size_t, std::string>> rates{{t.column("melting_rate_g_per_min"), ""}};
  if (std::find(t.header.begin(), t.header.end(), "melted_rate_g_per_min") != t.header.end())
    rates.emplace_back(t.column("melted_rate_g_per_min"), "melted only");
  const Axis axis = axis_of(t, column);
  postprocess::Chart chart;
  chart.title = "Melting rate against " + labels.at(p);
  chart.x_title = t.header[column] + (axis.unit.empty() ? "" : " [" + axis.unit + "]");
  chart.y_title = "melting rate [g/min]";
  chart.x_labels = axis.categories;
  // One series per combination of the other parameters, in the order the cases come.
  std::map<std::string, std::size_t> series_of;
  for (const auto& [rate, kind] : rates)
    for (std::size_t r = 0; r < t.rows.size(); ++r) {
      const auto& row = t.rows[r];
      if (row[status] != "ok" || rate >= row.size() || row[rate].empty()) continue;
      std::string name;
      for (std::size_t q = 0; q < t.parameters(); ++q)
        if (q != p) name += (name.empty() ? "" : ", ") + labels.at(q) + " " + row[1 + q];
      if (!kind.empty()) name += (name.empty() ? "" : ", ") + kind;
      auto [it, fresh] = series_of.emplace(name, chart.series.size());
      if (fresh) chart.series.push_back({name.empty() ? "melting rate" : name, {}, {}});
      auto& s = chart.series[it->second];
      s.x.push_back(axis.x[r]);
      s.y.push_back(std::strtod(row[rate].c_str(), nullptr));
    }
  for (auto& s : chart.series) {  // left to right, so that the line joins neighbours
    std::vector<std::size_t> order(s.x.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](auto a, auto b) { return s.x[a] < s.x[b]; });
    std::vector<double> x, y;
    for (auto i : order) x.push_back(s.x[i]), y.push_back(s.y[i]);
    s.x = x, s.y = y;
  }
  return chart;
}

std::vector<std::filesystem::path> write_rate_plots(const ResultsTable& table, const std::vector<std::string>& labels,
                                                    const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  std::vector<std::filesystem::path> files;
  for (std::size_t p = 0; p < table.parameters(); ++p) {
    std::string stem = "rate_vs_";
    for (char c : labels.at(p)) stem += std::isalnum((unsigned char)c) || c == '-' || c == '.' ? c : '_';
    files.push_back(dir / (stem + ".png"));
    postprocess::write_chart_png(rate_chart(table, labels, p), files.back());
  }
  return files;
}

}  // namespace meltsim::studies
