// Apparatus geometry against its analytic volumes (the parameters alone) and its own invariants.
#include <meltsim/geometry/analytic.hpp>
#include <meltsim/geometry/builder.hpp>
#include <meltsim/geometry/mesh_check.hpp>
#include <meltsim/geometry/surface_query.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

using namespace meltsim::geometry;

namespace {
constexpr double deg = std::numbers::pi / 180;

ApparatusParams with_grooves(GroovePattern pattern, int count) {
  ApparatusParams p;
  p.ring.grooves = {count, 0.0055, 0.003, pattern, pattern == GroovePattern::helical ? 30 * deg : 0.0};
  return p;
}

void expect_clean(const Part& part) {
  const MeshReport r = check_mesh(part.mesh);
  EXPECT_TRUE(r.closed) << part.name;
  EXPECT_TRUE(r.outward_oriented) << part.name;
  EXPECT_EQ(r.self_intersections, 0u) << part.name;
}

double relative(double measured, double expected) { return std::abs(measured / expected - 1); }

// Built once per pattern: each build costs a second or two.
const GeometryModel& model(GroovePattern pattern) {
  static const GeometryModel smooth = build_apparatus(with_grooves(GroovePattern::none, 0), {true, {}});
  static const GeometryModel axial = build_apparatus(with_grooves(GroovePattern::axial, 17), {false, {}});
  static const GeometryModel helical = build_apparatus(with_grooves(GroovePattern::helical, 17), {false, {}});
  return pattern == GroovePattern::none ? smooth : pattern == GroovePattern::axial ? axial : helical;
}
}  // namespace

TEST(ApparatusGeometry, SmoothRingPrechamberStampVolumes) {
  const auto& m = model(GroovePattern::none);
  const auto p = with_grooves(GroovePattern::none, 0);
  ASSERT_EQ(m.parts.size(), 3u);
  EXPECT_LT(relative(m.find("ring")->mesh.signed_volume(), analytic::ring_volume(p)), 0.01);
  EXPECT_LT(relative(m.find("prechamber")->mesh.signed_volume(), analytic::prechamber_volume(p)), 0.01);
  EXPECT_LT(relative(m.find("stamp")->mesh.signed_volume(), analytic::stamp_volume(p)), 0.01);
  for (const auto& part : m.parts) expect_clean(part);
}

TEST(ApparatusGeometry, SmoothFluidDomainVolume) {
  const auto& m = model(GroovePattern::none);
  ASSERT_TRUE(m.fluid.has_value());
  const double expected = analytic::apparatus_fluid_volume_smooth(with_grooves(GroovePattern::none, 0));
  EXPECT_LT(relative(m.fluid->mesh_volume, expected), 0.01);
  EXPECT_LT(relative(m.fluid->boundary.signed_volume(), expected), 0.01);
  EXPECT_GT(m.fluid->tetrahedra, 1000u);
}

// The grooves' own volume (smooth ring minus grooved ring) is what the groove geometry decides;
// the ring's total would hide a groove error 100 times over.
TEST(ApparatusGeometry, AxialGrooveVolume) {
  const auto p = with_grooves(GroovePattern::axial, 17);
  const double grooves = model(GroovePattern::none).find("ring")->mesh.signed_volume() -
                         model(GroovePattern::axial).find("ring")->mesh.signed_volume();
  const double expected = 17 * analytic::groove_section_area(0.15, p.ring.grooves) * p.ring.width;
  EXPECT_LT(relative(grooves, expected), 0.01) << grooves << " vs " << expected;
  std::printf("axial groove volume: mesh %.6g m3, analytic %.6g m3, difference %.3f %%\n", grooves, expected,
              100 * (grooves / expected - 1));
  EXPECT_LT(relative(model(GroovePattern::axial).find("ring")->mesh.signed_volume(), analytic::ring_volume(p)), 0.01);
  expect_clean(*model(GroovePattern::axial).find("ring"));
}

TEST(ApparatusGeometry, HelicalGrooveVolume) {
  const auto p = with_grooves(GroovePattern::helical, 17);
  const double grooves = model(GroovePattern::none).find("ring")->mesh.signed_volume() -
                         model(GroovePattern::helical).find("ring")->mesh.signed_volume();
  const double expected = 17 * analytic::groove_section_area(0.15, p.ring.grooves) * p.ring.width;
  EXPECT_LT(relative(grooves, expected), 0.01) << grooves << " vs " << expected;
  std::printf("helical groove volume: mesh %.6g m3, analytic %.6g m3, difference %.3f %%\n", grooves, expected,
              100 * (grooves / expected - 1));
  EXPECT_LT(relative(model(GroovePattern::helical).find("ring")->mesh.signed_volume(), analytic::ring_volume(p)), 0.01);
  expect_clean(*model(GroovePattern::helical).find("ring"));
}

TEST(ApparatusGeometry, AnalyticGrooveAreaLimits) {
  // A narrow shallow groove is nearly a width x depth rectangle; a helical one is 1/cos wider.
  GrooveParams g{1, 1e-4, 1e-4, GroovePattern::axial, 0};
  EXPECT_NEAR(analytic::groove_section_area(1.0, g), 1e-8, 1e-11);
  g.pattern = GroovePattern::helical;
  g.helix_angle = 60 * deg;
  EXPECT_NEAR(analytic::groove_section_area(1.0, g), 2e-8, 1e-10);
}

namespace {
// Angles phi (from +z towards +y, as the builder counts them) around the ring axis at axial
// position x and radius r where the point lies outside the ring's material, i.e. in a groove.
std::vector<bool> in_groove(const SurfaceQuery& ring, double x, double r, int samples) {
  std::vector<bool> g(samples);
  for (int i = 0; i < samples; ++i) {
    const double phi = 2 * std::numbers::pi * i / samples;
    g[i] = !ring.inside(Vec3(x, r * std::sin(phi), -0.15 + r * std::cos(phi)));
  }
  return g;
}

int count_runs(const std::vector<bool>& g) {
  int runs = 0;
  for (std::size_t i = 0; i < g.size(); ++i) runs += g[i] && !g[(i + g.size() - 1) % g.size()];
  return runs;
}

// Centre angle of the groove that lies nearest to phi = 0 at axial position x.
double groove_centre(const SurfaceQuery& ring, double x, double r) {
  const int n = 20000;
  const double span = 0.3;  // rad around phi = 0
  double first = 0, last = 0;
  bool found = false;
  for (int i = 0; i <= n; ++i) {
    const double phi = -span + 2 * span * i / n;
    if (!ring.inside(Vec3(x, r * std::sin(phi), -0.15 + r * std::cos(phi)))) {
      if (!found) first = phi;
      last = phi;
      found = true;
    } else if (found) {
      break;
    }
  }
  return 0.5 * (first + last);
}
}  // namespace

TEST(ApparatusGeometry, GrooveCountFoundBySamplingAtMidDepth) {
  for (auto pattern : {GroovePattern::axial, GroovePattern::helical}) {
    const SurfaceQuery ring(model(pattern).find("ring")->mesh);
    for (double x : {-0.01, 0.0, 0.01})
      EXPECT_EQ(count_runs(in_groove(ring, x, 0.15 - 0.0015, 7200)), 17) << int(pattern) << " at x = " << x;
  }
  const SurfaceQuery smooth(model(GroovePattern::none).find("ring")->mesh);
  EXPECT_EQ(count_runs(in_groove(smooth, 0.0, 0.15 - 0.0015, 7200)), 0);
}

TEST(ApparatusGeometry, HelixAngleMeasuredFromTheMesh) {
  const SurfaceQuery ring(model(GroovePattern::helical).find("ring")->mesh);
  const double r = 0.15 - 0.0015, dx = 0.02;
  const double dphi = groove_centre(ring, dx / 2, r) - groove_centre(ring, -dx / 2, r);
  const double lead = dx / dphi;                       // axial advance per radian
  const double measured = std::atan(0.15 / lead) / deg;  // angle to the axis at the outer surface
  EXPECT_NEAR(std::abs(measured), 30.0, 1.0) << measured;
  std::printf("helix angle measured from the mesh: %.3f deg (parameter 30 deg)\n", measured);
  // and the axial grooves do not turn
  const SurfaceQuery axial(model(GroovePattern::axial).find("ring")->mesh);
  EXPECT_NEAR(groove_centre(axial, dx / 2, r) - groove_centre(axial, -dx / 2, r), 0.0, 1e-3);
}

// The smooth ring's outer surface is a cylinder of radius R: inside / signed distance agree with
// r - R within the mesh's chord error (from its longest edge on that surface).
TEST(ApparatusGeometry, QueriesMatchTheCylinderWithinChordError) {
  const auto& mesh = model(GroovePattern::none).find("ring")->mesh;
  const double R = 0.15;
  double longest = 0;
  for (const auto& t : mesh.triangles)
    for (int e = 0; e < 3; ++e) {
      const Vec3 a = mesh.vertices[t[e]], b = mesh.vertices[t[(e + 1) % 3]];
      const auto radius = [&](const Vec3& p) { return std::hypot(p.y(), p.z() + R); };
      if (std::abs(radius(a) - R) < 1e-6 && std::abs(radius(b) - R) < 1e-6) longest = std::max(longest, (a - b).norm());
    }
  const double chord = longest * longest / (8 * R);
  ASSERT_GT(longest, 0);
  const SurfaceQuery ring(mesh);
  int checked = 0;
  for (int i = 0; i < 400; ++i) {
    const double phi = 0.0157 * i, x = -0.015 + 0.03 * ((i * 37) % 100) / 100.0;
    const double r = R + 0.004 * (((i * 53) % 100) / 100.0 - 0.5);  // within 2 mm of the surface
    const Vec3 p(x, r * std::sin(phi), -R + r * std::cos(phi));
    const double expected = r - R;  // nearest surface is the outer cylinder here
    EXPECT_NEAR(ring.signed_distance(p), expected, chord + 1e-12) << "phi " << phi << " r " << r;
    if (std::abs(expected) > chord) {
      EXPECT_EQ(ring.inside(p), expected < 0);
    }
    EXPECT_NEAR(std::hypot(ring.closest_point(p).y(), ring.closest_point(p).z() + R), R, chord + 1e-12);
    ++checked;
  }
  EXPECT_EQ(checked, 400);
  RecordProperty("chord_error_m", std::to_string(chord));
}

// The prechamber and the stamp are flat except where the prechamber's walls follow the ring: their
// planes get coarse triangles (exact at any size), their arcs keep the mesh size. So the gap under a
// wall is the gap all along the arc, within the chord error of the mesh size (a coarse arc, 8 mesh
// sizes a chord, would sag 0.2 mm there and close it), and the stamp is a few hundred triangles.
TEST(ApparatusGeometry, FlatPartsAreCoarseAndTheWallsStillFollowTheRing) {
  const auto& m = model(GroovePattern::none);
  const ApparatusParams p = with_grooves(GroovePattern::none, 0);
  const double R = p.ring.diameter / 2, gap = p.prechamber.gap;
  const double chord = p.mesh_size * p.mesh_size / (8 * (R + gap));
  EXPECT_LT(m.find("stamp")->mesh.triangles.size(), 1000u);      // 2 806 at the mesh size everywhere
  EXPECT_LT(m.find("prechamber")->mesh.triangles.size(), 5000u);  // 27 200
  const SurfaceQuery wall(m.find("prechamber")->mesh);
  const double x = p.prechamber.depth / 2 + p.prechamber.wall_thickness / 2;  // under a wall across the ring
  const double half_span = p.prechamber.width / 2 + p.prechamber.wall_thickness - 0.001;
  for (int i = 0; i <= 100; ++i) {
    const double y = -half_span + 2 * half_span * i / 100.0, r = R + gap / 2;
    const double phi = std::asin(y / r);
    const Vec3 q(x, r * std::sin(phi), -R + r * std::cos(phi));
    EXPECT_NEAR(wall.signed_distance(q), gap / 2, chord + 1e-9) << "y " << y;
  }
}
