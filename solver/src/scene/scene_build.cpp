// A scene's parts built (gmsh) or read from STL and checked (CGAL); problems become SceneErrors.
#include <meltsim/geometry/mesh_check.hpp>
#include <meltsim/geometry/stl.hpp>
#include <meltsim/solver/scene_geometry.hpp>

namespace meltsim::solver {

namespace g = meltsim::geometry;

namespace {

// One STL part: read, scaled, checked closed, oriented outward.
g::Part read_part(const StlSceneParams::PartFile& f, double scale, std::size_t index) {
  const std::string key = "geometry.parts[" + std::to_string(index) + "].file";
  g::TriangleMesh mesh;
  try {
    mesh = g::read_stl(f.file, 1e-9 / scale);
  } catch (const g::StlError& e) {
    throw SceneError(key, e.what());
  }
  for (auto& v : mesh.vertices) v *= scale;
  const g::MeshReport r = g::check_mesh(mesh);
  if (!r.closed) throw SceneError(key, f.file.string() + " is not a closed mesh (open or non-manifold edges); parts must enclose a volume");
  if (!g::orient_outward(mesh)) throw SceneError(key, f.file.string() + " cannot be oriented to bound a volume");
  return {f.name, std::move(mesh), 0.0};
}

}  // namespace

g::GeometryModel build_geometry(const Scene& scene, const g::BuildOptions& options) {
  const GeometrySpec spec = geometry_spec(scene);
  if (const auto* p = std::get_if<g::ApparatusParams>(&spec)) return g::build_apparatus(*p, options);
  if (const auto* p = std::get_if<g::ExtruderParams>(&spec)) return g::build_extruder(*p, options);
  if (const auto* p = std::get_if<g::BoxParams>(&spec)) return g::build_box(*p, options);
  const auto& s = std::get<StlSceneParams>(spec);
  g::GeometryModel model;
  for (std::size_t i = 0; i < s.parts.size(); ++i) model.parts.push_back(read_part(s.parts[i], s.scale, i));
  return model;
}

}  // namespace meltsim::solver
