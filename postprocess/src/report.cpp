#include <meltsim/postprocess/report.hpp>

#include <meltsim/postprocess/html.hpp>

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace meltsim::postprocess {

namespace {
nlohmann::json read_json(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw RenderInputError(file.string() + ": not found (is " + file.parent_path().string() + " a meltsim run folder?)");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw RenderInputError(file.string() + ": not valid JSON (" + e.what() + ")");
  }
}

std::string number(const nlohmann::json& s, const char* key, const char* format, double scale = 1) {
  if (!s.contains(key) || !s[key].is_number()) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, scale * s[key].get<double>());
  return buf;
}

const char* kCaption[] = {"particles", "Particles at the end of the run, coloured by surface temperature, among the walls.",
                          "sequence", "The bed from the first to the last snapshot, one colour scale.",
                          "molten_mass", "Molten mass over time: the melted share of the initial solid mass, and Eq. 28.",
                          "geometry", "The walls (mesh parts) in their pose at the end of the run.",
                          "melt_fraction", "Melt fraction of the fluid cells in a vertical plane through the bed at the end of the run."};
std::string caption(const std::string& name) {
  for (std::size_t k = 0; k < sizeof kCaption / sizeof kCaption[0]; k += 2)
    if (name == kCaption[k]) return kCaption[k + 1];
  return name;
}
}  // namespace

ReportFiles write_report(const std::filesystem::path& run_dir, const std::filesystem::path& out,
                         const std::string& version, const RenderOptions& images) {
  const auto summary = read_json(run_dir / "summary.json");
  const auto scene = read_json(run_dir / "scene.resolved.json");
  check_render_inputs(run_dir, images);
  std::filesystem::create_directories(out);
  const auto rendered = render_run(run_dir, out / "images", images);

  const std::string name = scene.value("name", run_dir.filename().string());
  const std::string status = summary.value("status", "?");
  // the key numbers: label, value, unit
  std::vector<std::array<std::string, 3>> rows{
      {"status", status + (summary.value("reason", "").empty() ? "" : ": " + summary.value("reason", "")), ""},
      {"simulated time", number(summary, "simulated_time_s", "%.4g"), "s"},
      {"molten mass", number(summary, "molten_mass_percent", "%.4g"),
       "% of the initial solid mass (melted + solid that left the domain)"},
      {"melting rate", number(summary, "melting_rate_g_per_min", "%.4g"), "g/min (melted + solid that left)"},
      {"melted", number(summary, "melted_mass_percent", "%.4g") + " %, " + number(summary, "melted_rate_g_per_min", "%.4g"),
       "g/min over the melting rate's window"},
      {"particles (start / end / lost)",
       number(summary, "particles_initial", "%.0f") + " / " + number(summary, "particles_final", "%.0f") + " / " +
           number(summary, "particles_lost", "%.0f"),
       ""},
      {"solid lost (left the domain, e.g. under the walls)",
       number(summary, "lost_mass_kg", "%.4g", 1e3) + " g, " + number(summary, "lost_rate_g_per_min", "%.4g"),
       "g/min over the melting rate's window"},
      {"energy balance, relative error", number(summary, "energy_balance_relative_error", "%.2g"), ""},
      {"time step", number(summary, "dt_s", "%.3g"), "s"},
      {"wall time", number(summary, "wall_time_s", "%.1f"), "s on " + number(summary, "threads", "%.0f") + " threads"},
      {"throughput", number(summary, "particle_steps_per_s", "%.3g"), "particle-steps/s"},
  };
  if (summary.contains("melting_rate_window_s") && summary["melting_rate_window_s"].size() == 2) {
    char w[80];
    std::snprintf(w, sizeof w, "%.3g - %.3g", summary["melting_rate_window_s"][0].get<double>(),
                  summary["melting_rate_window_s"][1].get<double>());
    const bool steady = summary.value("melting_rate_steady", false);
    const bool melted = summary.contains("melting_onset_s") && summary["melting_onset_s"].is_number();
    rows.insert(rows.begin() + 4, {"melting rate window", w, steady ? "s (steady: its halves agree within 20 %)"
                                                             : melted ? "s (not steady: the rate is still changing)"
                                                                      : "s (nothing melted)"});
  }
  rows.insert(rows.begin() + 3, {"onset of melting", summary.contains("melting_onset_s") && summary["melting_onset_s"].is_number()
                                                         ? number(summary, "melting_onset_s", "%.3g") : "none",
                                 "s (0.1 % of the solid mass molten)"});
  if (summary.contains("heat_by_part") && summary["heat_by_part"].is_object())
    for (const auto& [part, q] : summary["heat_by_part"].items()) {
      char v[80];
      std::snprintf(v, sizeof v, "%.4g / %.4g", q.value("conduction_J", 0.0), q.value("friction_J", 0.0));
      rows.push_back({"heat into the granules from " + part + " (conduction / friction)", v, "J"});
    }
  const std::string scene_text = scene.dump(2);

  ReportFiles files{out / "report.html", out / "report.md"};
  std::ostringstream html, md;
  html << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>meltsim report: " << html_escape(name)
       << "</title>\n<style>body{font-family:sans-serif;max-width:60em;margin:2em auto;color:#222}"
          "table{border-collapse:collapse}td{padding:.2em 1em .2em 0;border-bottom:1px solid #ddd}"
          "img{max-width:100%;border:1px solid #ccc}pre{background:#f6f6f6;padding:1em;overflow:auto;font-size:.8em}"
          "</style></head><body>\n<h1>meltsim report: "
       << html_escape(name) << "</h1>\n<p>Run folder <code>" << html_escape(run_dir.string()) << "</code>, meltsim "
       << html_escape(version) << ".</p>\n<h2>Key numbers</h2>\n<table>\n";
  md << "# meltsim report: " << name << "\n\nRun folder `" << run_dir.string() << "`, meltsim " << version
     << ".\n\n## Key numbers\n\n| | value | unit |\n|---|---|---|\n";
  for (const auto& [label, value, unit] : rows) {
    html << "<tr><td>" << html_escape(label) << "</td><td><b>" << html_escape(value) << "</b></td><td>" << html_escape(unit)
         << "</td></tr>\n";
    md << "| " << label << " | " << value << " | " << unit << " |\n";
  }
  html << "</table>\n<h2>Images</h2>\n";
  md << "\n## Images\n\n";
  for (const auto& im : rendered) {
    html << "<figure><img alt=\"" << im.name << "\" src=\"data:image/png;base64," << base64(read_bytes(im.file))
         << "\"><figcaption>" << html_escape(caption(im.name)) << "</figcaption></figure>\n";
    md << "![" << im.name << "](images/" << im.file.filename().string() << ")\n\n" << caption(im.name) << "\n\n";
  }
  html << "<h2>Scene (as resolved: SI units, defaults filled)</h2>\n<pre>" << html_escape(scene_text) << "</pre>\n</body></html>\n";
  md << "## Scene (as resolved: SI units, defaults filled)\n\n```json\n" << scene_text << "\n```\n";
  for (const auto& [file, text] : {std::pair{files.html, html.str()}, std::pair{files.markdown, md.str()}}) {
    auto tmp = file;
    tmp += ".tmp";
    std::ofstream(tmp, std::ios::binary) << text;
    std::error_code ec;
    std::filesystem::rename(tmp, file, ec);
    if (ec) throw std::runtime_error("cannot write " + file.string() + ": " + ec.message());
  }
  return files;
}

}  // namespace meltsim::postprocess
