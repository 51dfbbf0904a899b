// SurfaceQuery and VoxelMask against analytic solids: a tessellated cylinder and sphere.
#include <meltsim/geometry/surface_query.hpp>
#include <meltsim/geometry/voxel_mask.hpp>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <omp.h>

#include <atomic>
#include <bit>
#include <cmath>
#include <functional>
#include <map>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

using namespace meltsim::geometry;
using std::numbers::pi;

namespace {

constexpr double R = 0.05, L = 0.1;  // cylinder along x from x = 0 to L
constexpr int n = 64;
const double chord_error = R * (1 - std::cos(pi / n));  // polygon inscribed in the circle
constexpr double eps = 1e-12;

// Closed, outward oriented: rings at x = 0 and x = L (vertices on the circle) plus cap centres.
TriangleMesh cylinder() {
  TriangleMesh m;
  for (double x : {0.0, L})
    for (int i = 0; i < n; ++i)
      m.vertices.emplace_back(x, R * std::cos(2 * pi * i / n), R * std::sin(2 * pi * i / n));
  m.vertices.emplace_back(0, 0, 0);
  m.vertices.emplace_back(L, 0, 0);
  const std::uint32_t c0 = 2 * n, c1 = 2 * n + 1;
  for (std::uint32_t a = 0; a < n; ++a) {
    const std::uint32_t b = (a + 1) % n;
    m.triangles.push_back({a, b, b + n});
    m.triangles.push_back({a, b + n, a + n});
    m.triangles.push_back({c0, b, a});
    m.triangles.push_back({c1, a + n, b + n});
  }
  return m;
}

double cylinder_sd(const Vec3& p) {
  const double dx = std::abs(p.x() - L / 2) - L / 2, dr = std::hypot(p.y(), p.z()) - R;
  return std::min(std::max(dx, dr), 0.0) + std::hypot(std::max(dx, 0.0), std::max(dr, 0.0));
}

// Icosahedron subdivided `levels` times, vertices projected onto the sphere.
TriangleMesh sphere(const Vec3& centre, double radius, int levels) {
  const double t = (1 + std::sqrt(5.0)) / 2;
  std::vector<Vec3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<std::uint32_t, 3>> f = {
      {0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
      {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
      {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (auto& p : v) p.normalize();
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
    auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      auto [it, added] = mid.try_emplace({std::min(a, b), std::max(a, b)}, std::uint32_t(v.size()));
      if (added) v.push_back((v[a] + v[b]).normalized());
      return it->second;
    };
    std::vector<std::array<std::uint32_t, 3>> g;
    for (auto [a, b, c] : f) {
      const auto ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      g.insert(g.end(), {{a, ab, ca}, {b, bc, ab}, {c, ca, bc}, {ab, bc, ca}});
    }
    f = std::move(g);
  }
  TriangleMesh m;
  for (const auto& p : v) m.vertices.push_back(centre + radius * p);
  m.triangles = std::move(f);
  return m;
}

// How far the inscribed mesh lies inside the sphere at most: the face planes' closest approach
// (an upper bound; it is reached where a face's circumcentre lies inside the face).
double sphere_chord_error(const TriangleMesh& m, const Vec3& centre, double radius) {
  double e = 0;
  for (std::size_t t = 0; t < m.size(); ++t)
    e = std::max(e, radius - std::abs(m.normal(t).dot(m.vertices[m.triangles[t][0]] - centre)));
  return e;
}

// Deterministic on every platform: mt19937's output is specified, unlike the distributions'.
std::vector<Vec3> random_points(const Vec3& lo, const Vec3& hi, int count) {
  std::mt19937 gen(20240611);
  auto u = [&gen] { return std::ldexp(double(gen()), -32); };
  std::vector<Vec3> pts;
  for (int i = 0; i < count; ++i) {
    const double x = u(), y = u(), z = u();
    pts.push_back(lo + (hi - lo).cwiseProduct(Vec3(x, y, z)));
  }
  return pts;
}

bool on_triangle(const TriangleMesh& m, std::size_t t, const Vec3& p) {
  const Vec3 &a = m.vertices[m.triangles[t][0]], &b = m.vertices[m.triangles[t][1]], &c = m.vertices[m.triangles[t][2]];
  if (std::abs(m.normal(t).dot(p - a)) > eps) return false;
  Eigen::Matrix<double, 3, 2> e;
  e << b - a, c - a;
  const Eigen::Vector2d w = (e.transpose() * e).ldlt().solve(e.transpose() * (p - a));
  return w.minCoeff() >= -1e-9 && w.sum() <= 1 + 1e-9;
}

}  // namespace

TEST(SurfaceQuery, CylinderMatchesAnalyticSignedDistance) {
  const TriangleMesh mesh = cylinder();
  ASSERT_NEAR(mesh.signed_volume(), n / 2.0 * R * R * std::sin(2 * pi / n) * L, 1e-15);
  const SurfaceQuery q(mesh);
  int inside = 0;
  for (const Vec3& p : random_points({-0.03, -0.08, -0.08}, {0.13, 0.08, 0.08}, 400)) {
    const double exact = cylinder_sd(p), sd = q.signed_distance(p);
    // The prism lies inside the cylinder and every cylinder point within the chord error of it,
    // so both signed distances differ by at most the chord error, inside and out.
    EXPECT_NEAR(sd, exact, chord_error + eps) << p.transpose();
    if (std::abs(exact) > chord_error) {
      EXPECT_EQ(q.inside(p), exact < 0) << p.transpose();
    }
    EXPECT_EQ(q.inside(p), sd <= 0) << p.transpose();
    inside += q.inside(p);

    const auto [cp, t] = q.closest_point_and_triangle(p);
    EXPECT_EQ(cp, q.closest_point(p));
    EXPECT_LE(std::abs(cylinder_sd(cp)), chord_error + eps) << cp.transpose();
    EXPECT_NEAR((p - cp).norm(), std::abs(sd), eps);
    ASSERT_LT(t, mesh.size());
    EXPECT_TRUE(on_triangle(mesh, t, cp)) << "triangle " << t << " point " << cp.transpose();
  }
  EXPECT_GT(inside, 50);  // the sample covers both sides
  EXPECT_LT(inside, 350);
}

TEST(SurfaceQuery, SphereMatchesAnalyticSignedDistance) {
  const Vec3 c(0.01, -0.02, 0.03);
  const double r = 0.04;
  const TriangleMesh mesh = sphere(c, r, 4);
  ASSERT_GT(mesh.signed_volume(), 0);
  const double e = sphere_chord_error(mesh, c, r);
  ASSERT_LT(e, 2e-3 * r);  // a fine mesh (5120 faces), so the test is sharp
  const SurfaceQuery q(mesh);
  for (const Vec3& p : random_points(c - Vec3::Constant(1.5 * r), c + Vec3::Constant(1.5 * r), 400)) {
    const double exact = (p - c).norm() - r;
    EXPECT_NEAR(q.signed_distance(p), exact, e + eps) << p.transpose();
    if (std::abs(exact) > e) {
      EXPECT_EQ(q.inside(p), exact < 0) << p.transpose();
    }
    const Vec3 cp = q.closest_point(p);
    EXPECT_LE(std::abs((cp - c).norm() - r), e + eps) << cp.transpose();
  }
}

TEST(SurfaceQuery, ConstQueriesAreThreadSafe) {
  const TriangleMesh mesh = sphere(Vec3::Zero(), 1.0, 3);
  const SurfaceQuery q(mesh);
  const auto pts = random_points(Vec3::Constant(-1.5), Vec3::Constant(1.5), 2000);
  std::vector<double> serial(pts.size()), parallel(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) serial[i] = q.signed_distance(pts[i]) + q.closest_point(pts[i]).sum();
#pragma omp parallel for num_threads(2)
  for (std::size_t i = 0; i < pts.size(); ++i) parallel[i] = q.signed_distance(pts[i]) + q.closest_point(pts[i]).sum();
  EXPECT_EQ(serial, parallel);
}

TEST(SurfaceQuery, MovesAndRefusesOpenMeshes) {
  SurfaceQuery a(cylinder());
  SurfaceQuery b = std::move(a);
  EXPECT_TRUE(b.inside(Vec3(L / 2, 0, 0)));
  TriangleMesh open = cylinder();
  open.triangles.pop_back();
  EXPECT_THROW(SurfaceQuery{open}, std::invalid_argument);
}

namespace {
constexpr double ball_r = 0.3;
const Vec3 ball_c = Vec3::Constant(0.5);
Aabb unit_box() {
  Aabb b;
  b.expand(Vec3::Zero());
  b.expand(Vec3::Ones());
  return b;
}
// Sub-cells of edge delta sampled at their centres misclassify only where the sphere crosses them.
// The rigorous bound, the volume of that shell (4 pi r^2 sqrt(3) delta, 1e-2 for r = 0.3,
// delta = 0.005), is useless: the errors alternate in sign and cancel to first order (the midpoint
// rule is exact for a plane). What remains is the curvature term, ~ area * mean curvature * delta^2
// = 4 pi r^2 (2 / r) delta^2; measured errors stay within about half of it for cells 0.01 .. 0.05 and
// 1 .. 8 subsamples, while a lost layer of cells or a wrong cell volume is off by > 1e-2.
double midpoint_tolerance(double r, double delta) { return 8 * pi * r * delta * delta; }

// Builds with `threads` threads and reports how many took part.
VoxelMask mask_with(int threads, const CartesianGrid& grid, const std::function<bool(const Vec3&)>& is_fluid,
                    int subsamples, int* used = nullptr) {
  std::atomic<int> seen{0};
  const int before = omp_get_max_threads();
  omp_set_num_threads(threads);
  VoxelMask m = build_voxel_mask(grid, [&](const Vec3& p) {
    seen.fetch_or(1 << omp_get_thread_num(), std::memory_order_relaxed);
    return is_fluid(p);
  }, subsamples);
  omp_set_num_threads(before);
  if (used) *used = std::popcount(unsigned(seen.load()));
  return m;
}
}  // namespace

TEST(VoxelMask, FluidVolumeOutsideSphere) {
  const CartesianGrid grid = CartesianGrid::covering(unit_box(), 0.02);
  ASSERT_EQ(grid.n, (std::array<int, 3>{50, 50, 50}));  // 1 / 0.02 must not round up to 51
  const auto fluid = [](const Vec3& p) { return (p - ball_c).norm() > ball_r; };
  const int s = 4;
  const VoxelMask mask = build_voxel_mask(grid, fluid, s);
  ASSERT_EQ(mask.fluid_fraction.size(), grid.cells());

  const double exact = 1 - 4.0 / 3.0 * pi * std::pow(ball_r, 3);
  EXPECT_NEAR(mask.fluid_volume(), exact, midpoint_tolerance(ball_r, grid.cell / s));  // 1.9e-4; is 2.3e-5
  EXPECT_EQ(mask.fluid_fraction[grid.index(25, 25, 25)], 0.0f);  // the centre
  EXPECT_EQ(mask.fluid_fraction[grid.index(0, 0, 49)], 1.0f);    // a corner
  for (float f : mask.fluid_fraction) ASSERT_TRUE(f >= 0 && f <= 1);
  EXPECT_EQ(mask.fluid_cells(0.0f), grid.cells());  // the threshold is inclusive
  // Cells at least half fluid: off the fluid volume by at most the cells the sphere crosses.
  const double cut_cells = 4 * pi * ball_r * ball_r * std::sqrt(3.0) * grid.cell / std::pow(grid.cell, 3);
  EXPECT_NEAR(double(mask.fluid_cells()), exact / std::pow(grid.cell, 3), cut_cells);
}

TEST(VoxelMask, SubPointsAtSubCellCentres) {
  const CartesianGrid grid{Vec3(1, 2, 3), 0.4, {1, 1, 1}};
  std::vector<Vec3> seen;
  const VoxelMask mask = mask_with(1, grid, [&](const Vec3& p) {
    seen.push_back(p);
    return p.x() < 1.3;  // three of the four sub-cell columns along x
  }, 4);
  ASSERT_EQ(seen.size(), 64u);
  for (const Vec3& p : seen) {
    const Vec3 u = (p - grid.origin) / 0.1 - Vec3::Constant(0.5);  // sub-cell index, if centred
    EXPECT_LT((u - u.array().round().matrix()).norm(), 1e-9) << p.transpose();
    EXPECT_TRUE(u.minCoeff() > -0.5 && u.maxCoeff() < 3.5) << p.transpose();
  }
  EXPECT_EQ(mask.fluid_fraction[0], 0.75f);
  EXPECT_NEAR(mask.fluid_volume(), 0.75 * 0.064, 1e-15);
}

TEST(VoxelMask, SameResultWithOneAndTwoThreads) {
  const CartesianGrid grid = CartesianGrid::covering(unit_box(), 0.05);
  const TriangleMesh ball = sphere(ball_c, ball_r, 3);
  const SurfaceQuery query(ball);  // the thread-safe predicate of real use
  const auto fluid = [&query](const Vec3& p) { return !query.inside(p); };
  int used1 = 0, used2 = 0;
  const VoxelMask one = mask_with(1, grid, fluid, 2, &used1);
  const VoxelMask two = mask_with(2, grid, fluid, 2, &used2);
  EXPECT_EQ(used1, 1);
  EXPECT_EQ(used2, 2);
  EXPECT_EQ(one.fluid_fraction, two.fluid_fraction);
  EXPECT_NEAR(one.fluid_volume(), 1 - ball.signed_volume(), midpoint_tolerance(ball_r, grid.cell / 2));
}

TEST(VoxelMask, RethrowsPredicateErrors) {
  const CartesianGrid grid = CartesianGrid::covering(unit_box(), 0.1);
  const auto bad = [](const Vec3& p) -> bool {
    if (p.x() > 0.5) throw std::runtime_error("predicate failed");
    return true;
  };
  EXPECT_THROW(mask_with(2, grid, bad, 2), std::runtime_error);
}
