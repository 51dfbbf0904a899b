#pragma once
// A mesh part's surface known from its parameters, for sphere contacts without its triangles:
// where it answers (covers), Walls asks it instead of the mesh. Contacts follow MeshWall's rule
// (mesh_wall.hpp): one per face touched where the face's nearest point lies on it, one per edge
// where the edge is nearest, a centre inside the solid one contact pushed out through the nearest
// face. Feature ids (the contacts' history keys) follow the part's triangle ids.
#include <meltsim/solver/dem/mesh_wall.hpp>

#include <cstdint>
#include <vector>

namespace meltsim::solver::dem {

class ExactSurface {
 public:
  virtual ~ExactSurface() = default;
  // Whether this surface gives all contacts of a sphere at p (body frame) of radius r.
  virtual bool covers(const geometry::Vec3& p, double r) const = 0;
  // Appends the sphere's contacts, each feature numbered from first_feature(); returns how many.
  virtual std::size_t contacts(const geometry::Vec3& p, double r, std::vector<MeshContact>& out) const = 0;
  virtual std::uint32_t features() const = 0;
  void number_features_from(std::uint32_t first) { first_ = first; }
  std::uint32_t first_feature() const { return first_; }

 protected:
  std::uint32_t first_ = 0;
};

}  // namespace meltsim::solver::dem
