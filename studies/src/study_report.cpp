#include <meltsim/studies/study_report.hpp>

#include <meltsim/postprocess/geometry_outputs.hpp>
#include <meltsim/postprocess/html.hpp>
#include <meltsim/studies/plots.hpp>
#include <meltsim/studies/results.hpp>
#include <meltsim/studies/study.hpp>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace meltsim::studies {

using postprocess::html_escape;

namespace {
// Result numbers for reading (results.csv keeps them all): four significant digits.
std::string shown(const std::string& cell, bool result_column) {
  char* end = nullptr;
  const double v = std::strtod(cell.c_str(), &end);
  if (!result_column || cell.empty() || *end != '\0') return cell;
  char text[40];
  std::snprintf(text, sizeof text, "%.4g", v);
  return text;
}
}  // namespace

bool is_study_folder(const std::filesystem::path& dir) {
  return std::filesystem::exists(dir / "study.resolved.json") && std::filesystem::exists(dir / "results.csv");
}

StudyReportFiles write_study_report(const std::filesystem::path& dir, const std::filesystem::path& out,
                                    const std::string& version) {
  std::ifstream in(dir / "study.resolved.json");
  if (!in) throw StudyError((dir / "study.resolved.json").string() + ": not found (is " + dir.string() + " a study folder?)");
  nlohmann::json record;
  try {
    record = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw StudyError((dir / "study.resolved.json").string() + ": not valid JSON");
  }
  const ResultsTable table = read_results(dir / "results.csv");
  std::vector<std::string> labels;
  for (const auto& p : record.value("parameters", nlohmann::json::array())) labels.push_back(p.value("label", p.value("key", "?")));
  if (labels.size() != table.parameters())
    throw StudyError((dir / "results.csv").string() + ": " + std::to_string(table.parameters()) +
                     " parameter columns, study.resolved.json varies " + std::to_string(labels.size()));
  std::filesystem::create_directories(out);
  const auto plots = write_rate_plots(table, labels, out / "images");

  const std::string name = record.value("name", dir.filename().string());
  std::size_t ok = 0;
  const std::size_t status = table.column("status");
  for (const auto& row : table.rows) ok += row[status] == "ok";
  std::ostringstream html, md;
  html << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>meltsim study: " << html_escape(name)
       << "</title>\n<style>body{font-family:sans-serif;max-width:70em;margin:2em auto;color:#222}"
          "table{border-collapse:collapse}td,th{padding:.2em .8em .2em 0;border-bottom:1px solid #ddd;text-align:left}"
          "img{max-width:100%;border:1px solid #ccc}</style></head><body>\n<h1>meltsim study: "
       << html_escape(name) << "</h1>\n<p>Study folder <code>" << html_escape(dir.string()) << "</code>, study file <code>"
       << html_escape(record.value("study_file", "")) << "</code>, base scene <code>"
       << html_escape(record.value("base_scene", "")) << "</code>, meltsim " << html_escape(version) << ". "
       << table.rows.size() << " cases, " << ok << " ok.</p>\n";
  md << "# meltsim study: " << name << "\n\nStudy folder `" << dir.string() << "`, study file `"
     << record.value("study_file", "") << "`, base scene `" << record.value("base_scene", "") << "`, meltsim " << version
     << ". " << table.rows.size() << " cases, " << ok << " ok.\n\n";
  if (!record.value("set", nlohmann::json::array()).empty()) {
    html << "<p>Every case sets:";
    md << "Every case sets:";
    for (const auto& s : record["set"]) html << " <code>" << html_escape(s.get<std::string>()) << "</code>", md << " `" << s.get<std::string>() << "`";
    html << "</p>\n";
    md << "\n\n";
  }
  const char* legend =
      "Melting rate in g/min, onset of melting in s, molten mass in % of the initial solid mass, wall time in s "
      "(results.csv). Molten mass and melting rate count the solid that left the domain (shared/SCENE.md); "
      "melted_rate_g_per_min is what melted, lost_rate_g_per_min what left as solid.";
  html << "<h2>Results</h2>\n<p>" << legend << "</p>\n<table>\n<tr>";
  md << "## Results\n\n" << legend << "\n\n|";
  for (const auto& h : table.header) html << "<th>" << html_escape(h) << "</th>", md << " " << h << " |";
  html << "</tr>\n";
  md << "\n|";
  for (std::size_t i = 0; i < table.header.size(); ++i) md << "---|";
  md << "\n";
  for (const auto& row : table.rows) {
    html << "<tr>";
    md << "|";
    for (std::size_t k = 0; k < row.size(); ++k) {
      const std::string c = shown(row[k], k > table.parameters());
      html << "<td>" << html_escape(c) << "</td>", md << " " << c << " |";
    }
    html << "</tr>\n";
    md << "\n";
  }
  html << "</table>\n<h2>Melting rate against the parameters</h2>\n";
  md << "\n## Melting rate against the parameters\n\n";
  for (std::size_t p = 0; p < plots.size(); ++p) {
    const std::string caption = "Melting rate against " + table.header[1 + p] + (table.parameters() > 1 ? ", one line per value of the other parameters." : ".");
    html << "<figure><img alt=\"" << html_escape(plots[p].stem().string()) << "\" src=\"data:image/png;base64,"
         << postprocess::base64(postprocess::read_bytes(plots[p])) << "\"><figcaption>" << html_escape(caption)
         << "</figcaption></figure>\n";
    md << "![" << plots[p].stem().string() << "](images/" << plots[p].filename().string() << ")\n\n" << caption << "\n\n";
  }
  html << "</body></html>\n";
  StudyReportFiles files{out / "report.html", out / "report.md"};
  postprocess::write_text_atomically(files.html, html.str());
  postprocess::write_text_atomically(files.markdown, md.str());
  return files;
}

}  // namespace meltsim::studies
