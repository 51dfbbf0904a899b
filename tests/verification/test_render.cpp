// meltsim render: off-screen images of a run folder with DISPLAY unset (a private Xvfb), their
// size, content and colours, the chart's axes, and bad input (exit 2, one line).
#include "../support/files.hpp"
#include "../support/run_command.hpp"

#include <meltsim/postprocess/display.hpp>
#include <meltsim/postprocess/render.hpp>
#include <meltsim/postprocess/run_writer.hpp>
#include <meltsim/solver/dem/particles.hpp>
#include <meltsim/studies/plots.hpp>

#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGReader.h>

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;
using namespace meltsim;

namespace {
// A run folder as `meltsim run` leaves it: 40 particles in two blocks side by side along x, the
// left one at 200 degC, the right one at 20 degC; a timeseries of 11 rows. In a folder of the
// test's own: ctest runs the tests of this file side by side.
fs::path synthetic_run() {
  const fs::path dir = meltsim::test::test_folder("meltsim_render") / "run";
  fs::remove_all(dir);
  fs::create_directories(dir / "vtk");
  solver::dem::Particles p;
  p.density = 900;
  for (int side = 0; side < 2; ++side)
    for (int k = 0; k < 20; ++k) {
      const double x = (side ? 6 : -6) * 1e-3 + (k % 3 - 1) * 3.6e-3, y = ((k / 3) % 2) * 3.6e-3, z = (k / 6) * 3.6e-3;
      p.add(x, y, z, 1.75e-3);
      p.temperature.back() = side ? 293.15 : 473.15;
    }
  solver::Snapshot s;
  s.time_s = 2.5;
  s.particles = &p;
  postprocess::write_particles_vtp(dir / "vtk" / "particles_00000.vtp", s);
  std::ofstream(dir / "vtk" / "particles.pvd")
      << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>\n"
         "    <DataSet timestep=\"2.5\" part=\"0\" file=\"particles_00000.vtp\"/>\n  </Collection>\n</VTKFile>\n";
  std::ofstream csv(dir / "timeseries.csv");
  csv << "time_s,particles,molten_mass_percent,zeta_eq28_percent\n";
  for (int k = 0; k <= 10; ++k) csv << 0.25 * k << ",40," << 2.0 * k << "," << 1.9 * k << "\n";
  return dir;
}

struct Pixels {
  int width = 0, height = 0;
  double variance = 0;      // of the grey level, over all pixels
  double warmth[2] = {0, 0};  // mean (red - blue) of the coloured pixels in the left and right half
};

Pixels read_png(const fs::path& file) {
  vtkNew<vtkPNGReader> png;
  png->SetFileName(file.string().c_str());
  png->Update();
  vtkImageData* im = png->GetOutput();
  Pixels px;
  int dims[3];
  im->GetDimensions(dims);
  px.width = dims[0], px.height = dims[1];
  const int comps = im->GetNumberOfScalarComponents();
  double sum = 0, sum2 = 0, warm[2] = {0, 0}, count[2] = {0, 0};
  for (int j = 0; j < dims[1]; ++j)
    for (int i = 0; i < dims[0]; ++i) {
      const auto* c = static_cast<unsigned char*>(im->GetScalarPointer(i, j, 0));
      const double r = c[0], g = comps > 1 ? c[1] : r, b = comps > 2 ? c[2] : r;
      const double grey = (r + g + b) / 3;
      sum += grey, sum2 += grey * grey;
      const bool coloured = std::max({r, g, b}) - std::min({r, g, b}) > 60;  // not white, grey or black
      if (coloured) warm[2 * i >= dims[0]] += r - b, count[2 * i >= dims[0]] += 1;
    }
  const double n = double(dims[0]) * dims[1];
  px.variance = sum2 / n - (sum / n) * (sum / n);
  for (int h = 0; h < 2; ++h) px.warmth[h] = count[h] > 0 ? warm[h] / count[h] : 0;
  return px;
}

std::string decode_base64(const std::string& text) {
  std::string out;
  unsigned value = 0;
  int bits = 0;
  for (char c : text) {
    const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    const char* at = std::strchr(table, c);
    if (c == '=' || !at || !*at) break;
    value = value << 6 | unsigned(at - table), bits += 6;
    if (bits >= 8) bits -= 8, out += char((value >> bits) & 0xff);
  }
  return out;
}

// DISPLAY unset for one test (a private Xvfb), restored after.
struct NoDisplay {
  std::string saved;
  bool had = false;
  NoDisplay() {
    if (const char* d = std::getenv("DISPLAY")) saved = d, had = true;
    ::unsetenv("DISPLAY");
  }
  ~NoDisplay() {
    if (had) ::setenv("DISPLAY", saved.c_str(), 1);
  }
};
}  // namespace

TEST(Render, ParticlesAndChartWithoutADisplay) {
  const fs::path run = synthetic_run(), out = run.parent_path() / "images";
  NoDisplay no_display;
  postprocess::VirtualDisplay display;
  EXPECT_TRUE(display.started());
  postprocess::RenderOptions o;
  o.width = 640, o.height = 480;
  o.azimuth = 0, o.elevation = 0;  // the front view: x to the right, the hot block on the left
  const auto images = postprocess::render_run(run, out, o);
  ASSERT_EQ(images.size(), 3u);
  for (const auto& im : images) {
    const Pixels px = read_png(im.file);
    EXPECT_EQ(px.width, 640) << im.name;
    EXPECT_EQ(px.height, 480) << im.name;
    EXPECT_GT(px.variance, 100.0) << im.name << ": blank";  // a white image with a few marks gives ~10
    std::printf("%s: %.2f s, grey variance %.0f, warmth left %.0f right %.0f\n", im.name.c_str(), im.seconds,
                px.variance, px.warmth[0], px.warmth[1]);
    if (im.name == "particles") {
      // hot particles render warm (red), cold ones cool (blue)
      EXPECT_GT(px.warmth[0], 50.0);
      EXPECT_LT(px.warmth[1], -50.0);
    }
  }
}

TEST(Render, MoltenMassChartHasTitledAxesOverTheData) {
  const fs::path run = synthetic_run();
  NoDisplay no_display;
  postprocess::VirtualDisplay display;
  const auto a = postprocess::molten_mass_axes(run, {});
  EXPECT_EQ(a.x_title, "time [s]");
  EXPECT_EQ(a.y_title, "molten mass [%]");
  EXPECT_EQ(a.series, 2);
  EXPECT_LE(a.x_min, 0.0);
  EXPECT_GE(a.x_max, 2.5);
  EXPECT_LE(a.y_min, 0.0);
  EXPECT_GE(a.y_max, 20.0);
}

TEST(Render, BadInput) {
  const fs::path run = synthetic_run(), empty = run.parent_path() / "empty";
  fs::create_directories(empty);
  auto expect_bad = [](const std::string& args, const std::string& what) {
    const auto r = meltsim::test::run(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
    EXPECT_EQ(r.lines(), 1) << r.output;
    EXPECT_NE(r.output.find(what), std::string::npos) << "expected '" << what << "' in: " << r.output;
  };
  expect_bad("render " + empty.string(), "not a meltsim run folder");
  expect_bad("render " + run.string() + " --image nope",
             "Unknown image 'nope'. Valid: particles, sequence, molten_mass, geometry, melt_fraction");
  expect_bad("render " + run.string() + " --image geometry", "no parts_*.vtm");
  expect_bad("render " + run.string() + " --image melt_fraction", "no fluid_*.vti");
  expect_bad("render " + run.string() + " --size 0x480", "--size");
  expect_bad("render " + run.string() + " --size big", "--size");
  expect_bad("render " + (run / "missing").string(), "no such folder");
}

// output.images: the run renders its images itself, here without a display. Then its report:
// report.html carries every image as PNG data that decodes to the image itself.
TEST(Render, RunWithOutputImagesRendersThemAndItsReport) {
  const fs::path dir = fs::temp_directory_path() / "meltsim_render_images" / "with-images";
  fs::remove_all(dir);
  const fs::path scene = meltsim::test::write_file("meltsim_render_images", "images.json", R"({
    "geometry": {"kind": "box", "size": ["20 mm", "20 mm", "40 mm"], "walls": {"open": ["zmax"]}},
    "particles": {"fill": {"count": 40}, "diameter": "3.5 mm", "temperature": "20 degC"},
    "physics": {"contact": {"youngs_modulus": "1e7 Pa"}, "fluid": {"enabled": false}},
    "numerics": {"settle_time": "0.02 s", "end_time": "0.02 s"},
    "output": {"interval": "0.005 s", "images": true}
  })");
  NoDisplay no_display;
  const auto r = meltsim::test::run("run " + scene.string() + " --out " + dir.string() + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // a box of planes without a fluid: no geometry and no melt_fraction image
  const std::vector<std::string> expected{"particles", "sequence", "molten_mass"};
  EXPECT_EQ(postprocess::available_images(dir), expected);
  EXPECT_FALSE(fs::exists(dir / "images" / "geometry.png"));
  for (const auto& name : expected) {
    const Pixels px = read_png(dir / "images" / (name + ".png"));
    EXPECT_EQ(px.width, 1280) << name;
    EXPECT_EQ(px.height, 960) << name;
    EXPECT_GT(px.variance, 100.0) << name;
  }
  const auto rep = meltsim::test::run("report " + dir.string() + " --out " + (dir / "report").string());
  ASSERT_EQ(rep.exit_code, 0) << rep.output;
  const std::string html = meltsim::test::slurp(dir / "report" / "report.html");
  const std::string md = meltsim::test::slurp(dir / "report" / "report.md");
  EXPECT_NE(html.find("melting rate"), std::string::npos);
  EXPECT_NE(md.find("| melting rate |"), std::string::npos);
  const std::string tag = "data:image/png;base64,";
  int images = 0;
  for (std::size_t at = html.find(tag); at != std::string::npos; at = html.find(tag, at + 1)) {
    const std::size_t from = at + tag.size(), to = html.find('"', from);
    ASSERT_NE(to, std::string::npos);
    const std::string png = decode_base64(html.substr(from, to - from));
    const fs::path file = dir / ("decoded_" + std::to_string(images++) + ".png");
    std::ofstream(file, std::ios::binary) << png;
    const Pixels px = read_png(file);
    EXPECT_EQ(px.width, 1280);
    EXPECT_EQ(px.height, 960);
  }
  EXPECT_EQ(images, int(expected.size()));
  for (const auto& name : expected)
    EXPECT_NE(md.find("](images/" + name + ".png)"), std::string::npos) << name;
  const fs::path empty = dir / "nothing";
  fs::create_directories(empty);
  const auto bad = meltsim::test::run("report " + empty.string());
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_EQ(bad.lines(), 1) << bad.output;
}

namespace {
// Pixels of an image that satisfy `is`, in the columns [from, to) (fractions of the width).
template <class F>
int count_pixels(const fs::path& file, double from, double to, F is) {
  vtkNew<vtkPNGReader> png;
  png->SetFileName(file.string().c_str());
  png->Update();
  vtkImageData* im = png->GetOutput();
  int dims[3];
  im->GetDimensions(dims);
  int n = 0;
  for (int j = 0; j < dims[1]; ++j)
    for (int i = int(from * dims[0]); i < int(to * dims[0]); ++i) {
      const auto* c = static_cast<unsigned char*>(im->GetScalarPointer(i, j, 0));
      n += is(c[0], c[1], c[2]) ? 1 : 0;
    }
  return n;
}
}  // namespace

// A run with mesh parts and a fluid renders the geometry (both parts in their colours) and the
// melt-fraction slice: melt put in the left half of the domain shows red on the left only.
TEST(Render, GeometryAndMeltFractionOfARunWithPartsAndFluid) {
  const fs::path dir = fs::temp_directory_path() / "meltsim_render_parts";
  fs::remove_all(dir);
  const auto scene = meltsim::test::floor_and_paddle_scene(
      dir, R"({"mode": "static", "cell_size": "4 mm", "initial": [{"box": [[-0.02, -0.02, 0.0], [-0.004, 0.02, 0.008]], "alpha_melt": 1}]})");
  const auto r = meltsim::test::run("run " + scene.string() + " --out " + (dir / "out").string() + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<std::string> all{"particles", "sequence", "molten_mass", "geometry", "melt_fraction"};
  EXPECT_EQ(postprocess::available_images(dir / "out"), all);
  NoDisplay no_display;
  postprocess::VirtualDisplay display;
  postprocess::RenderOptions o;
  o.width = 640, o.height = 480;
  o.azimuth = 0, o.elevation = 0;
  o.images = {"geometry", "melt_fraction"};
  const auto images = postprocess::render_run(dir / "out", dir / "images", o);
  ASSERT_EQ(images.size(), 2u);
  for (const auto& im : images) {
    const Pixels px = read_png(im.file);
    EXPECT_EQ(px.width, 640) << im.name;
    EXPECT_EQ(px.height, 480) << im.name;
    EXPECT_GT(px.variance, 100.0) << im.name << ": blank";
  }
  // the floor grey and the paddle blue (shaded: the hue, not the exact colour)
  const auto greyish = [](int r, int g, int b) { return r > 60 && std::abs(r - b) < 25 && std::abs(g - b) < 25 && r < 235; };
  const auto bluish = [](int r, int g, int b) { return b > r + 40 && b > g + 20; };
  EXPECT_GT(count_pixels(dir / "images" / "geometry.png", 0, 1, greyish), 2000);
  EXPECT_GT(count_pixels(dir / "images" / "geometry.png", 0, 1, bluish), 200);
  // melt (dark red) in the left part of the slice, none right of the centre (the bar is at 86 %)
  const auto red = [](int r, int g, int b) { return r > 110 && g < 90 && b < 90; };
  const int left = count_pixels(dir / "images" / "melt_fraction.png", 0.0, 0.42, red);
  const int right = count_pixels(dir / "images" / "melt_fraction.png", 0.5, 0.84, red);
  std::printf("melt-fraction slice: %d red pixels on the left, %d on the right\n", left, right);
  EXPECT_GT(left, 500);
  EXPECT_EQ(right, 0);
}

// A study's plot of the melting rate against a varied parameter: titled axes with the unit the
// study wrote, one series per combination of the other parameters holding the rates of the cases
// that ran (a failed case left out), and a PNG of the requested size that is not blank.
TEST(Render, StudyRatePlotHasTitledAxesAndTheCases) {
  studies::ResultsTable t;
  t.header = {"case", "geometry.ring.rpm", "geometry.ring.grooves.count", "status", "melting_rate_g_per_min",
              "melting_onset_s", "molten_mass_percent", "wall_time_s"};
  t.rows = {{"rpm-1_grooves-8", "1 rpm", "8", "ok", "1.5", "6", "5", "10"},
            {"rpm-2_grooves-8", "2 rpm", "8", "ok", "2.5", "5", "7", "10"},
            {"rpm-3_grooves-8", "3 rpm", "8", "failed", "", "", "", "3"},
            {"rpm-1_grooves-17", "1 rpm", "17", "ok", "1.8", "6", "6", "10"},
            {"rpm-2_grooves-17", "2 rpm", "17", "ok", "2.9", "5", "8", "10"},
            {"rpm-3_grooves-17", "3 rpm", "17", "ok", "3.7", "4", "9", "10"}};
  const auto chart = studies::rate_chart(t, {"rpm", "grooves"}, 0);
  EXPECT_EQ(chart.x_title, "geometry.ring.rpm [rpm]");
  EXPECT_EQ(chart.y_title, "melting rate [g/min]");
  ASSERT_EQ(chart.series.size(), 2u);  // 8 and 17 grooves
  std::size_t points = 0;
  for (const auto& s : chart.series) {
    points += s.x.size();
    for (std::size_t i = 0; i < s.x.size(); ++i) EXPECT_TRUE(s.x[i] >= 1 && s.x[i] <= 3) << s.name;
  }
  EXPECT_EQ(points, 5u);  // the failed case has no rate
  // With what melted alone (results.csv of this meltsim): a second series per combination.
  auto with_melted = t;
  with_melted.header.insert(with_melted.header.end(), {"melted_rate_g_per_min", "lost_rate_g_per_min"});
  for (auto& row : with_melted.rows)
    row.insert(row.end(), {row[4].empty() ? "" : std::to_string(std::stod(row[4]) / 2), ""});
  const auto both = studies::rate_chart(with_melted, {"rpm", "grooves"}, 0);
  ASSERT_EQ(both.series.size(), 4u);
  EXPECT_EQ(both.series[2].name, "grooves 8, melted only");
  ASSERT_EQ(both.series[2].y.size(), 2u);
  EXPECT_DOUBLE_EQ(both.series[2].y[1], 1.25);  // 2 rpm, 8 grooves: half of 2.5
  const fs::path file = fs::temp_directory_path() / "meltsim_render_study" / "rate_vs_rpm.png";
  fs::create_directories(file.parent_path());
  NoDisplay no_display;
  postprocess::VirtualDisplay display;
  auto sized = chart;
  sized.width = 640, sized.height = 480;
  postprocess::write_chart_png(sized, file);
  const Pixels px = read_png(file);
  EXPECT_EQ(px.width, 640);
  EXPECT_EQ(px.height, 480);
  EXPECT_GT(px.variance, 100.0);
}
