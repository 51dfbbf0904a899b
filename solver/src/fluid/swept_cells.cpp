#include <meltsim/solver/fluid/swept_cells.hpp>

#include <algorithm>
#include <cmath>

namespace meltsim::solver::fluid {

using geometry::Vec3;

namespace {
// The distance from the axis to triangle abc, each given as its part perpendicular to the axis
// (the axis is the origin there): zero if the projected triangle holds the origin, else the
// nearest of its edges. rho is convex, so this is its minimum over the triangle.
double nearest_to_axis(const Vec3& a, const Vec3& b, const Vec3& c) {
  const auto to_segment = [](const Vec3& p, const Vec3& q) {
    const Vec3 e = q - p;
    const double l2 = e.squaredNorm();
    const double s = l2 > 0 ? std::clamp(-p.dot(e) / l2, 0.0, 1.0) : 0.0;
    return (p + s * e).norm();
  };
  const Vec3 n = (b - a).cross(c - a);
  if (n.squaredNorm() > 0) {
    const bool holds = (b - a).cross(-a).dot(n) >= 0 && (c - b).cross(-b).dot(n) >= 0 && (a - c).cross(-c).dot(n) >= 0;
    if (holds) return 0;
  }
  return std::min({to_segment(a, b), to_segment(b, c), to_segment(c, a)});
}
}  // namespace

std::vector<std::uint8_t> swept_cells(const Grid& g, int n, const geometry::TriangleMesh& mesh, const Vec3& origin,
                                      const Vec3& axis_in) {
  std::vector<std::uint8_t> swept(g.cells(), 0);
  if (mesh.triangles.empty()) return swept;
  const Vec3 axis = axis_in.normalized();
  const auto radial = [&](const Vec3& p) {
    const Vec3 d = p - origin;
    return Vec3(d - d.dot(axis) * axis);
  };
  // The (rho, t) bounds of each triangle, and of all of them.
  struct Bounds {
    double r0, r1, t0, t1;
  };
  std::vector<Bounds> bounds;
  bounds.reserve(mesh.triangles.size());
  double r_lo = 1e300, r_hi = -1e300, t_lo = 1e300, t_hi = -1e300;
  for (const auto& tri : mesh.triangles) {
    const Vec3 &a = mesh.vertices[tri[0]], &b = mesh.vertices[tri[1]], &c = mesh.vertices[tri[2]];
    const Vec3 ra = radial(a), rb = radial(b), rc = radial(c);
    const double ta = (a - origin).dot(axis), tb = (b - origin).dot(axis), tc = (c - origin).dot(axis);
    Bounds bd{nearest_to_axis(ra, rb, rc), std::max({ra.norm(), rb.norm(), rc.norm()}), std::min({ta, tb, tc}),
              std::max({ta, tb, tc})};
    bounds.push_back(bd);
    r_lo = std::min(r_lo, bd.r0), r_hi = std::max(r_hi, bd.r1), t_lo = std::min(t_lo, bd.t0), t_hi = std::max(t_hi, bd.t1);
  }
  // A map of (rho, t) in bins of an eighth of a sample spacing (coarser if it would be huge):
  // a bin is marked if some triangle's bounds, widened by a round-off margin, reach into it.
  const double extent = std::max(r_hi - r_lo, t_hi - t_lo);
  const double tol = 1e-9 * std::max(1.0, extent + std::abs(r_hi) + std::abs(t_hi));
  r_lo -= tol, t_lo -= tol, r_hi += tol, t_hi += tol;
  double bin = g.h / (8.0 * n);
  while ((r_hi - r_lo) / bin * ((t_hi - t_lo) / bin) > 1 << 24) bin *= 2;
  const int nr = std::max(1, int(std::ceil((r_hi - r_lo) / bin))), nt = std::max(1, int(std::ceil((t_hi - t_lo) / bin)));
  const auto r_bin = [&](double r) { return std::clamp(int(std::floor((r - r_lo) / bin)), 0, nr - 1); };
  const auto t_bin = [&](double t) { return std::clamp(int(std::floor((t - t_lo) / bin)), 0, nt - 1); };
  std::vector<std::uint8_t> marked(std::size_t(nr) * nt, 0);
  for (const auto& bd : bounds)
    for (int j = t_bin(bd.t0 - tol); j <= t_bin(bd.t1 + tol); ++j)
      for (int i = r_bin(bd.r0 - tol); i <= r_bin(bd.r1 + tol); ++i) marked[std::size_t(j) * nr + i] = 1;
  const double step = g.h / n;
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const Vec3 lo = g.origin + g.h * Vec3(i, j, k);
        bool any = false;
        for (int c = 0; c < n && !any; ++c)
          for (int b = 0; b < n && !any; ++b)
            for (int a = 0; a < n && !any; ++a) {
              const Vec3 p = lo + step * Vec3(a + 0.5, b + 0.5, c + 0.5);
              const double r = radial(p).norm(), t = (p - origin).dot(axis);
              if (r < r_lo || r > r_hi || t < t_lo || t > t_hi) continue;
              any = marked[std::size_t(t_bin(t)) * nr + r_bin(r)];
            }
        swept[g.index(i, j, k)] = any;
      }
  return swept;
}

}  // namespace meltsim::solver::fluid
