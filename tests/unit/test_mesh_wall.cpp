#include "../support/meshes.hpp"

#include <meltsim/solver/dem/mesh_wall.hpp>
#include <meltsim/solver/dem/walls.hpp>
#include <meltsim/solver/state_archive.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <tuple>

using meltsim::geometry::TriangleMesh;
using meltsim::geometry::Vec3;
using meltsim::solver::dem::MeshWall;
using meltsim::solver::dem::MeshContact;

namespace {

// Axis-aligned box [lo, hi] with every face split into n x n quads (2 triangles each), outward.
TriangleMesh box(const Vec3& lo, const Vec3& hi, int n) {
  TriangleMesh m;
  for (int k = 0; k < 3; ++k)
    for (int side = 0; side < 2; ++side) {
      const int u = (k + 1) % 3, v = (k + 2) % 3;  // e_u x e_v = e_k: counter-clockwise seen from +k
      const auto base = static_cast<std::uint32_t>(m.vertices.size());
      for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
          Vec3 p;
          p[k] = side ? hi[k] : lo[k];
          p[u] = lo[u] + (hi[u] - lo[u]) * i / n;
          p[v] = lo[v] + (hi[v] - lo[v]) * j / n;
          m.vertices.push_back(p);
        }
      const auto id = [&](int i, int j) { return base + static_cast<std::uint32_t>(j * (n + 1) + i); };
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          std::array<std::uint32_t, 3> t1{id(i, j), id(i + 1, j), id(i + 1, j + 1)};
          std::array<std::uint32_t, 3> t2{id(i, j), id(i + 1, j + 1), id(i, j + 1)};
          if (!side) std::swap(t1[1], t1[2]), std::swap(t2[1], t2[2]);
          m.triangles.push_back(t1);
          m.triangles.push_back(t2);
        }
    }
  m.weld(1e-9);
  return m;
}

TriangleMesh cube(int n = 1) { return box(Vec3::Zero(), Vec3::Ones(), n); }

// Unit square in z = 0 facing +z, n x n quads; interior vertices are shared by 6 triangles.
TriangleMesh square(int n) {
  TriangleMesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) m.vertices.emplace_back(double(i) / n, double(j) / n, 0.0);
  const auto id = [&](int i, int j) { return static_cast<std::uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

// Torus (major radius R, minor a), nu x nv quads: a closed, curved, outward mesh.
TriangleMesh torus(double R, double a, int nu, int nv) {
  TriangleMesh m;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = 2 * std::numbers::pi * i / nu, v = 2 * std::numbers::pi * j / nv;
      m.vertices.emplace_back((R + a * std::cos(v)) * std::cos(u), (R + a * std::cos(v)) * std::sin(u),
                              a * std::sin(v));
    }
  const auto id = [&](int i, int j) { return static_cast<std::uint32_t>((i % nu) * nv + (j % nv)); };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

// Latitude-longitude sphere: convex (its quads are planar), with varied dihedral angles and
// vertex valences (nlon at the poles).
TriangleMesh uv_sphere(double radius, int nlat, int nlon) {
  TriangleMesh m;
  m.vertices.emplace_back(0, 0, radius);
  for (int i = 1; i < nlat; ++i)
    for (int j = 0; j < nlon; ++j) {
      const double th = std::numbers::pi * i / nlat, ph = 2 * std::numbers::pi * j / nlon;
      m.vertices.emplace_back(radius * std::sin(th) * std::cos(ph), radius * std::sin(th) * std::sin(ph),
                              radius * std::cos(th));
    }
  m.vertices.emplace_back(0, 0, -radius);
  const auto id = [&](int i, int j) { return static_cast<std::uint32_t>(1 + (i - 1) * nlon + j % nlon); };
  const auto south = static_cast<std::uint32_t>(m.vertices.size() - 1);
  for (int j = 0; j < nlon; ++j) {
    m.triangles.push_back({0, id(1, j), id(1, j + 1)});
    m.triangles.push_back({south, id(nlat - 1, j + 1), id(nlat - 1, j)});
    for (int i = 1; i + 1 < nlat; ++i) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  if (m.signed_volume() < 0) m.flip();
  return m;
}

std::vector<MeshContact> touch(const MeshWall& w, const Vec3& p, double r) {
  std::vector<std::uint32_t> cand;
  w.candidates(p, r, cand);
  std::vector<MeshContact> out;
  const std::size_t n = w.contacts(p, r, cand, out);
  EXPECT_EQ(n, out.size());
  return out;
}

// Independent point-triangle distance: plane projection if inside, else the nearest edge.
double distance(const TriangleMesh& m, std::size_t t, const Vec3& p) {
  const Vec3 &a = m.vertices[m.triangles[t][0]], &b = m.vertices[m.triangles[t][1]],
             &c = m.vertices[m.triangles[t][2]];
  const Vec3 n = (b - a).cross(c - a).normalized();
  const Vec3 q = p - n * n.dot(p - a);
  const bool inside = (b - a).cross(q - a).dot(n) >= 0 && (c - b).cross(q - b).dot(n) >= 0 &&
                      (a - c).cross(q - c).dot(n) >= 0;
  if (inside) return (p - q).norm();
  const auto seg = [&](const Vec3& x, const Vec3& y) {
    const double s = std::clamp((p - x).dot(y - x) / (y - x).squaredNorm(), 0.0, 1.0);
    return (p - x - s * (y - x)).norm();
  };
  return std::min({seg(a, b), seg(b, c), seg(c, a)});
}

void expect_vec(const Vec3& a, const Vec3& b, double tol = 1e-12) {
  EXPECT_LT((a - b).norm(), tol) << "got " << a.transpose() << ", want " << b.transpose();
}

// The same contacts, whatever their order: (feature key, overlap) pairs, keys equal and overlaps
// within tol.
using KeyedOverlaps = std::vector<std::pair<std::uint32_t, double>>;
::testing::AssertionResult same_contacts(KeyedOverlaps a, KeyedOverlaps b, double tol) {
  std::sort(a.begin(), a.end()), std::sort(b.begin(), b.end());
  if (a.size() != b.size())
    return ::testing::AssertionFailure() << a.size() << " contacts expected, " << b.size() << " found";
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a[k].first != b[k].first)
      return ::testing::AssertionFailure() << "feature " << a[k].first << " expected, " << b[k].first << " found";
    if (!(std::abs(a[k].second - b[k].second) <= tol))
      return ::testing::AssertionFailure() << "overlap " << a[k].second << " expected, " << b[k].second << " found";
  }
  return ::testing::AssertionSuccess();
}

// Walks particles past a mesh part (part 0 of `walls`) for `steps` steps: walk(step) moves them,
// the walls' near lists are made again as the DEM makes them (after a neighbour rebuild, here when
// a particle has moved half a skin since the last, or when the moving part asks for it), and every
// step's contacts must be those MeshWall::contacts finds on reference(i, body)'s triangles.
// Counts the contacts and the refreshes.
template <class Walk, class Reference>
::testing::AssertionResult walk_against_the_mesh(meltsim::solver::dem::Walls& walls, meltsim::solver::dem::Particles& p,
                                                 const MeshWall& whole, double skin, double dt, double tol, int steps,
                                                 Walk&& walk, Reference&& reference, long& contacts, long& refreshes) {
  std::vector<meltsim::solver::dem::WallContact> got;
  std::vector<MeshContact> expect;
  std::vector<Vec3> at_refresh(p.size());
  const auto refresh = [&] {
    walls.refresh(p);
    for (std::size_t i = 0; i < p.size(); ++i) at_refresh[i] = Vec3(p.x[i], p.y[i], p.z[i]);
    ++refreshes;
  };
  refresh();
  for (int step = 0; step < steps; ++step) {
    walls.move(dt, {});
    walk(step);
    bool rebuild = walls.needs_refresh();
    for (std::size_t i = 0; i < p.size(); ++i)
      rebuild = rebuild || (Vec3(p.x[i], p.y[i], p.z[i]) - at_refresh[i]).norm() > 0.5 * skin;
    if (rebuild) refresh();
    walls.begin_step(p, 1);
    walls.contacts(p, 0, p.size(), 0, got);
    const auto& motion = walls.part(0).motion;
    std::size_t g = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Vec3 body = motion.to_body(Vec3(p.x[i], p.y[i], p.z[i]));
      expect.clear();
      whole.contacts(body, p.radius[i], reference(i, body), expect);
      KeyedOverlaps a, b;
      for (const auto& e : expect) a.emplace_back(e.triangle, e.overlap);
      for (; g < got.size() && got[g].particle == i; ++g) b.emplace_back(got[g].feature, got[g].overlap);
      if (const auto same = same_contacts(a, b, tol); !same)
        return ::testing::AssertionFailure() << "step " << step << " particle " << i << ": " << same.message();
      contacts += long(a.size());
    }
    if (g != got.size()) return ::testing::AssertionFailure() << "step " << step << ": contacts out of particle order";
  }
  return ::testing::AssertionSuccess();
}
}  // namespace

TEST(MeshWall, RejectsEmptyMeshAndBadBin) {
  EXPECT_THROW(MeshWall(TriangleMesh{}, 0.1), std::invalid_argument);
  EXPECT_THROW(MeshWall(cube(), 0.0), std::invalid_argument);
  const MeshWall w(cube(), 0.25);
  EXPECT_EQ(w.triangles(), 12u);
  expect_vec(w.bounds().lo, Vec3::Zero());
  expect_vec(w.bounds().hi, Vec3::Ones());
}

TEST(MeshWall, FaceInteriorOverlapIsExact) {
  const TriangleMesh m = cube();
  ASSERT_GT(m.signed_volume(), 0);
  const MeshWall w(m, 0.25);
  const auto c = touch(w, Vec3(0.3, 0.6, 1.05), 0.1);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_NEAR(c[0].overlap, 0.05, 1e-15);
  expect_vec(c[0].normal, Vec3::UnitZ(), 1e-15);
  expect_vec(c[0].point, Vec3(0.3, 0.6, 1.0), 1e-15);
  EXPECT_LT(distance(m, c[0].triangle, c[0].point), 1e-15);
}

TEST(MeshWall, SharedEdgeOfCoplanarTrianglesGivesOneContact) {
  const TriangleMesh m = square(4);
  const MeshWall w(m, 0.1);
  // Above a grid line (edge of two quads) and above a quad diagonal.
  for (const Vec3& p : {Vec3(0.5, 0.3, 0.04), Vec3(0.3, 0.3, 0.04), Vec3(0.3 + 1e-13, 0.3, 0.04)}) {
    const auto c = touch(w, p, 0.1);
    ASSERT_EQ(c.size(), 1u) << p.transpose();
    EXPECT_NEAR(c[0].overlap, 0.06, 1e-14);
    expect_vec(c[0].normal, Vec3::UnitZ());
    EXPECT_LT(distance(m, c[0].triangle, c[0].point), 1e-14);
  }
}

TEST(MeshWall, VertexSharedBySixCoplanarTrianglesGivesOneContact) {
  const TriangleMesh m = square(4);
  const std::uint32_t centre = 2 * 5 + 2;  // vertex (0.5, 0.5)
  ASSERT_EQ(std::count_if(m.triangles.begin(), m.triangles.end(),
                          [&](const auto& t) { return std::find(t.begin(), t.end(), centre) != t.end(); }),
            6);
  const MeshWall w(m, 0.1);
  for (const Vec3& off : {Vec3(0, 0, 0), Vec3(1e-12, -1e-12, 0), Vec3(0.01, 0.003, 0)}) {
    const auto c = touch(w, Vec3(0.5, 0.5, 0.02) + off, 0.05);
    ASSERT_EQ(c.size(), 1u) << off.transpose();
    EXPECT_NEAR(c[0].overlap, 0.03, 1e-14);
    expect_vec(c[0].normal, Vec3::UnitZ());
  }
}

TEST(MeshWall, ConvexBoxEdgeAndCornerGiveOneContactAlongBisector) {
  const TriangleMesh m = cube(3);
  const MeshWall w(m, 0.2);
  const double r = 0.1, d = 0.06;
  const Vec3 edge_dir = Vec3(1, 0, 1).normalized();
  const auto e = touch(w, Vec3(1, 0.4, 1) + d * edge_dir, r);
  ASSERT_EQ(e.size(), 1u);
  expect_vec(e[0].point, Vec3(1, 0.4, 1));
  expect_vec(e[0].normal, edge_dir);
  EXPECT_NEAR(e[0].overlap, r - d, 1e-14);

  for (const Vec3& corner : {Vec3(1, 1, 1), Vec3(0, 0, 0), Vec3(1, 0, 1)}) {
    const Vec3 dir = (corner - Vec3::Constant(0.5)).normalized();
    const auto c = touch(w, corner + d * dir, r);
    ASSERT_EQ(c.size(), 1u) << corner.transpose();
    expect_vec(c[0].point, corner);
    expect_vec(c[0].normal, dir);
    EXPECT_NEAR(c[0].overlap, r - d, 1e-14);
  }
}

TEST(MeshWall, BesideFaceNearConvexEdgeOnlyTheFaceTouches) {
  // The top face's edge is within r, but the sphere is below the top plane: only the side face.
  const MeshWall w(cube(3), 0.2);
  const auto c = touch(w, Vec3(1.05, 0.4, 0.97), 0.1);
  ASSERT_EQ(c.size(), 1u);
  expect_vec(c[0].normal, Vec3::UnitX());
  EXPECT_NEAR(c[0].overlap, 0.05, 1e-14);
}

TEST(MeshWall, ConcaveCornerAndEdgeGiveOneContactPerFace) {
  TriangleMesh m = cube(3);
  m.flip();  // the solid is outside: the sphere sits in an inward-facing box corner
  const MeshWall w(m, 0.2);
  auto c = touch(w, Vec3(0.1, 0.12, 0.14), 0.2);
  ASSERT_EQ(c.size(), 3u);
  std::sort(c.begin(), c.end(), [](const auto& a, const auto& b) { return a.overlap > b.overlap; });
  for (int k = 0; k < 3; ++k) {
    expect_vec(c[k].normal, Vec3::Unit(k));
    EXPECT_NEAR(c[k].overlap, 0.1 - 0.02 * k, 1e-14);
  }
  EXPECT_EQ(touch(w, Vec3(0.1, 0.5, 0.12), 0.2).size(), 2u);  // concave edge
}

TEST(MeshWall, NotTouching) {
  const MeshWall w(cube(2), 0.2);
  EXPECT_TRUE(touch(w, Vec3(0.5, 0.5, 1.2), 0.1).empty());
  EXPECT_TRUE(touch(w, Vec3::Constant(1.06), 0.1).empty());  // 0.104 from the corner
  EXPECT_TRUE(touch(w, Vec3(5, 5, 5), 0.1).empty());         // outside the grid
}

TEST(MeshWall, CentreInsideIsPushedOut) {
  const TriangleMesh m = cube(3);
  const MeshWall w(m, 0.2);
  auto c = touch(w, Vec3(0.5, 0.4, 0.97), 0.1);  // 0.03 below the top face
  ASSERT_EQ(c.size(), 1u);
  expect_vec(c[0].normal, Vec3::UnitZ());
  EXPECT_NEAR(c[0].overlap, 0.13, 1e-14);
  expect_vec(c[0].point, Vec3(0.5, 0.4, 1));
  c = touch(w, Vec3(0.98, 0.4, 0.97), 0.1);  // nearest is the side face
  ASSERT_EQ(c.size(), 1u);
  expect_vec(c[0].normal, Vec3::UnitX());
  EXPECT_NEAR(c[0].overlap, 0.12, 1e-14);
}

TEST(MeshWall, ThinPlateBackFaceDoesNotCount) {
  // Plate thinner than the sphere: the bottom face is within r but seen from behind.
  const MeshWall w(box(Vec3::Zero(), Vec3(1, 1, 0.05), 2), 0.1);
  const auto c = touch(w, Vec3(0.4, 0.3, 0.13), 0.1);
  ASSERT_EQ(c.size(), 1u);
  expect_vec(c[0].normal, Vec3::UnitZ());
  EXPECT_NEAR(c[0].overlap, 0.02, 1e-14);
}

TEST(MeshWall, RandomSpheresOnTessellatedSquareGetOneContact) {
  const int n = 20;
  const TriangleMesh m = square(n);
  const MeshWall w(m, 0.05);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<std::uint32_t> cand;
  std::vector<MeshContact> out;
  int multi = 0;
  for (int i = 0; i < 20000; ++i) {
    const double r = 0.01 + 0.19 * u(rng), h = r * (1e-3 + 0.998 * u(rng));
    double x = u(rng), y = u(rng);
    const int mode = i % 4;  // snap onto grid lines, vertices and quad diagonals as well
    if (mode == 1) x = std::round(x * n) / n;
    if (mode == 2) x = std::round(x * n) / n, y = std::round(y * n) / n;
    if (mode == 3) y = std::floor(y * n) / n + (x - std::floor(x * n) / n);
    const Vec3 p(x, y, h);
    cand.clear();
    out.clear();
    w.candidates(p, r, cand);
    multi += cand.size() > 1;
    ASSERT_EQ(w.contacts(p, r, cand, out), 1u) << "p " << p.transpose() << " r " << r;
    EXPECT_NEAR(out[0].overlap, r - h, 1e-14);
    expect_vec(out[0].normal, Vec3::UnitZ(), 1e-12);
    expect_vec(out[0].point, Vec3(x, y, 0), 1e-14);
    ASSERT_LT(distance(m, out[0].triangle, out[0].point), 1e-14);
  }
  EXPECT_GT(multi, 15000);  // the spheres really do span several triangles
}

TEST(MeshWall, RandomSpheresAroundConvexBoxMatchClosestPoint) {
  // Outside a convex solid the distance has a single minimum, so exactly one contact, at the
  // clamped point; inside, one contact pushing out through the nearest face.
  const Vec3 lo(-0.2, 0.1, 0.3), hi(0.7, 0.5, 0.9);
  const MeshWall w(box(lo, hi, 4), 0.05);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  int outside = 0, inside = 0;
  for (int i = 0; i < 20000; ++i) {
    const double r = 0.02 + 0.08 * u(rng);
    const Vec3 p = lo - Vec3::Constant(r) +
                   Vec3(u(rng), u(rng), u(rng)).cwiseProduct(hi - lo + Vec3::Constant(2 * r));
    const Vec3 q = p.cwiseMax(lo).cwiseMin(hi);
    const auto c = touch(w, p, r);
    if (q != p) {
      const double d = (p - q).norm();
      if (d >= r * (1 - 1e-12)) { EXPECT_LE(c.size(), 1u); continue; }
      ++outside;
      ASSERT_EQ(c.size(), 1u) << p.transpose() << " r " << r;
      expect_vec(c[0].point, q, 1e-13);
      expect_vec(c[0].normal, (p - q) / d, 1e-9);
      EXPECT_NEAR(c[0].overlap, r - d, 1e-13);
    } else {
      const Vec3 a = p - lo, b = hi - p;
      const double depth = std::min(a.minCoeff(), b.minCoeff());
      if (depth >= r * (1 - 1e-12)) continue;  // beyond the documented reach of the inside rule
      ++inside;
      ASSERT_EQ(c.size(), 1u) << p.transpose() << " r " << r;
      EXPECT_NEAR(c[0].overlap, r + depth, 1e-13);
      EXPECT_NEAR(c[0].normal.norm(), 1, 1e-14);
      EXPECT_NEAR(std::abs(c[0].normal.maxCoeff() - c[0].normal.minCoeff()), 1, 1e-12);  // axis
    }
  }
  EXPECT_GT(outside, 2000);
  EXPECT_GT(inside, 2000);
}

TEST(MeshWall, RandomSpheresAroundConvexPolyhedronMatchBruteForce) {
  const TriangleMesh m = uv_sphere(0.5, 7, 11);
  const MeshWall w(m, 0.1);
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-1, 1);
  int outside = 0, inside = 0;
  for (int i = 0; i < 20000; ++i) {
    const double r = 0.02 + 0.1 * (u(rng) + 1);
    const Vec3 p = Vec3(u(rng), u(rng), u(rng)).normalized() * (0.45 + 0.15 * u(rng));
    double dmin = 1e300;
    bool in = true;
    for (std::size_t t = 0; t < m.size(); ++t) {
      dmin = std::min(dmin, distance(m, t, p));
      in = in && m.normal(t).dot(p - m.vertices[m.triangles[t][0]]) < 0;
    }
    if (dmin >= r * (1 - 1e-9)) continue;
    const auto c = touch(w, p, r);
    ASSERT_EQ(c.size(), 1u) << p.transpose() << " r " << r << (in ? " inside" : " outside");
    EXPECT_NEAR((c[0].point - p).norm(), dmin, 1e-13);
    EXPECT_LT(distance(m, c[0].triangle, c[0].point), 1e-13);
    EXPECT_NEAR(c[0].overlap, in ? r + dmin : r - dmin, 1e-13);
    EXPECT_NEAR(c[0].normal.norm(), 1, 1e-14);
    if (in) {
      ++inside;
      EXPECT_GT(c[0].normal.dot(c[0].point), 0);  // points out of the solid
    } else {
      ++outside;
      expect_vec(c[0].normal, (p - c[0].point) / dmin, 1e-9);
    }
  }
  EXPECT_GT(outside, 3000);
  EXPECT_GT(inside, 3000);
}

TEST(MeshWall, RandomSpheresNearTorusAreConsistent) {
  // Curved and saddle-shaped (around the hole): the nearest point is always among the contacts,
  // every contact lies on its triangle and is a local minimum of the distance, none is repeated.
  const TriangleMesh m = torus(1.0, 0.3, 40, 16);
  const MeshWall w(m, 0.1);
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> u(0, 1);
  int checked = 0, several = 0;
  for (int i = 0; i < 5000; ++i) {
    const double a = 2 * std::numbers::pi * u(rng), b = 2 * std::numbers::pi * u(rng);
    const Vec3 axis(std::cos(a), std::sin(a), 0);
    const Vec3 p = axis + (0.32 + 0.15 * u(rng)) * (std::cos(b) * axis + std::sin(b) * Vec3::UnitZ());
    const double r = 0.05 + 0.3 * u(rng);
    double dmin = 1e300;
    for (std::size_t t = 0; t < m.size(); ++t) dmin = std::min(dmin, distance(m, t, p));
    if (dmin >= r * (1 - 1e-9)) continue;
    ++checked;
    const auto c = touch(w, p, r);
    ASSERT_GE(c.size(), 1u);
    several += c.size() > 1;
    double best = 0;
    for (std::size_t k = 0; k < c.size(); ++k) {
      EXPECT_LT(distance(m, c[k].triangle, c[k].point), 1e-13);
      EXPECT_NEAR(c[k].overlap, r - (p - c[k].point).norm(), 1e-13);
      EXPECT_GT(c[k].normal.dot(p - c[k].point), 0);
      for (std::size_t j = 0; j < k; ++j) EXPECT_GT((c[k].point - c[j].point).norm(), 1e-9);
      // A real contact is a local minimum: no triangle through the point comes closer to p.
      for (std::size_t t = 0; t < m.size(); ++t) {
        if (distance(m, t, c[k].point) < 1e-12) {
          EXPECT_GT(distance(m, t, p), (p - c[k].point).norm() - 1e-12);
        }
      }
      best = std::max(best, c[k].overlap);
    }
    EXPECT_NEAR(best, r - dmin, 1e-13);
  }
  EXPECT_GT(checked, 3000);
  EXPECT_GT(several, 100);  // spheres in the hole touch the saddle at several places
}

TEST(MeshWall, RandomSpheresInsideConcaveBoxTouchEachNearFace) {
  const TriangleMesh solid = [] { TriangleMesh m = cube(5); m.flip(); return m; }();
  const MeshWall w(solid, 0.1);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 20000; ++i) {
    const double r = 0.02 + 0.2 * u(rng);
    const Vec3 p(u(rng), u(rng), u(rng));
    std::size_t want = 0;
    for (int k = 0; k < 3; ++k) want += (p[k] < r) + (1 - p[k] < r);
    const auto c = touch(w, p, r);
    ASSERT_EQ(c.size(), want) << p.transpose() << " r " << r;
    for (const auto& k : c) EXPECT_NEAR(k.overlap, r - (p - k.point).norm(), 1e-13);
  }
}

TEST(MeshWall, CandidatesMatchBruteForce) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  TriangleMesh m;
  for (int i = 0; i < 3000; ++i) {
    const Vec3 c(u(rng), u(rng), u(rng));
    const double s = i % 50 == 0 ? 0.6 : 0.05;  // some big triangles spanning many cells
    for (int k = 0; k < 3; ++k)
      m.vertices.push_back(c + s * Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5));
    const auto b = static_cast<std::uint32_t>(3 * i);
    m.triangles.push_back({b, b + 1, b + 2});
  }
  std::size_t exact = 0, found = 0;
  for (const double bin : {0.02, 0.07, 0.3, 5.0}) {
    const MeshWall w(m, bin);
    for (int i = 0; i < 300; ++i) {
      const Vec3 p = Vec3(u(rng), u(rng), u(rng)) * 1.4 - Vec3::Constant(0.2);
      const double reach = 0.01 + 0.1 * u(rng);
      std::vector<std::uint32_t> got{777777};  // appended to, not cleared
      w.candidates(p, reach, got);
      ASSERT_EQ(got.front(), 777777u);
      got.erase(got.begin());
      std::sort(got.begin(), got.end());
      ASSERT_EQ(std::adjacent_find(got.begin(), got.end()), got.end());  // no duplicates
      std::vector<std::uint32_t> box_hits;
      for (std::uint32_t t = 0; t < m.size(); ++t) {
        const auto& f = m.triangles[t];
        const Vec3 lo = m.vertices[f[0]].cwiseMin(m.vertices[f[1]]).cwiseMin(m.vertices[f[2]]);
        const Vec3 hi = m.vertices[f[0]].cwiseMax(m.vertices[f[1]]).cwiseMax(m.vertices[f[2]]);
        if ((lo - p).cwiseMax(p - hi).cwiseMax(0.0).norm() <= reach) box_hits.push_back(t);
        if (distance(m, t, p) <= reach) {
          ASSERT_TRUE(std::binary_search(got.begin(), got.end(), t)) << "missed triangle " << t;
        }
      }
      // Every triangle within reach is found; every one found passes the box filter (binning by
      // plane-cell overlap may skip far parts of a big triangle's box, never a near one).
      ASSERT_TRUE(std::includes(box_hits.begin(), box_hits.end(), got.begin(), got.end())) << "bin " << bin;
      exact += std::count_if(box_hits.begin(), box_hits.end(),
                             [&](auto t) { return distance(m, t, p) <= reach; });
      found += got.size();
    }
  }
  std::printf("[ info     ] %zu triangles within reach, %zu candidates\n", exact, found);
  EXPECT_GT(exact, 1000u);
}

TEST(MeshWall, QueriesDoNotAllocateWithCapacity) {
  const MeshWall w(square(20), 0.05);
  std::vector<std::uint32_t> cand;
  std::vector<MeshContact> out;
  cand.reserve(256);
  out.reserve(16);
  const auto* cp = cand.data();
  const auto* op = out.data();
  for (int i = 0; i < 100; ++i) {
    cand.clear();
    out.clear();
    const Vec3 p(0.01 * i, 0.3, 0.05);
    w.candidates(p, 0.1, cand);
    w.contacts(p, 0.1, cand, out);
  }
  EXPECT_EQ(cand.data(), cp);
  EXPECT_EQ(out.data(), op);
}

TEST(MeshWall, SpeedOn50kTriangleTorus) {
  const TriangleMesh m = torus(1.0, 0.3, 250, 100);
  ASSERT_EQ(m.size(), 50000u);
  ASSERT_GT(m.signed_volume(), 0);
  const double r = 0.01;  // triangles are ~0.025 x 0.019: a sphere spans a few of them
  const auto t0 = std::chrono::steady_clock::now();
  const MeshWall w(m, 2 * r);
  const auto t1 = std::chrono::steady_clock::now();
  const auto sec = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
  std::printf("[ speed    ] 50k-triangle torus, bin 2r: build %.1f ms\n", 1e3 * sec(t0, t1));

  // Spheres near the surface: from 0.5 r inside to 1.5 r outside along the tube normal.
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Vec3> centres(200000);
  for (auto& c : centres) {
    const double a = 2 * std::numbers::pi * u(rng), b = 2 * std::numbers::pi * u(rng);
    const Vec3 axis(std::cos(a), std::sin(a), 0);
    const Vec3 nrm = std::cos(b) * axis + std::sin(b) * Vec3::UnitZ();
    c = axis + (0.3 + r * (2 * u(rng) - 0.5)) * nrm;
  }
  std::vector<std::uint32_t> cand;
  std::vector<MeshContact> out;
  cand.reserve(1024);
  out.reserve(64);
  const double nq = static_cast<double>(centres.size());
  const auto run = [&](const char* order) {
    std::size_t ncand = 0, ncont = 0;
    const auto a = std::chrono::steady_clock::now();
    for (const auto& c : centres) {
      cand.clear();
      out.clear();
      w.candidates(c, r, cand);
      ncand += cand.size();
      ncont += w.contacts(c, r, cand, out);
    }
    const auto b = std::chrono::steady_clock::now();
    // Narrow phase alone, as with candidate lists kept over several steps.
    std::vector<std::vector<std::uint32_t>> lists(centres.size());
    for (std::size_t i = 0; i < centres.size(); ++i) w.candidates(centres[i], r, lists[i]);
    const auto c = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < centres.size(); ++i) {
      out.clear();
      w.contacts(centres[i], r, lists[i], out);
    }
    const auto d = std::chrono::steady_clock::now();
    std::printf("[ speed    ] %s order: candidates+contacts %.2f M spheres/s, contacts alone %.2f M/s "
                "(%.2f candidates, %.2f contacts per sphere)\n",
                order, nq / sec(a, b) / 1e6, nq / sec(c, d) / 1e6, double(ncand) / nq, double(ncont) / nq);
    EXPECT_GT(ncont, 0u);
  };
  run("random");
  // DEM codes usually keep particles sorted by cell: same spheres in grid-cell order.
  std::sort(centres.begin(), centres.end(), [&](const Vec3& a, const Vec3& b) {
    const auto key = [&](const Vec3& p) {
      const Eigen::Array3i c = ((p - w.bounds().lo) / (2 * r)).array().floor().cast<int>();
      return std::tuple(c.z(), c.y(), c.x());
    };
    return key(a) < key(b);
  });
  run("cell-sorted");
}

TEST(MeshWall, KeepWithinKeepsExactlyTheTrianglesInReachAndTheSameContacts) {
  // Spheres around a tessellated torus (curved, concave and convex): the kept triangles are those
  // an independent distance puts within the reach, the returned distance is the nearest of them,
  // and the contacts from the kept list are the contacts from the grid's whole list.
  const TriangleMesh m = torus(1.0, 0.3, 48, 24);
  const MeshWall w(m, 0.05);
  std::mt19937 rng(19);
  std::uniform_real_distribution<double> u(-1.4, 1.4), ur(0.02, 0.12);
  int touching = 0, pruned = 0;
  for (int i = 0; i < 3000; ++i) {
    const Vec3 p(u(rng), u(rng), 0.35 * u(rng));
    const double r = ur(rng), reach = 1.5 * r, keep = 1.25 * r;
    std::vector<std::uint32_t> all;
    w.candidates(p, reach, all);
    std::vector<std::uint32_t> kept = all;
    const double nearest = w.keep_within(p, keep, kept);
    double expect_nearest = std::numeric_limits<double>::infinity();
    std::vector<std::uint32_t> expect;
    for (const std::uint32_t t : all) {
      const double d = distance(m, t, p);
      if (std::abs(d - keep) < 1e-12) continue;  // on the boundary: either answer is right
      if (d < keep) expect.push_back(t), expect_nearest = std::min(expect_nearest, d);
    }
    std::vector<std::uint32_t> got;
    for (const std::uint32_t t : kept)
      if (std::abs(distance(m, t, p) - keep) >= 1e-12) got.push_back(t);
    ASSERT_EQ(got, expect) << "p " << p.transpose() << " r " << r;
    if (!expect.empty()) EXPECT_NEAR(nearest, expect_nearest, 1e-12);
    else EXPECT_TRUE(kept.empty() ? std::isinf(nearest) : nearest >= keep - 1e-12);
    pruned += kept.size() < all.size();
    // the same with each kept one's distance and the nearest dropped one's
    std::vector<std::uint32_t> kept2 = all;
    std::vector<double> distances;
    double dropped = 0;
    EXPECT_EQ(w.keep_within(p, keep, kept2, &distances, &dropped), nearest);
    ASSERT_EQ(kept2, kept);
    ASSERT_EQ(distances.size(), kept.size());
    for (std::size_t k = 0; k < kept.size(); ++k) EXPECT_NEAR(distances[k], distance(m, kept[k], p), 1e-12);
    double expect_dropped = std::numeric_limits<double>::infinity();
    for (const std::uint32_t t : all)
      if (std::find(kept.begin(), kept.end(), t) == kept.end()) expect_dropped = std::min(expect_dropped, distance(m, t, p));
    if (std::isinf(expect_dropped)) EXPECT_TRUE(std::isinf(dropped));
    else EXPECT_NEAR(dropped, expect_dropped, 1e-12);
    std::vector<MeshContact> from_all, from_kept;
    w.contacts(p, r, all, from_all);
    w.contacts(p, r, kept, from_kept);
    ASSERT_EQ(from_all.size(), from_kept.size());
    for (std::size_t k = 0; k < from_all.size(); ++k) {
      EXPECT_EQ(from_all[k].triangle, from_kept[k].triangle);
      EXPECT_EQ(from_all[k].overlap, from_kept[k].overlap);
      EXPECT_EQ(from_all[k].normal, from_kept[k].normal);
    }
    touching += !from_all.empty();
  }
  EXPECT_GT(touching, 300);  // enough of them really touch
  EXPECT_GT(pruned, 300);    // and the exact distance drops triangles the boxes let in
}

// Walls keeps, per particle, the triangles found near it and the distance of each, and finds them
// again only when the particle has moved far enough for another to come in reach; each step it looks
// only at those within its radius plus the way moved since. Along random paths near a turning torus
// (the body frame moves too), with radii that shrink as in melting, every step's contacts must be
// those of the whole mesh: the same triangles, the same overlaps (up to the order's round-off).
TEST(Walls, ContactsFromTheKeptCandidatesAreThoseOfTheWholeMesh) {
  namespace dem = meltsim::solver::dem;
  const TriangleMesh m = torus(0.1, 0.03, 80, 24);
  const double r0 = 0.006, skin = 0.5 * r0, dt = 1e-4;
  dem::Particles p;
  p.density = 900;
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> u(0, 1);
  constexpr int kParticles = 60;
  for (int k = 0; k < kParticles; ++k) {
    const double a = 2 * std::numbers::pi * u(rng), b = 2 * std::numbers::pi * u(rng);
    const Vec3 axis(std::cos(a), std::sin(a), 0);
    const Vec3 x = 0.1 * axis + (0.03 + r0 * (0.2 + 1.5 * u(rng))) * (std::cos(b) * axis + std::sin(b) * Vec3::UnitZ());
    p.add(x.x(), x.y(), x.z(), r0, 0, 0, 0);
  }
  dem::Walls walls;
  walls.add_mesh("torus", m, dem::RigidMotion::rotate(Vec3::UnitZ(), Vec3::Zero(), 60), 450.0, 2 * r0);
  walls.attach(p, 3, skin);
  const MeshWall whole(m, 2 * r0);
  std::vector<std::uint32_t> all(m.size());
  for (std::uint32_t t = 0; t < all.size(); ++t) all[t] = t;
  std::normal_distribution<double> kick(0, 1);
  long contacts = 0, refreshes = 0;
  const auto walk = [&](int step) {
    for (std::size_t i = 0; i < p.size(); ++i) {
      // a random walk of about skin / 40 a step, kept near the surface; radii shrink to half
      const Vec3 x(p.x[i], p.y[i], p.z[i]);
      const Vec3 ring(x.x(), x.y(), 0);
      const Vec3 centre = 0.1 * ring.normalized();
      const Vec3 out = (x - centre).normalized();
      const double lift = (x - centre).norm() - 0.03 - 0.8 * p.radius[i];
      const Vec3 d = skin / 40 * Vec3(kick(rng), kick(rng), kick(rng)) - 0.02 * lift * out;
      p.x[i] += d.x(), p.y[i] += d.y(), p.z[i] += d.z();
      p.radius[i] = r0 * (1 - 0.5 * step / 4000.0);
    }
  };
  ASSERT_TRUE(walk_against_the_mesh(walls, p, whole, skin, dt, 1e-12 * r0, 4000, walk,
                                    [&](std::size_t, const Vec3&) -> const std::vector<std::uint32_t>& { return all; },
                                    contacts, refreshes));
  std::printf("[ walls    ] %ld contacts over 4000 steps of %d particles, %ld refreshes\n", contacts, kParticles,
              refreshes);
  EXPECT_GT(refreshes, 10);  // the lists were made again many times: the test proves their margins
  EXPECT_GT(contacts, 4000L * kParticles / 4);  // most of the particles touch most of the time
}

// A finely tessellated concave corner (a floor and a wall meeting at a right angle) sliding along
// its edge under particles that sit in it: each has far more triangles within reach than the walls
// keep as candidates (Walls::kCandidates), the nearest, which can all lie on the nearer face. Those
// left out set the refresh distance, and a particle with more within reach of touching than that is
// tested against all it finds at every step: every step's contacts, one per face touched, must be
// those of the whole mesh.
TEST(Walls, ParticlesWithMoreTrianglesInReachThanCandidatesMeetTheWholeMesh) {
  namespace dem = meltsim::solver::dem;
  // the floor z = 0 (x in [0, 1]) and the wall x = 0 (z in [0, 1]), y in [0, 1]: one grid over
  // s in [-1, 1] (s < 0 up the wall), 1/64 apart, 16384 triangles facing the corner's inside
  constexpr int n = 64;
  TriangleMesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= 2 * n; ++i) {
      const double s = -1.0 + double(i) / n, y = double(j) / n;
      m.vertices.push_back(s < 0 ? Vec3(0, y, -s) : Vec3(s, y, 0));
    }
  const auto v = [&](int i, int j) { return std::uint32_t(j * (2 * n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < 2 * n; ++i) {
      m.triangles.push_back({v(i, j), v(i + 1, j), v(i + 1, j + 1)});
      m.triangles.push_back({v(i, j), v(i + 1, j + 1), v(i, j + 1)});
    }
  ASSERT_GT(m.normal(0).x(), 0.99);  // the wall faces +x, the floor +z
  ASSERT_GT(m.normal(m.size() - 1).z(), 0.99);
  const double r = 0.04, skin = 0.5 * r, dt = 1e-4;
  dem::Particles p;
  p.density = 900;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  constexpr int kParticles = 24;
  std::vector<Vec3> rest(kParticles);  // each particle's resting place: 0.7 r to 1.1 r from either face
  for (int k = 0; k < kParticles; ++k) {
    rest[k] = Vec3(r * (0.7 + 0.4 * u(rng)), 0.2 + 0.6 * u(rng), r * (0.7 + 0.4 * u(rng)));
    p.add(rest[k].x(), rest[k].y(), rest[k].z(), r, 0, 0, 0);
  }
  dem::Walls walls;
  walls.add_mesh("corner", m, dem::RigidMotion::translate(Vec3(0, 0.05, 0)), 450.0, 2 * r);
  walls.attach(p, 3, skin);
  const MeshWall whole(m, 2 * r);
  std::vector<std::uint32_t> near;
  std::normal_distribution<double> kick(0, 1);
  long contacts = 0, refreshes = 0, crowded = 0, crowded_touching = 0;
  const auto walk = [&](int) {
    for (std::size_t i = 0; i < p.size(); ++i) {  // a random walk of about skin / 40 a step about the resting place
      const Vec3 x(p.x[i], p.y[i], p.z[i]);
      const Vec3 d = skin / 40 * Vec3(kick(rng), kick(rng), kick(rng)) - 0.05 * (x - rest[i]);
      p.x[i] += d.x(), p.y[i] += d.y(), p.z[i] += d.z();
    }
  };
  // the whole mesh near the particle: the grid's triangles within r + skin (all the others are farther)
  const auto reference = [&](std::size_t, const Vec3& body) -> const std::vector<std::uint32_t>& {
    near.clear();
    whole.candidates(body, r + skin, near);
    int in_reach = 0, touching = 0;
    for (const std::uint32_t t : near) {
      const double d = distance(m, t, body);
      in_reach += d < r + skin / 8, touching += d < r;
    }
    crowded += in_reach > dem::Walls::kCandidates, crowded_touching += touching > dem::Walls::kCandidates;
    return near;
  };
  ASSERT_TRUE(walk_against_the_mesh(walls, p, whole, skin, dt, 1e-12 * r, 1000, walk, reference, contacts, refreshes));
  std::printf("[ walls    ] %ld contacts; particle-steps with more than %d triangles in reach: %ld, touching: %ld\n",
              contacts, dem::Walls::kCandidates, crowded, crowded_touching);
  const long steps = 1000L * kParticles;
  EXPECT_GT(crowded, steps / 2);            // most keep only the nearest of their triangles
  EXPECT_GT(crowded_touching, steps / 10);  // and many could touch more than they keep
  EXPECT_GT(contacts, steps);  // most touch both faces
}

// Particles at rest and parts that move into them: a paddle turning about an axis beside it and
// a block sliding along x. The walls list only the particles near each part and make the lists
// again when a part has moved farther than its margin (needs_refresh), with no neighbour rebuild
// here; every step's contacts must be those of the whole mesh at that pose.
TEST(Walls, MovingPartsMeetTheParticlesTheyComeUpToWithoutANeighbourRebuild) {
  namespace dem = meltsim::solver::dem;
  const double r = 0.002, skin = 0.5 * r, dt = 2e-4;
  dem::Particles p;
  p.density = 900;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  for (int k = 0; k < 150; ++k)  // a slab of particles the paddle's tip and the block sweep through
    p.add(0.06 * u(rng), 0.06 * u(rng), 0.004 + 0.008 * u(rng), r * (0.6 + 0.4 * u(rng)), 0, 0, 0);
  const TriangleMesh paddle = meltsim::test::cube(Vec3(0.01, 0.028, 0.0), Vec3(0.05, 0.032, 0.016));
  const TriangleMesh block = meltsim::test::cube(Vec3(-0.02, 0.0, 0.0), Vec3(-0.01, 0.06, 0.016));
  dem::Walls walls;
  walls.add_mesh("paddle", paddle, dem::RigidMotion::rotate(Vec3::UnitZ(), Vec3(0.03, 0.03, 0), 150), 450.0, 0.004);
  walls.add_mesh("block", block, dem::RigidMotion::translate(Vec3(0.5, 0, 0)), 450.0, 0.004);
  walls.attach(p, 3, skin);
  walls.refresh(p);
  const MeshWall whole_paddle(paddle, 0.004), whole_block(block, 0.004);
  std::vector<std::uint32_t> all_paddle(paddle.size()), all_block(block.size());
  for (std::uint32_t t = 0; t < all_paddle.size(); ++t) all_paddle[t] = t;
  for (std::uint32_t t = 0; t < all_block.size(); ++t) all_block[t] = t;
  std::vector<dem::WallContact> got;
  std::vector<MeshContact> expect;
  long contacts = 0, refreshes = 0;
  for (int step = 0; step < 1500; ++step) {  // the paddle turns 3/4 of a turn, the block crosses the slab
    walls.move(dt, {});
    if (walls.needs_refresh()) walls.refresh(p), ++refreshes;
    walls.begin_step(p, 1);
    walls.contacts(p, 0, p.size(), 0, got);
    std::size_t g = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      KeyedOverlaps a, b;
      for (std::size_t w : {0, 1}) {
        expect.clear();
        const Vec3 x = walls.part(w).motion.to_body(Vec3(p.x[i], p.y[i], p.z[i]));
        (w ? whole_block : whole_paddle).contacts(x, p.radius[i], w ? all_block : all_paddle, expect);
        for (const auto& e : expect) a.emplace_back(std::uint32_t(w) << 16 | e.triangle, e.overlap);
      }
      for (; g < got.size() && got[g].particle == i; ++g)
        b.emplace_back(got[g].wall << 16 | got[g].feature, got[g].overlap);
      ASSERT_TRUE(same_contacts(a, b, 1e-12 * r)) << "step " << step << " particle " << i;
      contacts += long(a.size());
    }
    ASSERT_EQ(g, got.size());
  }
  std::printf("[ walls    ] %ld contacts of moving parts over 1500 steps, %ld refreshes\n", contacts, refreshes);
  EXPECT_GT(contacts, 2000L);
  EXPECT_GT(refreshes, 10L);
}

// A particle with more wall contacts at once than it has history slots: the extra ones are counted
// (summary.json: wall_contacts_without_history), not lost silently. Ten floors stacked 0.1 mm apart
// all overlap one particle: ten contacts, eight slots.
TEST(Walls, ContactsBeyondTheHistorySlotsAreCounted) {
  namespace dem = meltsim::solver::dem;
  for (int floors : {dem::Walls::kSlots, dem::Walls::kSlots + 2}) {
    dem::Particles p;
    p.density = 900;
    p.add(0.01, 0.01, 0.0015, 0.00175, 0, 0, 0);
    dem::Walls walls;
    for (int k = 0; k < floors; ++k) walls.add_plane("floor" + std::to_string(k), 2, 1e-4 * k, +1, 400.0);
    walls.attach(p, 3, 0.5 * 0.00175);
    std::vector<dem::WallContact> got;
    for (int step = 0; step < 5; ++step) {
      walls.begin_step(p, 1);
      walls.contacts(p, 0, p.size(), 0, got);
      ASSERT_EQ(got.size(), std::size_t(floors));
    }
    EXPECT_EQ(walls.contacts_without_history(), std::size_t(5 * (floors - dem::Walls::kSlots))) << floors << " floors";
  }
}

// A checkpoint knows its walls' triangles by id. Restored onto the same mesh, the contacts keep their
// friction history; onto another triangulation of the same part (another meltsim's mesher), the
// ids mean other triangles: the contacts are found anew on the new mesh and their history starts
// at zero, and the part is named so that the run can say so.
TEST(Walls, ARestoreOntoAnotherMeshFindsItsContactsAnewAndDropsTheirHistory) {
  namespace dem = meltsim::solver::dem;
  const double r = 0.05, skin = 0.5 * r;
  const TriangleMesh coarse = cube(2), fine = cube(5);
  dem::Particles p;
  p.density = 900;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.1, 0.9);
  for (int k = 0; k < 40; ++k) p.add(u(rng), u(rng), 1 + 0.6 * r, r, 0, 0, 0);  // on the top face
  const auto make = [&](const TriangleMesh& m) {
    auto w = std::make_unique<dem::Walls>();
    w->add_mesh("box", m, dem::RigidMotion::fixed(), 450.0, 4 * r);
    w->attach(p, 3, skin);
    return w;
  };
  std::vector<dem::WallContact> got;
  auto saved = make(coarse);
  saved->begin_step(p, 1);
  saved->contacts(p, 0, p.size(), 0, got);
  ASSERT_EQ(got.size(), p.size());
  for (auto& c : got) c.history[0] = 1.0;  // a tangential spring that has been stretched
  meltsim::solver::StateArchive out;
  saved->checkpoint(out, p);

  for (const bool same : {true, false}) {
    auto restored = make(same ? coarse : fine);
    meltsim::solver::StateArchive in(out.entries());
    restored->checkpoint(in, p);
    EXPECT_EQ(restored->remeshed().size(), same ? 0u : 1u);
    restored->begin_step(p, 1);
    restored->contacts(p, 0, p.size(), 0, got);
    const MeshWall wall(same ? coarse : fine, 4 * r);
    std::vector<std::uint32_t> all((same ? coarse : fine).size());
    for (std::uint32_t t = 0; t < all.size(); ++t) all[t] = t;
    std::vector<MeshContact> expect;
    ASSERT_EQ(got.size(), p.size()) << (same ? "same mesh" : "another mesh");
    for (const auto& c : got) {
      expect.clear();
      wall.contacts(Vec3(p.x[c.particle], p.y[c.particle], p.z[c.particle]), r, all, expect);
      ASSERT_EQ(expect.size(), 1u);
      EXPECT_EQ(c.feature, expect[0].triangle);
      EXPECT_NEAR(c.overlap, 0.4 * r, 1e-12);
      EXPECT_EQ(c.history[0], same ? 1.0 : 0.0) << "particle " << c.particle;
    }
  }
}
