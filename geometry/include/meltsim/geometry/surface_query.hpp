#pragma once
// Fast point queries against one closed part: inside test, signed distance, closest point.
// Built once (CGAL AABB tree, distance queries accelerated); const queries are thread-safe.
#include <meltsim/geometry/triangle_mesh.hpp>

#include <memory>

namespace meltsim::geometry {

class SurfaceQuery {
 public:
  explicit SurfaceQuery(const TriangleMesh& closed_mesh);
  ~SurfaceQuery();
  SurfaceQuery(SurfaceQuery&&) noexcept;
  SurfaceQuery& operator=(SurfaceQuery&&) noexcept;

  bool inside(const Vec3& p) const;              // strictly inside or on the boundary
  double signed_distance(const Vec3& p) const;   // < 0 inside, > 0 outside, metres
  Vec3 closest_point(const Vec3& p) const;
  // Closest point and the index of the triangle it lies on.
  std::pair<Vec3, std::size_t> closest_point_and_triangle(const Vec3& p) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace meltsim::geometry
