// `meltsim geometry` end to end on the shipped scenes: files, checks, timing, repeatability.
#include "../support/run_command.hpp"

#include <meltsim/geometry/mesh_check.hpp>
#include <meltsim/geometry/stl.hpp>

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

using meltsim::test::run;
using meltsim::test::source;
namespace fs = std::filesystem;

namespace {
std::string slurp(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs the geometry command, prints its wall time, returns the output folder.
fs::path generate(const std::string& scene, const std::string& tag, const std::string& extra = "") {
  const fs::path out = fs::temp_directory_path() / ("meltsim_geometry_" + tag);
  fs::remove_all(out);
  const auto start = std::chrono::steady_clock::now();
  const auto r = run("geometry " + source(scene) + " --out " + out.string() + " " + extra);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(r.exit_code, 0) << r.output;
  std::printf("meltsim geometry %s (%s): %.2f s\n", scene.c_str(), tag.c_str(), s);
  return out;
}

// grid_tolerance: how far the Cartesian grid's fluid volume may be from the tetrahedra's; it
// depends on how well the cells resolve the region (4 mm cells in a 1.5-4.5 mm screw channel:
// not well).
void expect_report_clean(const fs::path& out, std::size_t parts, double grid_tolerance) {
  const auto report = nlohmann::json::parse(slurp(out / "geometry.json"));
  ASSERT_EQ(report["parts"].size(), parts);
  for (const auto& p : report["parts"]) {
    SCOPED_TRACE(p["name"].get<std::string>());
    EXPECT_TRUE(p["closed"].get<bool>());
    EXPECT_TRUE(p["outward_oriented"].get<bool>());
    EXPECT_EQ(p["self_intersections"].get<int>(), 0);
    // the STL on disk is the mesh that was checked
    const auto mesh = meltsim::geometry::read_stl(out / p["file"].get<std::string>());
    EXPECT_EQ(mesh.size(), p["triangles"].get<std::size_t>());
    const auto check = meltsim::geometry::check_mesh(mesh);
    EXPECT_TRUE(check.closed && check.outward_oriented);
    EXPECT_NEAR(check.volume, p["volume_mesh_m3"].get<double>(), 1e-6 * check.volume);  // float32 STL
  }
  ASSERT_TRUE(report.contains("fluid"));
  EXPECT_GT(report["fluid"]["tetrahedra"].get<int>(), 1000);
  EXPECT_NEAR(report["fluid"]["grid"]["fluid_volume_m3"].get<double>() / report["fluid"]["volume_mesh_m3"].get<double>(),
              1.0, grid_tolerance);
  for (const char* f : {"geometry.vtp", "fluid.msh"}) EXPECT_TRUE(fs::exists(out / f)) << f;
}

void expect_identical_folders(const fs::path& a, const fs::path& b) {
  std::size_t files = 0;
  for (const auto& entry : fs::directory_iterator(a)) {
    const auto name = entry.path().filename();
    ASSERT_TRUE(fs::exists(b / name)) << name;
    EXPECT_TRUE(slurp(entry.path()) == slurp(b / name)) << name << " differs between runs";
    ++files;
  }
  EXPECT_GE(files, 5u);
}
}  // namespace

TEST(GeometryCommand, DefaultApparatusIsCleanAndRepeatable) {
  const auto a = generate("examples/scenes/apparatus.json", "apparatus_a");
  const auto b = generate("examples/scenes/apparatus.json", "apparatus_b");
  expect_report_clean(a, 3, 0.02);
  expect_identical_folders(a, b);
}

TEST(GeometryCommand, DefaultScrewIsCleanAndRepeatable) {
  const auto a = generate("examples/scenes/screw.json", "screw_a");
  const auto b = generate("examples/scenes/screw.json", "screw_b");
  expect_report_clean(a, 2, 0.10);
  expect_identical_folders(a, b);
}

TEST(GeometryCommand, AsciiStlAndUserStlScene) {
  const auto out = generate("examples/scenes/apparatus.json", "ascii", "--format ascii --set geometry.ring.grooves.count=0");
  EXPECT_EQ(slurp(out / "stamp.stl").rfind("solid", 0), 0u);
  // The written parts read back as an `stl` scene.
  const fs::path scene = out / "user.json";
  std::ofstream(scene) << R"({"geometry": {"kind": "stl", "parts": [{"file": "ring.stl"}, {"file": "stamp.stl", "name": "plate"}]}})";
  const auto r = run("check " + scene.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  std::ofstream(out / "open.stl") << "solid o\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid o\n";
  std::ofstream(scene) << R"({"geometry": {"kind": "stl", "parts": [{"file": "open.stl"}]}})";
  const auto bad = run("geometry " + scene.string() + " --out " + (out / "x").string());
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("geometry.parts[0].file"), std::string::npos) << bad.output;
  EXPECT_NE(bad.output.find("not a closed mesh"), std::string::npos) << bad.output;
}
