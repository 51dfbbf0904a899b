#pragma once
// Topological and geometric checks of a part's surface (CGAL Polygon_mesh_processing behind it).
#include <meltsim/geometry/triangle_mesh.hpp>

namespace meltsim::geometry {

struct MeshReport {
  std::size_t triangles = 0;
  bool closed = false;               // every edge shared by exactly two triangles
  bool outward_oriented = false;     // normals point out of the enclosed volume
  std::size_t self_intersections = 0;  // pairs of intersecting (non-adjacent) triangles
  double volume = 0;                 // m^3, enclosed volume (0 when not closed)
  double area = 0;                   // m^2
};

MeshReport check_mesh(const TriangleMesh& mesh);

// Make a closed mesh bound its volume with outward normals (gmsh may emit inward surfaces).
// Returns false when the mesh is not closed, in which case it is left unchanged.
bool orient_outward(TriangleMesh& mesh);

}  // namespace meltsim::geometry
