#pragma once
// Parametric parts -> gmsh OpenCASCADE solids -> surface meshes (and the fluid volume mesh).
// gmsh keeps global state: builders serialise on a process-wide lock, one model at a time.
#include <meltsim/geometry/model.hpp>
#include <meltsim/geometry/params.hpp>

#include <filesystem>

namespace meltsim::geometry {

struct BuildOptions {
  bool fluid_domain = true;                 // also build and mesh the fluid region (3D)
  std::filesystem::path fluid_msh;          // write the fluid volume mesh here when not empty
};

GeometryModel build_apparatus(const ApparatusParams& p, const BuildOptions& options = {});
GeometryModel build_extruder(const ExtruderParams& p, const BuildOptions& options = {});
GeometryModel build_box(const BoxParams& p, const BuildOptions& options = {});

}  // namespace meltsim::geometry
