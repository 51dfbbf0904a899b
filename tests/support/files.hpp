#pragma once
// Small file helpers the tests share: read a whole file, write a scene into a test's temp folder.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace meltsim::test {

inline std::string slurp(const std::filesystem::path& f) {
  std::ifstream in(f);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// <temp>/<folder>/<the running test's name>, created: ctest runs a file's tests side by side, so
// two tests writing the same file name must not share a folder.
inline std::filesystem::path test_folder(const std::string& folder) {
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "outside-a-test";
  for (char& c : name)
    if (c == '/') c = '_';
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / folder / name;
  std::filesystem::create_directories(dir);
  return dir;
}

// Writes `text` to <test_folder(folder)>/<name> and returns the path.
inline std::filesystem::path write_file(const std::string& folder, const std::string& name, const std::string& text) {
  const std::filesystem::path dir = test_folder(folder);
  std::ofstream(dir / name) << text;
  return dir / name;
}

// The columns of a CSV file with a header (timeseries.csv, results.csv) by name, as numbers.
inline std::map<std::string, std::vector<double>> read_csv(const std::filesystem::path& file) {
  std::istringstream in(slurp(file));
  std::string line, cell;
  std::getline(in, line);
  std::vector<std::string> names;
  for (std::istringstream h(line); std::getline(h, cell, ',');) names.push_back(cell);
  std::map<std::string, std::vector<double>> out;
  while (std::getline(in, line)) {
    std::istringstream r(line);
    // strtod, not stod: stod throws on a subnormal value (a velocity of 1e-320 m/s is one)
    for (std::size_t c = 0; std::getline(r, cell, ',') && c < names.size(); ++c)
      out[names[c]].push_back(std::strtod(cell.c_str(), nullptr));
  }
  return out;
}

// An ASCII STL of the box [x0, x1] x [y0, y1] x [z0, z1] (metres), outward facing.
inline std::string box_stl(double x0, double y0, double z0, double x1, double y1, double z1) {
  const double v[8][3] = {{x0, y0, z0}, {x1, y0, z0}, {x1, y1, z0}, {x0, y1, z0},
                          {x0, y0, z1}, {x1, y0, z1}, {x1, y1, z1}, {x0, y1, z1}};
  const int t[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                        {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
  std::string s = "solid b\n";
  for (const auto& f : t) {
    s += "facet normal 0 0 0\nouter loop\n";
    for (int k : f) s += "vertex " + std::to_string(v[k][0]) + " " + std::to_string(v[k][1]) + " " + std::to_string(v[k][2]) + "\n";
    s += "endloop\nendfacet\n";
  }
  return s + "endsolid b\n";
}

// A scene of two STL parts written into `dir`: a floor block (40 x 40 x 5 mm, top at z = 0, 200 degC)
// at rest and a paddle (24 x 4 x 6 mm, 150 degC) turning about z at 60 rpm; 40 granules of 3.5 mm
// at 140 degC dropped on them; 0.02 s settling, 0.08 s run, a snapshot every 0.01 s. `fluid` is
// the physics.fluid object. Returns the scene file.
inline std::filesystem::path floor_and_paddle_scene(const std::filesystem::path& dir, const std::string& fluid) {
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "floor.stl") << box_stl(-0.02, -0.02, -0.005, 0.02, 0.02, 0);
  std::ofstream(dir / "paddle.stl") << box_stl(-0.012, -0.002, 0.002, 0.012, 0.002, 0.008);
  std::ofstream(dir / "scene.json") << R"({
    "geometry": {"kind": "stl", "parts": [
        {"file": "floor.stl", "temperature": "200 degC"},
        {"file": "paddle.stl", "temperature": "150 degC", "motion": {"rotate": {"axis": [0, 0, 1], "origin": [0, 0, 0], "rpm": 60}}}],
      "domain": {"box": [[-0.03, -0.03, -0.01], [0.03, 0.03, 0.04]]}},
    "particles": {"fill": {"count": 40, "region": [[-0.012, -0.012, 0.01], [0.012, 0.012, 0.035]]}, "diameter": "3.5 mm",
                  "temperature": "140 degC"},
    "material": {"base": "pp-moplen-rp210g", "latent_heat": "500 J/kg"},
    "physics": {"contact": {"youngs_modulus": "1e7 Pa"}, "fluid": )" + fluid + R"(},
    "numerics": {"settle_time": "0.02 s", "end_time": "0.08 s"},
    "output": {"interval": "0.01 s"}
  })";
  return dir / "scene.json";
}

}  // namespace meltsim::test
