#include <meltsim/geometry/triangle_mesh.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <tuple>

namespace meltsim::geometry {

Vec3 TriangleMesh::normal(std::size_t t) const {
  const auto& f = triangles[t];
  Vec3 n = (vertices[f[1]] - vertices[f[0]]).cross(vertices[f[2]] - vertices[f[0]]);
  double len = n.norm();
  return len > 0 ? Vec3(n / len) : Vec3::Zero();
}

double TriangleMesh::area() const {
  double a = 0;
  for (const auto& f : triangles)
    a += 0.5 * (vertices[f[1]] - vertices[f[0]]).cross(vertices[f[2]] - vertices[f[0]]).norm();
  return a;
}

double TriangleMesh::signed_volume() const {
  // Relative to the first vertex: keeps round-off small for parts far from the origin.
  if (vertices.empty()) return 0;
  const Vec3 o = vertices.front();
  double v = 0;
  for (const auto& f : triangles)
    v += (vertices[f[0]] - o).dot((vertices[f[1]] - o).cross(vertices[f[2]] - o));
  return v / 6.0;
}

Aabb TriangleMesh::bounds() const {
  Aabb b;
  for (const auto& p : vertices) b.expand(p);
  return b;
}

void TriangleMesh::flip() {
  for (auto& f : triangles) std::swap(f[1], f[2]);
}

namespace {
double inverse_cell(double tolerance) { return tolerance > 0 ? 1.0 / tolerance : 1e12; }
}  // namespace

double weld_range(double tolerance) { return 0x1p62 / inverse_cell(tolerance); }

void TriangleMesh::weld(double tolerance) {
  // Snap to a grid of `tolerance` and merge points in the same or a neighbouring grid cell. The
  // grid index must fit a long long with room for the neighbour offsets, or llround overflows.
  const double inv = inverse_cell(tolerance);
  for (const Vec3& p : vertices)
    if (!(p.cwiseAbs().maxCoeff() * inv <= 0x1p62))
      throw std::out_of_range("TriangleMesh::weld: a coordinate beyond weld_range(tolerance) or not finite");
  using Key = std::tuple<long long, long long, long long>;
  std::map<Key, std::uint32_t> cell;
  std::vector<Vec3> merged;
  std::vector<std::uint32_t> remap(vertices.size());
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    const Vec3& p = vertices[i];
    Key k{std::llround(p.x() * inv), std::llround(p.y() * inv), std::llround(p.z() * inv)};
    std::uint32_t found = UINT32_MAX;
    for (int dx = -1; dx <= 1 && found == UINT32_MAX; ++dx)
      for (int dy = -1; dy <= 1 && found == UINT32_MAX; ++dy)
        for (int dz = -1; dz <= 1 && found == UINT32_MAX; ++dz) {
          auto it = cell.find({std::get<0>(k) + dx, std::get<1>(k) + dy, std::get<2>(k) + dz});
          if (it != cell.end() && (merged[it->second] - p).norm() <= tolerance) found = it->second;
        }
    if (found == UINT32_MAX) {
      found = static_cast<std::uint32_t>(merged.size());
      merged.push_back(p);
      cell.emplace(k, found);
    }
    remap[i] = found;
  }
  std::vector<std::array<std::uint32_t, 3>> kept;
  kept.reserve(triangles.size());
  for (auto f : triangles) {
    for (auto& v : f) v = remap[v];
    if (f[0] != f[1] && f[1] != f[2] && f[0] != f[2]) kept.push_back(f);
  }
  vertices = std::move(merged);
  triangles = std::move(kept);
}

}  // namespace meltsim::geometry
