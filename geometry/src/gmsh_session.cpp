#include "gmsh_session.hpp"

#include <meltsim/geometry/mesh_check.hpp>

#include <gmsh.h>

#include <array>
#include <set>
#include <cmath>
#include <stdexcept>
#include <unordered_map>

namespace meltsim::geometry::gmsh_util {

namespace {
std::mutex& gmsh_mutex() {
  static std::mutex m;
  return m;
}
std::vector<int> volumes_of(const DimTags& dt) {
  std::vector<int> v;
  for (auto [dim, tag] : dt)
    if (dim == 3) v.push_back(tag);
  return v;
}
DimTags as_volumes(const std::vector<int>& tags) {
  DimTags dt;
  for (int t : tags) dt.emplace_back(3, t);
  return dt;
}
}  // namespace

Session::Session(const std::string& model_name, double mesh_size) : lock_(gmsh_mutex()) {
  try {
    gmsh::initialize(0, nullptr, false);
    gmsh::option::setNumber("General.Terminal", 0);
    gmsh::option::setNumber("General.NumThreads", 1);
    gmsh::option::setNumber("Mesh.MaxNumThreads1D", 1);
    gmsh::option::setNumber("Mesh.MaxNumThreads2D", 1);
    gmsh::option::setNumber("Mesh.MaxNumThreads3D", 1);
    gmsh::option::setNumber("Mesh.MeshSizeMax", mesh_size);
    gmsh::option::setNumber("Mesh.MeshSizeMin", mesh_size / 4);
    // Curved faces get elements from their curvature too (keeps the chord error bounded).
    gmsh::option::setNumber("Mesh.MeshSizeFromCurvature", 12);
    gmsh::option::setNumber("Mesh.Binary", 0);
    gmsh::option::setNumber("Mesh.MshFileVersion", 4.1);
    gmsh::model::add(model_name);
  } catch (const std::string& e) {
    gmsh::finalize();
    throw std::runtime_error("gmsh initialisation failed: " + e);
  }
}

void coarsen_flat(const std::vector<int>& volume_tags, double fine, double coarse) {
  DimTags faces;
  gmsh::model::getBoundary(as_volumes(volume_tags), faces, false, false, false);
  std::set<std::pair<int, int>> flat;
  std::string type;
  for (auto [dim, tag] : faces) {
    tag = std::abs(tag);
    gmsh::model::getType(2, tag, type);
    if (type == "Plane") flat.emplace(2, tag);
    DimTags curves;
    gmsh::model::getBoundary({{2, tag}}, curves, false, false, false);
    for (auto [cdim, ctag] : curves) {
      // A line that bounds a curved face keeps the fine size: that face's elements span from it.
      gmsh::model::getType(1, std::abs(ctag), type);
      if (type != "Line") continue;
      std::vector<int> up, down;
      gmsh::model::getAdjacencies(1, std::abs(ctag), up, down);
      bool planes_only = true;
      for (int f : up) {
        gmsh::model::getType(2, f, type);
        planes_only = planes_only && type == "Plane";
      }
      if (planes_only) flat.emplace(1, std::abs(ctag));
    }
  }
  gmsh::option::setNumber("Mesh.MeshSizeMax", coarse);
  gmsh::model::mesh::setSizeCallback([flat, fine, coarse](int dim, int tag, double, double, double) {
    return flat.count({dim, tag}) ? coarse : fine;
  });
}

Session::~Session() {
  try {
    gmsh::finalize();
  } catch (...) {
  }
}

void rethrow_gmsh(const std::string& what_was_done) {
  try {
    throw;
  } catch (const std::string& e) {
    throw std::runtime_error("gmsh failed while " + what_was_done + ": " + e);
  } catch (const std::exception& e) {
    throw std::runtime_error("gmsh failed while " + what_was_done + ": " + e.what());
  }
}

std::vector<int> cut(const std::vector<int>& objects, const std::vector<int>& tools, bool remove_tools) {
  DimTags out;
  std::vector<DimTags> map;
  gmsh::model::occ::cut(as_volumes(objects), as_volumes(tools), out, map, -1, true, remove_tools);
  return volumes_of(out);
}

std::vector<int> fuse(const std::vector<int>& objects) {
  if (objects.size() < 2) return objects;
  DimTags out;
  std::vector<DimTags> map;
  DimTags first{{3, objects[0]}};
  DimTags rest = as_volumes(std::vector<int>(objects.begin() + 1, objects.end()));
  gmsh::model::occ::fuse(first, rest, out, map);
  return volumes_of(out);
}

std::vector<int> intersect(const std::vector<int>& objects, const std::vector<int>& tools) {
  DimTags out;
  std::vector<DimTags> map;
  gmsh::model::occ::intersect(as_volumes(objects), as_volumes(tools), out, map);
  return volumes_of(out);
}

double occ_volume(int volume_tag) {
  double v = 0;
  gmsh::model::occ::getMass(3, volume_tag, v);
  return v;
}

TriangleMesh boundary_mesh(const std::vector<int>& volume_tags, const std::string& part_name) {
  DimTags surfaces;
  gmsh::model::getBoundary(as_volumes(volume_tags), surfaces, /*combined=*/true, /*oriented=*/false,
                           /*recursive=*/false);
  // All node coordinates at once: per-node look-ups are slow on large meshes.
  std::vector<std::size_t> node_tags;
  std::vector<double> coords, params;
  gmsh::model::mesh::getNodes(node_tags, coords, params, -1, -1, false, false);
  std::unordered_map<std::size_t, std::size_t> position;
  position.reserve(node_tags.size());
  for (std::size_t i = 0; i < node_tags.size(); ++i) position.emplace(node_tags[i], i);
  TriangleMesh mesh;
  std::unordered_map<std::size_t, std::uint32_t> index;  // gmsh node tag -> vertex
  auto vertex_of = [&](std::size_t tag) {
    auto it = index.find(tag);
    if (it != index.end()) return it->second;
    const std::size_t i = position.at(tag);
    auto id = static_cast<std::uint32_t>(mesh.vertices.size());
    mesh.vertices.emplace_back(coords[3 * i], coords[3 * i + 1], coords[3 * i + 2]);
    index.emplace(tag, id);
    return id;
  };
  for (auto [dim, tag] : surfaces) {
    std::vector<std::size_t> elems, nodes;
    gmsh::model::mesh::getElementsByType(2 /*3-node triangle*/, elems, nodes, std::abs(tag));
    for (std::size_t i = 0; i + 2 < nodes.size(); i += 3)
      mesh.triangles.push_back({vertex_of(nodes[i]), vertex_of(nodes[i + 1]), vertex_of(nodes[i + 2])});
  }
  if (!orient_outward(mesh))
    throw std::runtime_error("the surface mesh of part '" + part_name +
                             "' is not closed (the solid model has a gap or a non-manifold edge)");
  return mesh;
}

VolumeMeshStats volume_mesh_stats(const std::vector<int>& volume_tags) {
  VolumeMeshStats s;
  std::unordered_map<std::size_t, std::array<double, 3>> nodes;
  for (int v : volume_tags) {
    std::vector<std::size_t> ntags;
    std::vector<double> coords, params;
    gmsh::model::mesh::getNodes(ntags, coords, params, 3, v, /*includeBoundary=*/true, false);
    for (std::size_t i = 0; i < ntags.size(); ++i)
      nodes[ntags[i]] = {coords[3 * i], coords[3 * i + 1], coords[3 * i + 2]};
  }
  s.nodes = nodes.size();
  for (int v : volume_tags) {
    std::vector<std::size_t> elems, enodes;
    gmsh::model::mesh::getElementsByType(4 /*4-node tetrahedron*/, elems, enodes, v);
    s.tetrahedra += elems.size();
    for (std::size_t i = 0; i + 3 < enodes.size(); i += 4) {
      const auto& a = nodes.at(enodes[i]);
      const auto& b = nodes.at(enodes[i + 1]);
      const auto& c = nodes.at(enodes[i + 2]);
      const auto& d = nodes.at(enodes[i + 3]);
      Vec3 ab(b[0] - a[0], b[1] - a[1], b[2] - a[2]), ac(c[0] - a[0], c[1] - a[1], c[2] - a[2]),
          ad(d[0] - a[0], d[1] - a[1], d[2] - a[2]);
      s.volume += std::abs(ab.dot(ac.cross(ad))) / 6.0;
    }
  }
  return s;
}

FluidDomain fluid_domain(const std::vector<int>& volume_tags, double analytic_volume) {
  FluidDomain f;
  f.boundary = boundary_mesh(volume_tags, "fluid domain");
  const auto stats = volume_mesh_stats(volume_tags);
  f.mesh_volume = stats.volume;
  f.tetrahedra = stats.tetrahedra;
  f.nodes = stats.nodes;
  f.analytic_volume = analytic_volume;
  return f;
}

void write_msh(const std::filesystem::path& file) {
  auto tmp = file;
  tmp += ".tmp.msh";  // gmsh picks the format from the extension
  gmsh::write(tmp.string());
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    throw std::runtime_error("cannot write " + file.string() + ": " + ec.message());
  }
}

}  // namespace meltsim::geometry::gmsh_util
