// CGAL stays in this file and mesh_check_cgal.cpp: each costs ~30 s and 1.3 GB to compile.
#include <meltsim/geometry/surface_query.hpp>

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/boost/graph/helpers.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace meltsim::geometry {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<K::Point_3>;
using Side = CGAL::Side_of_triangle_mesh<SurfaceMesh, K>;
using Tree = Side::AABB_tree;  // one tree serves both the inside test and the distance queries

// Faces are added in triangle order, so a face's index is the triangle's index.
SurfaceMesh to_surface_mesh(const TriangleMesh& m) {
  SurfaceMesh sm;
  sm.reserve(m.vertices.size(), 3 * m.triangles.size() / 2, m.triangles.size());
  for (const auto& v : m.vertices) sm.add_vertex(K::Point_3(v.x(), v.y(), v.z()));
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    const auto& f = m.triangles[t];
    if (f[0] >= m.vertices.size() || f[1] >= m.vertices.size() || f[2] >= m.vertices.size())
      throw std::invalid_argument("SurfaceQuery: triangle " + std::to_string(t) + " has a bad vertex index");
    const auto face = sm.add_face(SurfaceMesh::Vertex_index(f[0]), SurfaceMesh::Vertex_index(f[1]),
                                  SurfaceMesh::Vertex_index(f[2]));
    if (face == SurfaceMesh::null_face())
      throw std::invalid_argument("SurfaceQuery: triangle " + std::to_string(t) +
                                  " makes the surface non-manifold or inconsistently oriented");
  }
  if (m.triangles.empty() || !CGAL::is_closed(sm))
    throw std::invalid_argument("SurfaceQuery: the mesh is not closed");
  return sm;
}

Vec3 to_vec(const K::Point_3& p) { return {p.x(), p.y(), p.z()}; }
K::Point_3 to_point(const Vec3& p) { return {p.x(), p.y(), p.z()}; }
}  // namespace

struct SurfaceQuery::Impl {
  // Members refer to each other (tree -> mesh, side -> tree): Impl never moves, only its pointer.
  SurfaceMesh mesh;
  Tree tree;
  Side side;

  explicit Impl(const TriangleMesh& m)
      : mesh(to_surface_mesh(m)), tree(faces(mesh).first, faces(mesh).second, mesh), side(built(tree)) {}

  // Build before the first query: lazy builds inside const calls would be racy without
  // CGAL_HAS_THREADS, and would make the first queries slow.
  static const Tree& built(Tree& t) {
    t.build();
    t.accelerate_distance_queries();
    return t;
  }
};

SurfaceQuery::SurfaceQuery(const TriangleMesh& closed_mesh) : impl_(std::make_unique<Impl>(closed_mesh)) {}
SurfaceQuery::~SurfaceQuery() = default;
SurfaceQuery::SurfaceQuery(SurfaceQuery&&) noexcept = default;
SurfaceQuery& SurfaceQuery::operator=(SurfaceQuery&&) noexcept = default;

bool SurfaceQuery::inside(const Vec3& p) const {
  return impl_->side(to_point(p)) != CGAL::ON_UNBOUNDED_SIDE;
}

double SurfaceQuery::signed_distance(const Vec3& p) const {
  const double d = std::sqrt(impl_->tree.squared_distance(to_point(p)));
  return inside(p) ? -d : d;
}

Vec3 SurfaceQuery::closest_point(const Vec3& p) const {
  return to_vec(impl_->tree.closest_point(to_point(p)));
}

std::pair<Vec3, std::size_t> SurfaceQuery::closest_point_and_triangle(const Vec3& p) const {
  const auto [point, face] = impl_->tree.closest_point_and_primitive(to_point(p));
  return {to_vec(point), static_cast<std::size_t>(face.idx())};
}

}  // namespace meltsim::geometry
