#include "run_folder.hpp"

#include <meltsim/postprocess/render.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <regex>
#include <sstream>

namespace meltsim::postprocess::detail {

const std::vector<double>& Series::column(const std::string& name, const std::filesystem::path& file) const {
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) throw RenderInputError(file.string() + ": no column '" + name + "'");
  return columns[std::size_t(it - names.begin())];
}

Series read_timeseries(const std::filesystem::path& run_dir) {
  const auto file = run_dir / "timeseries.csv";
  std::ifstream in(file);
  if (!in) throw RenderInputError(file.string() + ": not found (is " + run_dir.string() + " a meltsim run folder?)");
  Series s;
  std::string line;
  if (!std::getline(in, line)) throw RenderInputError(file.string() + ": empty");
  std::stringstream header(line);
  for (std::string name; std::getline(header, name, ',');) s.names.push_back(name);
  s.columns.resize(s.names.size());
  for (std::size_t row = 2; std::getline(in, line); ++row) {
    if (line.empty()) continue;
    std::stringstream cells(line);
    std::size_t c = 0;
    for (std::string cell; std::getline(cells, cell, ',') && c < s.names.size(); ++c) {
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      if (end == cell.c_str())
        throw RenderInputError(file.string() + ":" + std::to_string(row) + ": column '" + s.names[c] +
                               "' is not a number: '" + cell + "'");
      s.columns[c].push_back(v);
    }
    if (c != s.names.size())
      throw RenderInputError(file.string() + ":" + std::to_string(row) + ": " + std::to_string(c) + " values, the header has " +
                             std::to_string(s.names.size()));
  }
  if (s.columns.empty() || s.columns[0].empty()) throw RenderInputError(file.string() + ": no rows");
  return s;
}

std::vector<Snapshot> particle_snapshots(const std::filesystem::path& run_dir) {
  const auto dir = run_dir / "vtk";
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const auto name = e.path().filename().string();
    if (name.rfind("particles_", 0) == 0 && e.path().extension() == ".vtp") files.push_back(e.path());
  }
  if (files.empty())
    throw RenderInputError(dir.string() + ": no particles_*.vtp (the run needs output.vtk: true)");
  std::sort(files.begin(), files.end());
  std::vector<Snapshot> out;
  for (const auto& f : files) out.push_back({f, std::numeric_limits<double>::quiet_NaN()});
  std::ifstream pvd(dir / "particles.pvd");
  const std::string text((std::istreambuf_iterator<char>(pvd)), std::istreambuf_iterator<char>());
  const std::regex entry(R"re(timestep="([^"]+)"[^>]*file="([^"]+)")re");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), entry); it != std::sregex_iterator(); ++it) {
    const auto name = std::filesystem::path((*it)[2].str()).filename();
    for (auto& s : out)
      if (s.file.filename() == name) s.time = std::atof((*it)[1].str().c_str());
  }
  return out;
}

namespace {
const char* extension_of(const std::string& kind) { return kind == "parts" ? ".vtm" : kind == "fluid" ? ".vti" : ".vtp"; }
}  // namespace

std::vector<std::filesystem::path> snapshot_files(const std::filesystem::path& run_dir, const std::string& kind) {
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(run_dir / "vtk", ec)) {
    const auto name = e.path().filename().string();
    if (name.rfind(kind + "_", 0) == 0 && e.path().extension() == extension_of(kind)) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::filesystem::path companion(const std::filesystem::path& particle_file, const std::string& kind) {
  std::string name = particle_file.stem().string();  // particles_NNNNN
  name = kind + name.substr(name.find('_')) + extension_of(kind);
  const auto file = particle_file.parent_path() / name;
  return std::filesystem::exists(file) ? file : std::filesystem::path();
}

Snapshot last_particle_snapshot(const std::filesystem::path& run_dir) { return particle_snapshots(run_dir).back(); }

}  // namespace meltsim::postprocess::detail
