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
  // Merge vertices closer than `tolerance` and drop degenerate triangles (STL soups). Every
  // coordinate must be finite and within weld_range(tolerance), else std::out_of_range.
  void weld(double tolerance);
};

// The largest |coordinate| weld(tolerance) can grid: 2^62 cells of `tolerance` (its keys are 64-bit).
double weld_range(double tolerance);

}  // namespace meltsim::geometry
