// The exact surfaces (the grooved ring, the stamp, the prechamber) against gmsh's triangulations of the same parts, touched
// through MeshWall: an independent reference (OpenCASCADE's sweep, meshed at 0.4 mm).
#include <meltsim/geometry/builder.hpp>
#include <meltsim/solver/dem/box_surfaces.hpp>
#include <meltsim/solver/dem/grooved_ring.hpp>
#include <meltsim/solver/dem/mesh_wall.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

using namespace meltsim;
using geometry::GroovePattern;
using geometry::Vec3;
using solver::dem::GroovedRing;
using solver::dem::MeshContact;
using solver::dem::MeshWall;

namespace {
constexpr double deg = std::numbers::pi / 180;
constexpr double kRadius = 0.00175;  // the shipped granule's

// A small ring (80 mm) so that a 0.4 mm mesh stays small, with grooves as the shipped ones'.
geometry::ApparatusParams small_ring(GroovePattern pattern, double helix_angle) {
  geometry::ApparatusParams p;
  p.ring.diameter = 0.080, p.ring.width = 0.020, p.ring.inner_diameter = 0.060;
  p.ring.grooves = {pattern == GroovePattern::none ? 0 : 6, 0.0055, 0.003, pattern, helix_angle};
  p.prechamber.width = 0.020, p.prechamber.depth = 0.012, p.prechamber.height = 0.030;
  p.stamp.position = 0.025;
  p.mesh_size = 0.0004;
  return p;
}

struct Compared {
  int spheres = 0, touching = 0;
  int mismatched = 0;          // a contact deeper than kSlack on one side with no partner on the other
  int mesh_twins = 0;          // the mesh's second contact where the surface has one (see below)
  double worst_overlap = 0;    // largest |overlap difference| of matched contacts, m
  double worst_normal = 0;     // largest angle between matched normals, rad
  std::size_t exact_contacts = 0;
  int floor = 0, flank = 0, lip = 0, land = 0;  // which features the exact surface reported
};

// Contacts shallower than this may be on one side only: the mesh's facets and its lips' polyline
// depart from the surface by up to ~1e-6 m.
constexpr double kSlack = 5e-6;

// Each sphere's contacts from the exact surface and from the mesh (all its triangles within reach),
// contact by contact (matched by normal). Features are numbered from kFirst.
constexpr std::uint32_t kFirst = 1000000;
template <class Sample>
Compared compare(const geometry::TriangleMesh& mesh, const solver::dem::ExactSurface& surface, int spheres,
                 unsigned seed, Sample sample) {
  const MeshWall wall(mesh, 0.002);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0, 1);
  Compared c;
  std::vector<std::uint32_t> candidates;
  std::vector<MeshContact> from_mesh, exact;
  for (int n = 0; n < spheres; ++n) {
    const Vec3 centre = sample(rng);
    EXPECT_TRUE(surface.covers(centre, kRadius));
    candidates.clear(), from_mesh.clear(), exact.clear();
    wall.candidates(centre, kRadius, candidates);
    wall.contacts(centre, kRadius, candidates, from_mesh);
    surface.contacts(centre, kRadius, exact);
    // Centres deeper inside the solid than half a radius are left out: the mesh looks only at
    // triangles within a radius, and no granule gets there.
    bool deep = false;
    for (const auto* list : {&exact, &from_mesh})
      for (const auto& m : *list) deep = deep || m.overlap > 1.5 * kRadius;
    if (deep) continue;
    ++c.spheres;
    if (!exact.empty() || !from_mesh.empty()) ++c.touching;
    c.exact_contacts += exact.size();
    std::vector<bool> used(from_mesh.size(), false);
    for (const auto& e : exact) {
      const std::uint32_t f = e.triangle - kFirst;
      if (f == 0) ++c.land;
      else (f - 1) % 5 == 0 ? ++c.floor : (f - 1) % 5 <= 2 ? ++c.flank : ++c.lip;
      EXPECT_NEAR(e.normal.norm(), 1, 1e-12);
      // The contact point lies at the depth reported (for a centre outside the solid).
      if (e.overlap < kRadius) EXPECT_NEAR((centre - e.point).norm(), kRadius - e.overlap, 1e-12);
      int best = -1;
      double best_angle = 0.2;
      for (std::size_t m = 0; m < from_mesh.size(); ++m) {
        const double angle = std::acos(std::clamp(from_mesh[m].normal.dot(e.normal), -1.0, 1.0));
        if (!used[m] && angle < best_angle) best = int(m), best_angle = angle;
      }
      if (best < 0) {
        if (e.overlap > kSlack) ++c.mismatched;
        continue;
      }
      used[best] = true;
      c.worst_overlap = std::max(c.worst_overlap, std::abs(from_mesh[best].overlap - e.overlap));
      c.worst_normal = std::max(c.worst_normal, best_angle);
    }
    for (std::size_t m = 0; m < from_mesh.size(); ++m) {
      if (used[m] || from_mesh[m].overlap <= kSlack) continue;
      // A second contact of the mesh where the exact surface has one, at the same depth and nearly
      // the same normal: two facets at a slightly concave crease of the triangulated land or flank.
      bool twin = false;
      for (std::size_t o = 0; o < from_mesh.size(); ++o)
        twin = twin || (o != m && used[o] && from_mesh[o].normal.dot(from_mesh[m].normal) > std::cos(0.05) &&
                        std::abs(from_mesh[o].overlap - from_mesh[m].overlap) < 1e-5);
      twin ? ++c.mesh_twins : ++c.mismatched;
    }
  }
  std::printf("%d spheres, %d touching, %zu exact contacts (the ring's land, floor, flank, lip; a box's by id mod 5: %d, %d, %d, %d), "
              "%d mismatched, %d twin contacts of the mesh, worst overlap difference %.2e m, worst normal angle %.2e rad\n",
              c.spheres, c.touching, c.exact_contacts, c.land, c.floor, c.flank, c.lip, c.mismatched, c.mesh_twins,
              c.worst_overlap, c.worst_normal);
  return c;
}

// Spheres whose centres lie within a radius of the ring's outer surface, grooves included, away from
// its side faces. Features: land, then floor, flank, flank, lip, lip per groove.
Compared compare_ring(GroovePattern pattern, double helix_angle, int spheres, unsigned seed) {
  const auto p = small_ring(pattern, helix_angle);
  const auto model = geometry::build_apparatus(p, {false, {}});
  const double R = p.ring.diameter / 2;
  GroovedRing ring(R, p.ring.width, p.ring.grooves);
  ring.number_features_from(kFirst);
  std::uniform_real_distribution<double> unit(0, 1);
  std::printf("grooved ring (%s): ", pattern == GroovePattern::none    ? "smooth"
                                     : pattern == GroovePattern::axial ? "axial"
                                                                       : "helical");
  return compare(model.find("ring")->mesh, ring, spheres, seed, [&](std::mt19937& rng) {
    const double x = (unit(rng) - 0.5) * (p.ring.width - 2 * kRadius - 1e-4);
    const double theta = 2 * std::numbers::pi * unit(rng);
    const double rho = R - p.ring.grooves.depth - 0.5 * kRadius + (p.ring.grooves.depth + 1.5 * kRadius) * unit(rng);
    return Vec3(x, rho * std::sin(theta), rho * std::cos(theta) - R);
  });
}
}  // namespace

// The mesh's facets depart from the surfaces by up to 0.4^2 / (8 x 40) mm = 0.5 um, its lips are
// polylines: overlaps agree within 10 um (of up to 1.4 mm), normals within a few facet angles.
namespace {
// Every feature of the grooves was touched, and the contacts are the mesh's.
void expect_grooves_as_their_mesh(const Compared& c) {
  EXPECT_GT(c.floor, 100);
  EXPECT_GT(c.flank, 100);
  EXPECT_GT(c.lip, 50);
  EXPECT_GT(c.land, 500);
  EXPECT_LE(c.mismatched, c.spheres / 200);
  EXPECT_LT(c.worst_overlap, 1e-5);
  EXPECT_LT(c.worst_normal, 0.05);
}
}  // namespace

TEST(GroovedRing, HelicalGroovesTouchAsTheirFineMeshDoes) {
  const Compared c = compare_ring(GroovePattern::helical, 30 * deg, 4000, 1);
  EXPECT_GT(c.touching, 2000);
  EXPECT_LT(c.mesh_twins, c.spheres / 50);
  expect_grooves_as_their_mesh(c);
}

TEST(GroovedRing, AxialGroovesTouchAsTheirFineMeshDoes) {
  const Compared c = compare_ring(GroovePattern::axial, 0, 3000, 2);
  EXPECT_EQ(c.mesh_twins, 0);
  expect_grooves_as_their_mesh(c);
}

TEST(GroovedRing, ASmoothRingIsItsCylinder) {
  const Compared c = compare_ring(GroovePattern::none, 0, 2000, 3);
  EXPECT_EQ(c.floor + c.flank + c.lip, 0);
  EXPECT_EQ(c.mismatched, 0);
  EXPECT_LT(c.worst_overlap, 2e-6);
  EXPECT_LT(c.worst_normal, 0.02);
}

TEST(GroovedRing, NearTheSideFacesTheMeshAnswers) {
  const GroovedRing ring(0.15, 0.04, {17, 0.0055, 0.003, GroovePattern::helical, 30 * deg});
  EXPECT_TRUE(ring.covers(Vec3(0.02 - kRadius, 0, 0.001), kRadius));
  EXPECT_FALSE(ring.covers(Vec3(0.02 - kRadius + 1e-6, 0, 0.001), kRadius));
  EXPECT_FALSE(ring.covers(Vec3(-0.0199, 0, 0.001), kRadius));
  EXPECT_EQ(ring.features(), 1u + 5 * 17);
}

// The shipped apparatus' stamp (a box) and prechamber (its inside): planar faces, so the exact
// surfaces and the triangles agree to round-off wherever the exact ones answer.
namespace {
const geometry::GeometryModel& shipped() {
  static const geometry::GeometryModel model = [] {
    geometry::ApparatusParams p;
    p.ring.grooves = {17, 0.0055, 0.003, GroovePattern::helical, 30 * deg};
    return geometry::build_apparatus(p, {false, {}});
  }();
  return model;
}
}  // namespace

TEST(SolidBox, TheStampTouchesAsItsTriangles) {
  const geometry::ApparatusParams p;
  const auto& c = p.prechamber;
  solver::dem::SolidBox stamp(Vec3(-c.depth / 2, -c.width / 2, p.stamp.position),
                              Vec3(c.depth / 2, c.width / 2, p.stamp.position + p.stamp.thickness));
  stamp.number_features_from(kFirst);
  std::uniform_real_distribution<double> unit(0, 1);
  // all round the box, faces, edges and corners, and centres just inside
  const Vec3 lo(-c.depth / 2 - kRadius, -c.width / 2 - kRadius, p.stamp.position - kRadius);
  const Vec3 span(c.depth + 2 * kRadius, c.width + 2 * kRadius, p.stamp.thickness + 2 * kRadius);
  const Compared r = compare(shipped().find("stamp")->mesh, stamp, 4000, 4, [&](std::mt19937& rng) {
    Vec3 x = lo + Vec3(unit(rng), unit(rng), unit(rng)).cwiseProduct(span);
    const int axis = int(3 * unit(rng));  // push it near a face of that axis
    x[axis] = unit(rng) < 0.5 ? lo[axis] + 1.5 * kRadius * unit(rng) : lo[axis] + span[axis] - 1.5 * kRadius * unit(rng);
    return x;
  });
  EXPECT_GT(r.touching, 2000);
  EXPECT_EQ(r.mismatched, 0);
  EXPECT_EQ(r.mesh_twins, 0);
  EXPECT_LT(r.worst_overlap, 1e-12);
  EXPECT_LT(r.worst_normal, 1e-6);
}

TEST(BoxCavity, ThePrechambersInsideTouchesAsItsTriangles) {
  const geometry::ApparatusParams p;
  const auto& c = p.prechamber;
  solver::dem::BoxCavity inside(Vec3::Zero(), c.depth / 2, c.width / 2, c.gap, c.height);
  inside.number_features_from(kFirst);
  std::uniform_real_distribution<double> unit(0, 1);
  const Compared r = compare(shipped().find("prechamber")->mesh, inside, 4000, 5, [&](std::mt19937& rng) {
    // near the walls and into the corners, from just above the lower edges' reach to the rim
    Vec3 x((unit(rng) - 0.5) * c.depth, (unit(rng) - 0.5) * c.width, c.gap + kRadius + (c.height - c.gap - kRadius) * unit(rng));
    const int axis = unit(rng) < 0.5 ? 0 : 1;
    const double half = axis ? c.width / 2 : c.depth / 2;
    x[axis] = (unit(rng) < 0.5 ? -1 : 1) * (half - 1.2 * kRadius * unit(rng));
    return x;
  });
  EXPECT_GT(r.touching, 3000);
  EXPECT_EQ(r.mismatched, 0);
  EXPECT_LT(r.worst_overlap, 1e-12);
  EXPECT_LT(r.worst_normal, 1e-6);
  EXPECT_FALSE(inside.covers(Vec3(0, 0, c.gap + kRadius - 1e-6), kRadius));  // lower edges in reach
  EXPECT_FALSE(inside.covers(Vec3(c.depth / 2 + 1e-6, 0, 0.01), kRadius));   // centre in the wall
}
