#pragma once
// What the geometry module hands to the solver and to the writers: parts as triangle meshes, with
// the analytic volume from the parameters so the mesh can be checked against it.
#include <meltsim/geometry/triangle_mesh.hpp>

#include <optional>
#include <string>
#include <vector>

namespace meltsim::geometry {

struct Part {
  std::string name;            // "ring", "prechamber", "stamp", "barrel", "screw", "box", ...
  TriangleMesh mesh;           // closed, outward oriented, metres
  double analytic_volume = 0;  // m^3 from the parameters; 0 when none is known (user meshes)
};

struct FluidDomain {
  TriangleMesh boundary;       // closed surface of the fluid region (for inside tests)
  double mesh_volume = 0;      // m^3, sum of the tetrahedra of the volume mesh
  double analytic_volume = 0;  // m^3; 0 when none is known
  std::size_t tetrahedra = 0;
  std::size_t nodes = 0;
};

struct GeometryModel {
  std::vector<Part> parts;
  std::optional<FluidDomain> fluid;
  const Part* find(const std::string& name) const {
    for (const auto& p : parts)
      if (p.name == name) return &p;
    return nullptr;
  }
};

}  // namespace meltsim::geometry
