// The `box` scene: an axis-aligned box of plane walls; the fluid domain is the box itself.
#include <meltsim/geometry/builder.hpp>

#include "gmsh_session.hpp"

#include <gmsh.h>

namespace meltsim::geometry {

GeometryModel build_box(const BoxParams& p, const BuildOptions& options) {
  validate(p);
  GeometryModel model;
  const double size = p.size.minCoeff() / 4;
  gmsh_util::Session session("box", size);
  try {
    const int box = gmsh::model::occ::addBox(p.origin.x(), p.origin.y(), p.origin.z(), p.size.x(), p.size.y(), p.size.z());
    gmsh::model::occ::synchronize();
    gmsh::model::mesh::generate(options.fluid_domain ? 3 : 2);
    const double volume = p.size.prod();
    model.parts.push_back({"box", gmsh_util::boundary_mesh({box}, "box"), volume});
    if (options.fluid_domain) {
      model.fluid = gmsh_util::fluid_domain({box}, volume);
      if (!options.fluid_msh.empty()) gmsh_util::write_msh(options.fluid_msh);
    }
  } catch (...) {
    gmsh_util::rethrow_gmsh("building the box");
  }
  return model;
}

}  // namespace meltsim::geometry
