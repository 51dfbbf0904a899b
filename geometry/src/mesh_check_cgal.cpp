// CGAL stays in this file and surface_query_cgal.cpp: each costs ~30 s and 1.3 GB to compile.
#include <meltsim/geometry/mesh_check.hpp>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/boost/graph/helpers.h>

#include <iterator>
#include <vector>

namespace meltsim::geometry {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<K::Point_3>;
namespace PMP = CGAL::Polygon_mesh_processing;

// Builds a CGAL mesh; returns false if the triangles do not form an oriented 2-manifold
// (an edge used by more than two triangles, or two neighbours with opposite orientation).
bool to_surface_mesh(const TriangleMesh& m, SurfaceMesh& out) {
  std::vector<K::Point_3> points;
  points.reserve(m.vertices.size());
  for (const auto& v : m.vertices) points.emplace_back(v.x(), v.y(), v.z());
  std::vector<std::array<std::size_t, 3>> faces;
  faces.reserve(m.triangles.size());
  for (const auto& t : m.triangles) faces.push_back({t[0], t[1], t[2]});
  if (!PMP::is_polygon_soup_a_polygon_mesh(faces)) return false;
  PMP::polygon_soup_to_polygon_mesh(points, faces, out);
  return true;
}

bool edges_closed(const TriangleMesh& m) {
  // Every undirected edge exactly twice, once in each direction.
  std::vector<std::pair<std::uint64_t, int>> edges;
  edges.reserve(3 * m.triangles.size());
  for (const auto& t : m.triangles)
    for (int e = 0; e < 3; ++e) {
      std::uint64_t a = t[e], b = t[(e + 1) % 3];
      edges.emplace_back(a < b ? (a << 32 | b) : (b << 32 | a), a < b ? 1 : -1);
    }
  std::sort(edges.begin(), edges.end());
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    int balance = 0;
    while (j < edges.size() && edges[j].first == edges[i].first) balance += edges[j++].second;
    if (j - i != 2 || balance != 0) return false;
    i = j;
  }
  return !m.triangles.empty();
}
}  // namespace

MeshReport check_mesh(const TriangleMesh& mesh) {
  MeshReport r;
  r.triangles = mesh.triangles.size();
  r.area = mesh.area();
  r.closed = edges_closed(mesh);
  SurfaceMesh sm;
  if (r.closed && to_surface_mesh(mesh, sm) && CGAL::is_closed(sm)) {
    r.outward_oriented = PMP::is_outward_oriented(sm);
    r.volume = PMP::volume(sm);
    std::vector<std::pair<SurfaceMesh::Face_index, SurfaceMesh::Face_index>> pairs;
    PMP::self_intersections(sm, std::back_inserter(pairs));
    r.self_intersections = pairs.size();
  } else {
    r.closed = false;
  }
  return r;
}

bool orient_outward(TriangleMesh& mesh) {
  std::vector<K::Point_3> points;
  points.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) points.emplace_back(v.x(), v.y(), v.z());
  std::vector<std::array<std::size_t, 3>> faces;
  faces.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) faces.push_back({t[0], t[1], t[2]});
  // Make the soup consistently oriented (gmsh surfaces come in either orientation) ...
  if (!PMP::orient_polygon_soup(points, faces)) return false;
  SurfaceMesh sm;
  PMP::polygon_soup_to_polygon_mesh(points, faces, sm);
  if (!CGAL::is_closed(sm)) return false;
  // ... then make every connected component bound its volume from outside.
  PMP::orient_to_bound_a_volume(sm);
  TriangleMesh out;
  out.vertices.reserve(sm.number_of_vertices());
  for (auto v : sm.vertices()) {
    const auto& p = sm.point(v);
    out.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  for (auto f : sm.faces()) {
    std::array<std::uint32_t, 3> t{};
    int i = 0;
    for (auto v : CGAL::vertices_around_face(sm.halfedge(f), sm)) t[i++] = static_cast<std::uint32_t>(v.idx());
    out.triangles.push_back(t);
  }
  mesh = std::move(out);
  return true;
}

}  // namespace meltsim::geometry
