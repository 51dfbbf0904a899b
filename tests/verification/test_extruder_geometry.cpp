// The single-screw extruder geometry: mesh volumes against the analytic volumes, mesh sanity
// (closed, outward, no self-intersections), the flight pitch measured on the mesh, grooves and the
// hopper opening located by point-in-mesh tests, parameter validation, and the full build's time.
#include <meltsim/geometry/analytic.hpp>
#include <meltsim/geometry/builder.hpp>
#include <meltsim/geometry/mesh_check.hpp>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <sstream>

#include <unistd.h>

namespace mg = meltsim::geometry;
using mg::ExtruderParams;
using mg::Vec3;

namespace {
constexpr double pi = std::numbers::pi;

// The default extruder, shortened for test time.
ExtruderParams short_extruder() {
  ExtruderParams p;
  p.barrel.length = 0.2;
  p.screw.zone_feed = 0.08;
  p.screw.zone_compression = 0.06;
  p.screw.zone_metering = 0.06;
  p.mesh_size = 0.002;
  return p;
}

ExtruderParams with_grooves(mg::GroovePattern pattern, int count, double helix_angle) {
  ExtruderParams p = short_extruder();
  auto& g = p.barrel.grooves;
  g.pattern = pattern;
  g.count = count;
  g.width = 0.003;
  g.depth = 0.002;
  g.helix_angle = helix_angle;
  p.barrel.grooves_length = 0.1;
  return p;
}

struct Built {
  mg::GeometryModel model;
  double wall_seconds = 0, cpu_seconds = 0;
};

Built timed_build(const ExtruderParams& p, const mg::BuildOptions& options = {}) {
  const auto wall = std::chrono::steady_clock::now();
  const std::clock_t cpu = std::clock();
  Built b{mg::build_extruder(p, options)};
  b.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall).count();
  b.cpu_seconds = double(std::clock() - cpu) / CLOCKS_PER_SEC;
  return b;
}

struct Case {
  std::string name;
  ExtruderParams params;
  Built built;
};

Case build_case(const std::string& name, const ExtruderParams& p, const mg::BuildOptions& o = {}) {
  Case c{name, p, timed_build(p, o)};
  const auto& f = c.built.model.fluid;
  std::printf("[%s] build %.2f s wall, %.2f s cpu; fluid %zu tetrahedra, %zu nodes\n", name.c_str(),
              c.built.wall_seconds, c.built.cpu_seconds, f ? f->tetrahedra : 0, f ? f->nodes : 0);
  return c;
}

// Point-in-mesh by ray parity, for rays in a plane x = const (triangles binned by x).
class Inside {
 public:
  explicit Inside(const mg::TriangleMesh& m) : m_(m), box_(m.bounds()) {
    bins_.resize(static_cast<std::size_t>((box_.hi.x() - box_.lo.x()) / bin_) + 1);
    for (std::size_t t = 0; t < m.triangles.size(); ++t) {
      double lo = 1e300, hi = -1e300;
      for (auto v : m.triangles[t]) lo = std::min(lo, m.vertices[v].x()), hi = std::max(hi, m.vertices[v].x());
      for (std::size_t b = bin(lo); b <= bin(hi); ++b) bins_[b].push_back(t);
    }
  }
  // `direction` must have no x component.
  bool operator()(const Vec3& p, const Vec3& direction) const {
    if (p.x() < box_.lo.x() || p.x() > box_.hi.x()) return false;
    int crossings = 0;
    for (auto t : bins_[bin(p.x())]) {
      const auto& f = m_.triangles[t];
      const Vec3 &a = m_.vertices[f[0]], &b = m_.vertices[f[1]], &c = m_.vertices[f[2]];
      // Moller-Trumbore
      const Vec3 e1 = b - a, e2 = c - a, h = direction.cross(e2);
      const double det = e1.dot(h);
      if (std::abs(det) < 1e-30) continue;
      const Vec3 s = p - a;
      const double u = s.dot(h) / det;
      if (u < 0 || u > 1) continue;
      const Vec3 q = s.cross(e1);
      const double v = direction.dot(q) / det;
      if (v < 0 || u + v > 1) continue;
      if (e2.dot(q) / det > 0) ++crossings;
    }
    return crossings % 2 == 1;
  }

 private:
  std::size_t bin(double x) const {
    const auto b = static_cast<long>((x - box_.lo.x()) / bin_);
    return static_cast<std::size_t>(std::clamp(b, 0L, static_cast<long>(bins_.size()) - 1));
  }
  const mg::TriangleMesh& m_;
  mg::Aabb box_;
  double bin_ = 0.001;
  std::vector<std::vector<std::size_t>> bins_;
};

Vec3 radial(double phi) { return {0, std::cos(phi), std::sin(phi)}; }
Vec3 at(double x, double r, double phi) { return {x, r * std::cos(phi), r * std::sin(phi)}; }

double rel(double a, double b) { return a / b - 1; }

void expect_volumes(const Case& c) {
  const auto& m = c.built.model;
  const char* name = c.name.c_str();
  for (const char* part : {"barrel", "screw"}) {
    const auto* p = m.find(part);
    ASSERT_NE(p, nullptr) << part;
    const double v = mg::check_mesh(p->mesh).volume;
    std::printf("[%s] %s: mesh %.6e m^3, analytic %.6e m^3, error %+.3f %%\n", name, part, v,
                p->analytic_volume, 100 * rel(v, p->analytic_volume));
    EXPECT_NEAR(rel(v, p->analytic_volume), 0, 0.01) << part;
  }
  ASSERT_TRUE(m.fluid.has_value());
  const auto& f = *m.fluid;
  EXPECT_DOUBLE_EQ(f.analytic_volume, mg::analytic::screw_channel_volume(c.params));
  std::printf("[%s] fluid: tetrahedra %.6e m^3, analytic %.6e m^3, error %+.3f %%\n", name, f.mesh_volume,
              f.analytic_volume, 100 * rel(f.mesh_volume, f.analytic_volume));
  EXPECT_NEAR(rel(f.mesh_volume, f.analytic_volume), 0, 0.02);
  // The fluid's boundary encloses its tetrahedra.
  EXPECT_NEAR(rel(mg::check_mesh(f.boundary).volume, f.mesh_volume), 0, 1e-6);
}

void expect_clean_meshes(const Case& c) {
  const auto& m = c.built.model;
  auto check = [&](const std::string& what, const mg::TriangleMesh& mesh) {
    const auto r = mg::check_mesh(mesh);
    EXPECT_TRUE(r.closed) << what;
    EXPECT_TRUE(r.outward_oriented) << what;
    EXPECT_EQ(r.self_intersections, 0u) << what;
    std::printf("[%s] %s: %zu triangles, closed %d, outward %d, %zu self-intersections\n", c.name.c_str(),
                what.c_str(), r.triangles, r.closed, r.outward_oriented, r.self_intersections);
  };
  for (const auto& p : m.parts) check(p.name, p.mesh);
  ASSERT_TRUE(m.fluid.has_value());
  check("fluid boundary", m.fluid->boundary);
}

// Walks along x at mid metering channel depth and fixed angle: the flights are where the points
// are inside the screw; consecutive flight crossings are pitch / flights apart.
void expect_pitch(const Case& c) {
  const auto& p = c.params;
  const auto& s = p.screw;
  const Inside inside(c.built.model.find("screw")->mesh);
  const double r = p.barrel.diameter / 2 - s.clearance - s.channel_depth_metering / 2, phi = 0.7;
  const double dx = 2e-5, L = s.length();
  std::vector<double> centres;
  double start = -1;
  bool was_in = inside(at(0, r, phi), radial(phi));
  for (double x = dx; x < L; x += dx) {
    const bool in = inside(at(x, r, phi), radial(phi));
    if (in && !was_in) start = x;
    if (!in && was_in && start > 0) centres.push_back(0.5 * (start + x));
    was_in = in;
  }
  ASSERT_GE(centres.size(), 3u);
  const double spacing = (centres.back() - centres.front()) / (centres.size() - 1);
  const double pitch = spacing * s.flights;
  std::printf("[%s] %zu flight crossings, measured pitch %.4f mm (parameter %.4f mm, error %+.3f %%)\n",
              c.name.c_str(), centres.size(), pitch * 1e3, s.pitch * 1e3, 100 * rel(pitch, s.pitch));
  EXPECT_NEAR(rel(pitch, s.pitch), 0, 0.01);
  for (std::size_t i = 1; i < centres.size(); ++i)
    EXPECT_NEAR(centres[i] - centres[i - 1], s.pitch / s.flights, 0.01 * s.pitch) << "crossing " << i;
  EXPECT_NEAR(double(centres.size()), L / spacing, 1.5);
}
}  // namespace

TEST(ExtruderGeometry, AnalyticGrooveAreaLimits) {
  mg::GrooveParams g{8, 0.003, 0.002, mg::GroovePattern::axial, 0};
  const double R = 0.015;
  // Axial slot: ∫ (R + d - sqrt(R^2 - v^2)) dv over |v| < w/2.
  const double h = g.width / 2;
  const double slot = g.width * (R + g.depth) - (h * std::sqrt(R * R - h * h) + R * R * std::asin(h / R));
  EXPECT_NEAR(mg::analytic::bore_groove_section_area(R, g), slot, 1e-15);
  g.pattern = mg::GroovePattern::helical;
  g.helix_angle = 1e-6;  // the helical sweep tends to the slot
  EXPECT_NEAR(mg::analytic::bore_groove_section_area(R, g), slot, 1e-6 * slot);
  g.helix_angle = 30 * pi / 180;  // roughly width x depth / cos(angle), a bit more at the outside
  const double approx = g.width * g.depth / std::cos(g.helix_angle);
  EXPECT_NEAR(mg::analytic::bore_groove_section_area(R, g) / approx, 1, 0.1);
  g.count = 0;
  EXPECT_EQ(mg::analytic::bore_groove_section_area(R, g), 0);
}

TEST(ExtruderGeometry, SingleFlight) {
  const auto msh = std::filesystem::temp_directory_path() / ("extruder_fluid_" + std::to_string(::getpid()) + ".msh");
  mg::BuildOptions o;
  o.fluid_msh = msh;
  const Case c = build_case("single flight", short_extruder(), o);
  expect_volumes(c);
  expect_clean_meshes(c);
  expect_pitch(c);

  // Extents: the screw over [0, screw length] up to the tip radius, the barrel over its length.
  const auto& p = c.params;
  const auto& m = c.built.model;
  const double R = p.barrel.diameter / 2, Ro = R + p.barrel.wall_thickness, Rt = R - p.screw.clearance;
  auto r_max = [](const mg::TriangleMesh& mesh) {
    double r = 0;
    for (const auto& v : mesh.vertices) r = std::max(r, std::hypot(v.y(), v.z()));
    return r;
  };
  const auto screw = m.find("screw")->mesh.bounds(), barrel = m.find("barrel")->mesh.bounds();
  EXPECT_NEAR(screw.lo.x(), 0, 1e-9);
  EXPECT_NEAR(screw.hi.x(), p.screw.length(), 1e-9);
  EXPECT_NEAR(r_max(m.find("screw")->mesh), Rt, 1e-7);
  EXPECT_NEAR(barrel.lo.x(), 0, 1e-9);
  EXPECT_NEAR(barrel.hi.x(), p.barrel.length, 1e-9);
  EXPECT_NEAR(r_max(m.find("barrel")->mesh), Ro, 1e-7);

  // The hopper opening goes through the wall at the top only.
  const Inside in_barrel(m.find("barrel")->mesh);
  const double r = R + p.barrel.wall_thickness / 2, x = p.hopper.position + p.hopper.length / 2;
  const double up = pi / 2 + 0.01, down = -pi / 2 + 0.01;
  EXPECT_FALSE(in_barrel(at(x, r, up), radial(up))) << "the opening";
  EXPECT_TRUE(in_barrel(at(x, r, down), radial(down))) << "the wall opposite the opening";
  EXPECT_TRUE(in_barrel(at(p.hopper.position + p.hopper.length + 0.005, r, up), radial(up))) << "past the opening";
  EXPECT_FALSE(in_barrel(at(x, 0.9 * R, down), radial(down))) << "the bore";

  // The fluid mesh file with its physical groups.
  std::ifstream in(msh);
  ASSERT_TRUE(in.good()) << msh;
  std::stringstream text;
  text << in.rdbuf();
  in.close();
  std::filesystem::remove(msh);
  const std::string s = text.str();
  EXPECT_EQ(s.rfind("$MeshFormat\n4.1", 0), 0u);
  for (const char* group : {"\"fluid\"", "\"inlet\"", "\"outlet\"", "\"barrel\"", "\"screw\""})
    EXPECT_NE(s.find(group), std::string::npos) << group;
}

TEST(ExtruderGeometry, TwoFlights) {
  auto p = short_extruder();
  p.screw.flights = 2;
  const Case c = build_case("two flights", p);
  expect_volumes(c);
  expect_clean_meshes(c);
  expect_pitch(c);
}

TEST(ExtruderGeometry, EightAxialGrooves) {
  const Case c = build_case("8 axial grooves", with_grooves(mg::GroovePattern::axial, 8, 0));
  expect_volumes(c);
  expect_clean_meshes(c);
  const auto& p = c.params;
  const auto& m = c.built.model;
  const Inside barrel(m.find("barrel")->mesh), fluid(m.fluid->boundary);
  const auto& g = p.barrel.grooves;
  const double R = p.barrel.diameter / 2, r = R + g.depth / 2;
  for (int k = 0; k < g.count; ++k) {
    // In groove k (downstream of the hopper opening), slightly off its centre line.
    const double phi = 2 * pi * k / g.count + 0.2 * g.width / R, x = 0.07;
    EXPECT_FALSE(barrel(at(x, r, phi), radial(phi))) << "groove " << k;
    EXPECT_TRUE(fluid(at(x, r, phi), radial(phi))) << "groove " << k;
    EXPECT_TRUE(barrel(at(p.barrel.grooves_length + 0.005, r, phi), radial(phi))) << "past groove " << k;
    const double between = phi + pi / g.count;
    EXPECT_TRUE(barrel(at(x, r, between), radial(between))) << "between grooves " << k;
  }
}

TEST(ExtruderGeometry, SixHelicalGrooves) {
  const Case c = build_case("6 helical grooves", with_grooves(mg::GroovePattern::helical, 6, 30 * pi / 180));
  expect_volumes(c);
  expect_clean_meshes(c);
}

TEST(ExtruderGeometry, NoFluidDomainWhenNotAsked) {
  auto p = short_extruder();
  p.barrel.length = p.screw.length();
  mg::BuildOptions o;
  o.fluid_domain = false;
  const auto m = mg::build_extruder(p, o);
  EXPECT_FALSE(m.fluid.has_value());
  EXPECT_EQ(m.parts.size(), 2u);
}

TEST(ExtruderGeometry, DefaultParametersAreValid) {
  EXPECT_NO_THROW(mg::validate(ExtruderParams{}));
  EXPECT_NO_THROW(mg::validate(short_extruder()));
  EXPECT_NO_THROW(mg::validate(with_grooves(mg::GroovePattern::helical, 6, 30 * pi / 180)));
}

TEST(ExtruderGeometry, ValidationNamesTheKey) {
  auto expect_key = [](const std::string& key, const std::function<void(ExtruderParams&)>& change) {
    ExtruderParams p = with_grooves(mg::GroovePattern::axial, 8, 0);
    change(p);
    EXPECT_THROW(mg::validate(p), mg::ParameterError) << key;
    try {
      mg::validate(p);
    } catch (const mg::ParameterError& e) {
      EXPECT_EQ(e.key, key) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    }
  };
  // Sizes <= 0
  expect_key("barrel.diameter", [](auto& p) { p.barrel.diameter = 0; });
  expect_key("barrel.length", [](auto& p) { p.barrel.length = -1; });
  expect_key("barrel.wall_thickness", [](auto& p) { p.barrel.wall_thickness = 0; });
  expect_key("screw.pitch", [](auto& p) { p.screw.pitch = 0; });
  expect_key("screw.flight_width", [](auto& p) { p.screw.flight_width = 0; });
  expect_key("screw.clearance", [](auto& p) { p.screw.clearance = 0; });
  expect_key("screw.channel_depth.feed", [](auto& p) { p.screw.channel_depth_feed = 0; });
  expect_key("screw.channel_depth.metering", [](auto& p) { p.screw.channel_depth_metering = -0.001; });
  expect_key("screw.zones.feed", [](auto& p) { p.screw.zone_feed = 0; });
  expect_key("screw.zones.compression", [](auto& p) { p.screw.zone_compression = 0; });
  expect_key("screw.zones.metering", [](auto& p) { p.screw.zone_metering = 0; });
  expect_key("hopper.length", [](auto& p) { p.hopper.length = 0; });
  expect_key("hopper.width", [](auto& p) { p.hopper.width = 0; });
  expect_key("mesh.size", [](auto& p) { p.mesh_size = 0; });
  expect_key("barrel.grooves.depth", [](auto& p) { p.barrel.grooves.depth = 0; });
  expect_key("barrel.grooves.width", [](auto& p) { p.barrel.grooves.width = -0.001; });
  expect_key("barrel.grooves.length", [](auto& p) { p.barrel.grooves_length = 0; });
  // Relations
  expect_key("screw.clearance", [](auto& p) { p.screw.clearance = p.screw.channel_depth_metering; });
  expect_key("screw.channel_depth.feed", [](auto& p) { p.screw.channel_depth_feed = p.barrel.diameter / 2; });
  expect_key("screw.channel_depth.metering", [](auto& p) { p.screw.channel_depth_metering = 0.02; });
  expect_key("screw.flight_width", [](auto& p) { p.screw.flight_width = p.screw.pitch; });
  expect_key("screw.flight_width", [](auto& p) {
    p.screw.flights = 10;  // pitch / flights = 3 mm = the flight width
  });
  expect_key("screw.zones", [](auto& p) { p.screw.zone_metering = 0.5; });
  expect_key("screw.flights", [](auto& p) { p.screw.flights = 0; });
  expect_key("barrel.grooves.count", [](auto& p) { p.barrel.grooves.count = -1; });
  expect_key("barrel.grooves.width", [](auto& p) { p.barrel.grooves.count = 32; });  // 96 mm > pi D
  expect_key("barrel.grooves.width", [](auto& p) {
    p.barrel.grooves.pattern = mg::GroovePattern::helical;  // 8 x 3 mm / cos(80 deg) = 138 mm > pi D
    p.barrel.grooves.helix_angle = 80 * pi / 180;
  });
  expect_key("barrel.grooves.depth", [](auto& p) { p.barrel.grooves.depth = p.barrel.wall_thickness; });
  expect_key("barrel.grooves.length", [](auto& p) { p.barrel.grooves_length = p.barrel.length + 0.001; });
  expect_key("barrel.grooves.helix_angle", [](auto& p) {
    p.barrel.grooves.pattern = mg::GroovePattern::helical;
    p.barrel.grooves.helix_angle = -0.1;
  });
  expect_key("barrel.grooves.helix_angle", [](auto& p) {
    p.barrel.grooves.pattern = mg::GroovePattern::helical;
    p.barrel.grooves.helix_angle = 81 * pi / 180;
  });
  expect_key("hopper.position", [](auto& p) { p.hopper.position = -0.001; });
  expect_key("hopper.length", [](auto& p) { p.hopper.position = p.barrel.length - 0.01; });
  expect_key("hopper.width", [](auto& p) { p.hopper.width = p.barrel.diameter; });
}

TEST(ExtruderGeometry, ValidationMessage) {
  ExtruderParams p;
  p.screw.channel_depth_metering = 0.0002;
  try {
    mg::validate(p);
    FAIL() << "no error";
  } catch (const mg::ParameterError& e) {
    EXPECT_EQ(e.key, "screw.clearance");
    EXPECT_STREQ(e.what(), "the flight clearance (0.3 mm) must be smaller than the metering channel depth (0.2 mm)");
  }
  p = ExtruderParams{};
  p.screw.zone_feed = 0.4;
  EXPECT_THROW(mg::build_extruder(p), mg::ParameterError);  // checked before any gmsh work
}

// The full default extruder (0.6 m, 20 turns) with its fluid domain: must take seconds.
TEST(ExtruderGeometry, FullDefaultBuildTime) {
  const ExtruderParams p;
  const Built b = timed_build(p);
  const auto& m = b.model;
  ASSERT_TRUE(m.fluid.has_value());
  std::printf("[full default] build %.2f s wall, %.2f s cpu; fluid %zu tetrahedra, %zu nodes\n", b.wall_seconds,
              b.cpu_seconds, m.fluid->tetrahedra, m.fluid->nodes);
  for (const auto& part : m.parts)
    std::printf("[full default] %s: %zu triangles, mesh %.6e m^3, analytic %.6e m^3, error %+.3f %%\n",
                part.name.c_str(), part.mesh.size(), part.mesh.signed_volume(), part.analytic_volume,
                100 * rel(part.mesh.signed_volume(), part.analytic_volume));
  std::printf("[full default] fluid: tetrahedra %.6e m^3, analytic %.6e m^3, error %+.3f %%\n", m.fluid->mesh_volume,
              m.fluid->analytic_volume, 100 * rel(m.fluid->mesh_volume, m.fluid->analytic_volume));
  EXPECT_NEAR(rel(m.fluid->mesh_volume, m.fluid->analytic_volume), 0, 0.02);
  EXPECT_LT(b.cpu_seconds, 60.0);
}
