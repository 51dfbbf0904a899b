// The melting apparatus (paper, section 3): ring (smooth / axial / helical grooves), prechamber, stamp.
#include <meltsim/geometry/analytic.hpp>
#include <meltsim/geometry/builder.hpp>

#include "gmsh_session.hpp"

#include <gmsh.h>

#include <cmath>
#include <numbers>

namespace meltsim::geometry {

namespace occ = gmsh::model::occ;
using gmsh_util::DimTags;

namespace {

// Grooves are cut from a little outside the ring to their depth, and run past both ring faces.
constexpr double kOvershoot = 0.002;
// Element size of the flat parts' planes and straight edges, in units of the mesh size.
constexpr double kFlatSize = 8;

// Rotation about the ring's axis (x, through (0, 0, -R)) that moves angle 0 (the top, +z) to phi,
// phi counted from +z towards +y.
void rotate_about_ring_axis(const DimTags& dt, double R, double phi) {
  occ::rotate(dt, 0, 0, -R, 1, 0, 0, -phi);
}

// One groove tool at angle 0: a rectangular profile swept along the groove's centre line at mid depth.
int groove_tool(double R, double W, const GrooveParams& g) {
  const double a = R - g.depth / 2;          // sweep path radius
  const double x0 = -W / 2 - g.width - kOvershoot, x1 = W / 2 + g.width + kOvershoot;
  const double inward = g.depth / 2, outward = g.depth / 2 + kOvershoot;
  if (g.pattern == GroovePattern::axial || g.helix_angle == 0) {
    const int box = occ::addBox(x0, -g.width / 2, -R + (a - inward), x1 - x0, g.width, inward + outward);
    return box;
  }
  // Helix x = lead * phi, at radius a; lead chosen so that the angle at the outer surface is helix_angle.
  const double lead = R / std::tan(g.helix_angle);
  auto at = [&](double x, double r) {
    const double phi = x / lead;
    return Vec3(x, r * std::sin(phi), -R + r * std::cos(phi));
  };
  const int points = 16;  // interpolating spline; the volume error is ~1e-6 at this count
  std::vector<int> tags;
  for (int i = 0; i < points; ++i) {
    const Vec3 p = at(x0 + (x1 - x0) * i / (points - 1), a);
    tags.push_back(occ::addPoint(p.x(), p.y(), p.z()));
  }
  const int wire = occ::addWire({occ::addSpline(tags)});
  // Profile in the plane normal to the path at its start: one side radial (the Frenet normal of a
  // helix points to the axis, so the profile keeps a radial side all along the sweep).
  const double phi = x0 / lead;
  const Vec3 start = at(x0, a);
  const Vec3 tangent = Vec3(lead, a * std::cos(phi), -a * std::sin(phi)).normalized();
  const Vec3 radial(0, std::sin(phi), std::cos(phi));
  const Vec3 binormal = tangent.cross(radial);
  auto corner = [&](double u, double v) {
    const Vec3 c = start + u * radial + v * binormal;
    return occ::addPoint(c.x(), c.y(), c.z());
  };
  const int c1 = corner(-inward, -g.width / 2), c2 = corner(-inward, g.width / 2),
            c3 = corner(outward, g.width / 2), c4 = corner(outward, -g.width / 2);
  const int loop = occ::addCurveLoop(
      {occ::addLine(c1, c2), occ::addLine(c2, c3), occ::addLine(c3, c4), occ::addLine(c4, c1)});
  const int profile = occ::addPlaneSurface({loop});
  DimTags pipe;
  occ::addPipe({{2, profile}}, wire, pipe, "Frenet");
  for (auto [dim, tag] : pipe)
    if (dim == 3) return tag;
  throw std::runtime_error("the helical groove sweep produced no solid");
}

int make_ring(const ApparatusParams& p) {
  const double R = p.ring.diameter / 2, W = p.ring.width;
  const int outer = occ::addCylinder(-W / 2, 0, -R, W, 0, 0, R);
  const int bore = occ::addCylinder(-W / 2, 0, -R, W, 0, 0, p.ring.inner_diameter / 2);
  std::vector<int> ring = gmsh_util::cut({outer}, {bore});
  const auto& g = p.ring.grooves;
  if (g.active()) {
    const int first = groove_tool(R, W, g);
    std::vector<int> tools{first};
    for (int i = 1; i < g.count; ++i) {
      DimTags copy;
      occ::copy({{3, first}}, copy);
      rotate_about_ring_axis(copy, R, 2 * std::numbers::pi * i / g.count);
      tools.push_back(copy.front().second);
    }
    ring = gmsh_util::cut(ring, tools);
  }
  if (ring.size() != 1) throw std::runtime_error("the grooved ring is not a single solid");
  return ring.front();
}

// A rectangular tube around the channel whose walls end `gap` above the ring's surface.
int make_prechamber(const ApparatusParams& p) {
  const auto& c = p.prechamber;
  const double R = p.ring.diameter / 2, t = c.wall_thickness;
  const double X = c.depth + 2 * t, Y = c.width + 2 * t;
  const double z_low = std::sqrt((R + c.gap) * (R + c.gap) - Y * Y / 4) - R - 0.001;
  const int outer = occ::addBox(-X / 2, -Y / 2, z_low, X, Y, c.height - z_low);
  const int inner = occ::addBox(-c.depth / 2, -c.width / 2, z_low - 0.001, c.depth, c.width, c.height - z_low + 0.002);
  std::vector<int> tube = gmsh_util::cut({outer}, {inner});
  const int envelope = occ::addCylinder(-X, 0, -R, 2 * X, 0, 0, R + c.gap);
  tube = gmsh_util::cut(tube, {envelope});
  if (tube.size() != 1) throw std::runtime_error("the prechamber is not a single solid");
  return tube.front();
}

int make_stamp(const ApparatusParams& p) {
  const auto& c = p.prechamber;
  return occ::addBox(-c.depth / 2, -c.width / 2, p.stamp.position, c.depth, c.width, p.stamp.thickness);
}

// The prechamber's inside from below the deepest groove to the top, minus the ring.
int make_fluid(const ApparatusParams& p) {
  const auto& c = p.prechamber;
  const double R = p.ring.diameter / 2;
  const double deepest = R - (p.ring.grooves.active() ? p.ring.grooves.depth : 0.0);
  const double z_low = std::sqrt(deepest * deepest - c.width * c.width / 4) - R - 0.001;
  const int box = occ::addBox(-c.depth / 2, -c.width / 2, z_low, c.depth, c.width, c.height - z_low);
  const int ring = make_ring(p);
  std::vector<int> fluid = gmsh_util::cut({box}, {ring});
  if (fluid.size() != 1) throw std::runtime_error("the apparatus fluid domain is not a single region");
  return fluid.front();
}

}  // namespace

GeometryModel build_apparatus(const ApparatusParams& p, const BuildOptions& options) {
  validate(p);
  GeometryModel model;
  {
    gmsh_util::Session session("apparatus", p.mesh_size);
    try {
      const int ring = make_ring(p);
      const int prechamber = make_prechamber(p);
      const int stamp = make_stamp(p);
      occ::synchronize();
      // The prechamber and the stamp are flat but where the prechamber's walls follow the ring.
      gmsh_util::coarsen_flat({prechamber, stamp}, p.mesh_size, kFlatSize * p.mesh_size);
      gmsh::model::mesh::generate(2);
      model.parts.push_back({"ring", gmsh_util::boundary_mesh({ring}, "ring"), analytic::ring_volume(p)});
      model.parts.push_back({"prechamber", gmsh_util::boundary_mesh({prechamber}, "prechamber"),
                             analytic::prechamber_volume(p)});
      model.parts.push_back({"stamp", gmsh_util::boundary_mesh({stamp}, "stamp"), analytic::stamp_volume(p)});
    } catch (...) {
      gmsh_util::rethrow_gmsh("building the apparatus parts");
    }
  }
  if (options.fluid_domain) {
    gmsh_util::Session session("apparatus-fluid", p.mesh_size);
    try {
      const int fluid = make_fluid(p);
      occ::synchronize();
      gmsh::model::mesh::generate(3);
      model.fluid = gmsh_util::fluid_domain(
          {fluid}, p.ring.grooves.active() ? 0.0 : analytic::apparatus_fluid_volume_smooth(p));
      if (!options.fluid_msh.empty()) gmsh_util::write_msh(options.fluid_msh);
    } catch (...) {
      gmsh_util::rethrow_gmsh("building the apparatus fluid domain");
    }
  }
  return model;
}

}  // namespace meltsim::geometry
