#pragma once
// Geometry of sphere-wall contact against a static triangle-mesh part (body frame): a uniform-grid
// broad phase and a closest-feature narrow phase that reports each touching face, edge or corner once.
#include <meltsim/geometry/triangle_mesh.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace meltsim::solver::dem {

struct MeshContact {
  std::uint32_t triangle;   // a triangle the contact point lies on (stable id for contact history)
  geometry::Vec3 point;     // closest point on the surface (body frame)
  geometry::Vec3 normal;    // unit, from the wall towards the sphere centre
  double overlap;           // radius - distance (> 0 for a contact)
};

// A static wall made of a closed, outward-oriented triangle mesh. All queries are const, keep no
// state and do not allocate when the output vectors have capacity, so threads may share one wall.
//
// Contact rule, for a sphere (centre p, radius r); only triangles closer than r are looked at:
//  * Inside: let q* be the nearest surface point and N the angle-weighted pseudo-normal there (face
//    normal on a face, the sum over incident triangles on an edge/corner). If (p - q*).N < 0 the
//    centre is inside the solid (deep penetration, depth < r): ONE contact at q*, overlap r + depth,
//    normal pointing out of the solid (the outward face normal when q* is on a face), so the particle
//    is pushed back out rather than further in.
//  * Outside: walls are one-sided, a triangle counts only when p is on its outward side. A face
//    interior contact is always kept (normal = face normal). An edge/corner contact at q is dropped
//    when q also lies on another candidate whose closest point to p is elsewhere (so q is not a local
//    minimum of the distance: a neighbour's face or edge contact covers it), and contacts at the same
//    point (within 1e-9 r) are merged into one, reported on the lowest triangle id. So a sphere on a
//    coplanar or convex edge/corner gets one contact, and one in a concave corner gets one per face.
//    Edge/corner normal = (p - q) / |p - q|.
class MeshWall {
 public:
  // Bins the triangles in a uniform grid of cell `bin_size` (body frame); the grid is capped at
  // kMaxCells cells (the bin grows for tiny bins on big parts). Degenerate triangles are never
  // returned. Throws std::invalid_argument on an empty mesh, a bad index or a non-positive bin.
  MeshWall(const geometry::TriangleMesh& mesh, double bin_size);

  // Candidate triangles within `reach` of point p (from the bins, exact bounding-box filter), each
  // once. Appends to `out` (does not clear it); use reach >= the sphere radius.
  void candidates(const geometry::Vec3& p, double reach, std::vector<std::uint32_t>& out) const;

  // Whether any triangle's bounding box lies within `reach` of p: false means every triangle is
  // farther than that.
  bool any_within(const geometry::Vec3& p, double reach) const;

  // Removes from `triangles` those at `reach` or farther from p (exact distance, not the box), keeping
  // the order; returns the distance from p to the nearest one left (infinity for none). With
  // `distances`, it is set to the distance from p of each triangle kept (same order); with
  // `nearest_dropped`, to the distance of the nearest one removed (infinity for none).
  double keep_within(const geometry::Vec3& p, double reach, std::vector<std::uint32_t>& triangles,
                     std::vector<double>* distances = nullptr, double* nearest_dropped = nullptr) const;

  // Contacts of a sphere (centre p, radius r) with the given candidate triangles, by the rule above:
  // appends to `out` and returns the number appended.
  std::size_t contacts(const geometry::Vec3& p, double r, const std::vector<std::uint32_t>& candidates,
                       std::vector<MeshContact>& out) const;

  const geometry::Aabb& bounds() const { return bounds_; }
  std::size_t triangles() const { return tri_.size(); }
  // A hash of the triangles (their count, order and vertices): a checkpoint made against another
  // mesh of the part (another meltsim's mesher) does not know this one's triangle ids.
  std::uint64_t fingerprint() const { return fingerprint_; }

  static constexpr std::size_t kMaxCells = std::size_t{1} << 22;

 private:
  // Precomputed for Ericson's closest-point test: two dot products per query, the rest is reuse.
  // Two cache lines, all the narrow phase reads of a triangle: it is bound by memory latency.
  struct alignas(64) Tri {
    geometry::Vec3 a, ab, ac, n;   // vertex a, edges a->b and a->c, unit outward normal
    double abab, abac, acac;       // ab.ab, ab.ac, ac.ac
    double d;                      // n.a: the plane is n.x = d
  };
  struct Box {
    geometry::Vec3 lo, hi;
  };
  static double box_distance2(const Box& b, const geometry::Vec3& p);  // 0 inside
  // Whether q (on triangle t, closest to p) lies on another of the `count` triangles `list` whose
  // closest point to p is elsewhere; at[e]: that closest point of list[e] if known (else null).
  // list[first] is tried first (the likeliest; any index, or `count` or more for none).
  bool covered(std::uint32_t t, const geometry::Vec3& q, const geometry::Vec3& p, const std::uint32_t* list,
               const geometry::Vec3* at, std::size_t count, std::size_t first, double tol2) const;

  std::vector<Tri> tri_;
  std::vector<Box> box_;
  // The angles each triangle spans at its corners a, b, c: a contact on a corner weighs the
  // triangle's normal by its angle there (two atan2 a corner contact, 1.3 % of the pressed
  // apparatus bed when computed at each contact).
  std::vector<std::array<double, 3>> corners_;
  geometry::Aabb bounds_;
  std::uint64_t fingerprint_ = 0;
  double eps_ = 0;                         // absolute round-off scale of the part
  geometry::Vec3 origin_;                  // grid corner
  double inv_bin_ = 0;
  std::array<int, 3> dims_{};
  std::vector<std::uint32_t> cell_start_;  // CSR: cell c holds cell_item_[cell_start_[c] .. [c + 1])
  std::vector<std::uint32_t> cell_item_;
};

}  // namespace meltsim::solver::dem
