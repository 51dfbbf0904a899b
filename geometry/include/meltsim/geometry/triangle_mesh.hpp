#pragma once
// An indexed triangle surface: the form every part takes between geometry and solver.
#include <meltsim/geometry/types.hpp>

#include <vector>

namespace meltsim::geometry {

struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;

  std::size_t size() const { return triangles.size(); }
  Vec3 normal(std::size_t t) const;     // unit normal of triangle t (right-hand rule)
  double area() const;
  double signed_volume() const;         // divergence theorem; > 0 when outward oriented
  Aabb bounds() const;
  void flip();                          // reverse every triangle
  // Merge vertices closer than `tolerance` and drop degenerate triangles (STL soups).
  void weld(double tolerance);
};

}  // namespace meltsim::geometry
