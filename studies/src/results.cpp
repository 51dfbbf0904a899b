#include <meltsim/studies/results.hpp>

#include <meltsim/postprocess/geometry_outputs.hpp>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace meltsim::studies {

namespace {
std::string cell(const std::optional<double>& v) {
  if (!v) return "";
  char text[40];
  std::snprintf(text, sizeof text, "%.10g", *v);
  return text;
}

std::string value_cell(const nlohmann::json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

// RFC 4180: quote cells with a comma, a quote or a line break.
std::string csv_quote(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> cells(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') cells.back() += '"', ++i;
    else if (c == '"') quoted = !quoted;
    else if (c == ',' && !quoted) cells.emplace_back();
    else cells.back() += c;
  }
  return cells;
}

const std::vector<std::string> kResultColumns{"status",      "melting_rate_g_per_min", "melting_onset_s",
                                              "molten_mass_percent", "wall_time_s", "melted_rate_g_per_min",
                                              "lost_rate_g_per_min"};
}  // namespace

std::size_t ResultsTable::parameters() const {
  const auto it = std::find(header.begin(), header.end(), "status");
  return it == header.end() ? 0 : std::size_t(it - header.begin()) - 1;
}

std::size_t ResultsTable::column(const std::string& name) const {
  const auto it = std::find(header.begin(), header.end(), name);
  if (it == header.end()) throw StudyError("results.csv: no column '" + name + "'");
  return std::size_t(it - header.begin());
}

std::vector<std::string> results_header(const Study& study) {
  std::vector<std::string> h{"case"};
  for (const auto& p : study.parameters) h.push_back(p.key);
  h.insert(h.end(), kResultColumns.begin(), kResultColumns.end());
  return h;
}

ResultsTable results_table(const Study& study, const std::vector<CaseResult>& results) {
  ResultsTable t{results_header(study), {}};
  for (const auto& c : study.cases) {
    const CaseResult& r = results.at(c.index);
    std::vector<std::string> row{c.name};
    for (const auto& v : c.values) row.push_back(value_cell(v));
    row.insert(row.end(), {r.status, cell(r.melting_rate_g_per_min), cell(r.melting_onset_s),
                           cell(r.molten_mass_percent), cell(r.wall_time_s), cell(r.melted_rate_g_per_min),
                           cell(r.lost_rate_g_per_min)});
    t.rows.push_back(std::move(row));
  }
  return t;
}

void write_results(const ResultsTable& table, const std::filesystem::path& file) {
  std::ostringstream s;
  auto line = [&](const std::vector<std::string>& cells) {
    for (std::size_t i = 0; i < cells.size(); ++i) s << (i ? "," : "") << csv_quote(cells[i]);
    s << "\n";
  };
  line(table.header);
  for (const auto& row : table.rows) line(row);
  postprocess::write_text_atomically(file, s.str());
}

ResultsTable read_results(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw StudyError(file.string() + ": not found (is " + file.parent_path().string() + " a study folder?)");
  ResultsTable t;
  std::string line;
  if (!std::getline(in, line)) throw StudyError(file.string() + ": empty");
  t.header = split_csv_line(line);
  if (t.header.size() < 1 + kResultColumns.size() || t.header[0] != "case" ||
      !std::equal(kResultColumns.begin(), kResultColumns.end(), t.header.end() - long(kResultColumns.size())))
    throw StudyError(file.string() + ": not a study's results.csv (header: " + line + ")");
  for (std::size_t n = 2; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    t.rows.push_back(split_csv_line(line));
    if (t.rows.back().size() != t.header.size())
      throw StudyError(file.string() + ":" + std::to_string(n) + ": " + std::to_string(t.rows.back().size()) +
                       " cells, the header has " + std::to_string(t.header.size()));
  }
  return t;
}

}  // namespace meltsim::studies
