#pragma once
// Private to the geometry module: RAII around gmsh's global state, and mesh extraction.
// Include only from the *_gmsh.cpp builders.
#include <meltsim/geometry/model.hpp>

#include <filesystem>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace meltsim::geometry::gmsh_util {

using DimTags = std::vector<std::pair<int, int>>;

// One gmsh model at a time, quiet, single threaded (repeatable meshes). Finalizes on destruction.
class Session {
 public:
  explicit Session(const std::string& model_name, double mesh_size);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

 private:
  std::unique_lock<std::mutex> lock_;
};

// Rethrows gmsh's std::string exceptions (and OCC failures) as std::runtime_error with context.
[[noreturn]] void rethrow_gmsh(const std::string& what_was_done);

// Boolean helpers that return the resulting volume tags.
std::vector<int> cut(const std::vector<int>& objects, const std::vector<int>& tools, bool remove_tools = true);
std::vector<int> fuse(const std::vector<int>& objects);
std::vector<int> intersect(const std::vector<int>& objects, const std::vector<int>& tools);

double occ_volume(int volume_tag);     // exact BRep volume (before meshing)

// Before mesh::generate: the planar faces of the given volumes, and their straight edges that lie
// between planar faces only, get elements of `coarse` size; everything else (curved faces and the
// edges that bound them, other volumes) keeps `fine`. A plane is
// exact at any element size, and a wall made of few large triangles costs the contact search far
// less. Call after occ::synchronize(); lasts until the session ends.
void coarsen_flat(const std::vector<int>& volume_tags, double fine, double coarse);

// After mesh::generate(2 or 3): the triangles on the boundary of the given volumes, with shared
// nodes merged, oriented outward (CGAL). Throws when the result is not closed.
TriangleMesh boundary_mesh(const std::vector<int>& volume_tags, const std::string& part_name);

// Tetrahedra count, node count and the sum of tetrahedron volumes of the given volumes.
struct VolumeMeshStats {
  std::size_t tetrahedra = 0, nodes = 0;
  double volume = 0;
};
VolumeMeshStats volume_mesh_stats(const std::vector<int>& volume_tags);

// After mesh::generate(3): the fluid region's boundary, tetrahedra count and volume.
FluidDomain fluid_domain(const std::vector<int>& volume_tags, double analytic_volume);

// Writes the current mesh as MSH 4.1 atomically (temporary file, then rename).
void write_msh(const std::filesystem::path& file);

}  // namespace meltsim::geometry::gmsh_util
