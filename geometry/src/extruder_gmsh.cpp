// The single-screw extruder as gmsh OpenCASCADE solids: barrel (with optional feed-bush grooves and
// the hopper opening), screw (root of revolution + helical flights) and the fluid channel between.
// Helical parts are Frenet sweeps of a rectangle along an interpolating spline through the helix,
// as analytic_extruder.cpp assumes for their volumes.
#include "gmsh_session.hpp"

#include <meltsim/geometry/analytic.hpp>
#include <meltsim/geometry/builder.hpp>

#include <gmsh.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace meltsim::geometry {

namespace {
namespace occ = gmsh::model::occ;
using gmsh_util::DimTags;
constexpr double pi = std::numbers::pi;
constexpr int spline_points_per_turn = 20;

DimTags volumes(const std::vector<int>& tags) {
  DimTags dt;
  for (int t : tags) dt.emplace_back(3, t);
  return dt;
}

int single(const std::vector<int>& tags, const char* what) {
  if (tags.size() != 1)
    throw std::runtime_error(std::string(what) + " gave " + std::to_string(tags.size()) + " solids instead of one");
  return tags.front();
}

// A cylinder along x over [x0, x1].
int x_cylinder(double x0, double x1, double r) { return occ::addCylinder(x0, 0, 0, x1 - x0, 0, 0, r); }

// Sweeps the rectangle q in [q0, q1] (radial offset from the path), |v| <= w/2 (binormal) along the
// helix x = c t, (y, z) = a (cos(t + phi0), sin(t + phi0)), t in [t0, t1] with the Frenet frame.
int helical_sweep(double a, double c, double phi0, double t0, double t1, double q0, double q1, double w) {
  auto at = [&](double t, double q, double v) {
    // Helix point + q e_r + v B, with B = (a, c sin, -c cos) / L the binormal.
    const double L = std::hypot(a, c), s = std::sin(t + phi0), co = std::cos(t + phi0);
    return occ::addPoint(c * t + v * a / L, (a + q) * co + v * c * s / L, (a + q) * s - v * c * co / L);
  };
  const int n = std::max(4, static_cast<int>(std::ceil((t1 - t0) / (2 * pi) * spline_points_per_turn)));
  std::vector<int> path;
  for (int i = 0; i <= n; ++i) path.push_back(at(t0 + (t1 - t0) * i / n, 0, 0));
  const int spline = occ::addSpline(path);
  const int wire = occ::addWire({spline});
  const std::vector<int> corners{at(t0, q0, -w / 2), at(t0, q1, -w / 2), at(t0, q1, w / 2), at(t0, q0, w / 2)};
  std::vector<int> sides;
  for (int i = 0; i < 4; ++i) sides.push_back(occ::addLine(corners[i], corners[(i + 1) % 4]));
  const int profile = occ::addPlaneSurface({occ::addCurveLoop(sides)});
  DimTags out;
  occ::addPipe({{2, profile}}, wire, out, "Frenet");
  // Drop the construction entities, they would be meshed otherwise.
  occ::remove({{2, profile}, {1, spline}}, true);
  for (auto [dim, tag] : out)
    if (dim == 3) return tag;
  throw std::runtime_error("the helical sweep gave no solid");
}

// Screw: root of revolution (extended past both ends) fused with the flights, then cut to the tip
// cylinder over [0, L]: the tip is exactly cylindrical and the ends flat.
int build_screw(const ExtruderParams& p) {
  const auto& s = p.screw;
  const double R = p.barrel.diameter / 2, Rt = R - s.clearance, L = s.length();
  const double rf = R - s.channel_depth_feed, rm = R - s.channel_depth_metering;
  const double x1 = s.zone_feed, x2 = x1 + s.zone_compression, ext = s.flight_width + 0.1 * s.pitch;
  std::vector<int> pieces{x_cylinder(-ext, x1, rf), occ::addCone(x1, 0, 0, x2 - x1, 0, 0, rf, rm),
                          x_cylinder(x2, L + ext, rm)};
  // Flights: the path at the tip radius (flight_width is the normal width there); the rectangle
  // reaches from below the lowest root (corners included) to beyond the tip.
  const double c = s.pitch / (2 * pi), cosb = c / std::hypot(Rt, c), w = s.flight_width;
  const double r_low = std::min(rf, rm);
  const double q0 = std::sqrt(r_low * r_low - std::pow(w / 2 * cosb, 2)) - 0.1 * r_low - Rt;
  const double q1 = 0.5 * s.channel_depth_metering;
  for (int k = 0; k < s.flights; ++k)
    pieces.push_back(helical_sweep(Rt, c, 2 * pi * k / s.flights, -ext / c, (L + ext) / c, q0, q1, w));
  const int body = single(gmsh_util::fuse(pieces), "fusing the screw root and flights");
  return single(gmsh_util::intersect({body}, {x_cylinder(0, L, Rt)}), "trimming the screw to its tip cylinder");
}

// Feed-bush groove tools over x in [-margin, grooves_length] (beyond the barrel's end when the
// grooves run its full length), reaching from inside the bore to the groove bottom.
std::vector<int> build_groove_tools(const ExtruderParams& p) {
  const auto& b = p.barrel;
  const auto& g = b.grooves;
  if (!g.active()) return {};
  const double R = b.diameter / 2, m = g.width + g.depth;
  const double x0 = -m, x1 = b.grooves_length >= b.length ? b.length + m : b.grooves_length;
  std::vector<int> tools;
  if (g.pattern == GroovePattern::axial || g.helix_angle == 0) {
    const double inner = std::sqrt(R * R - g.width * g.width / 4) - 0.5 * g.depth;
    for (int k = 0; k < g.count; ++k) {
      const int box = occ::addBox(x0, inner, -g.width / 2, x1 - x0, R + g.depth - inner, g.width);
      occ::rotate({{3, box}}, 0, 0, 0, 1, 0, 0, 2 * pi * k / g.count);
      tools.push_back(box);
    }
    return tools;
  }
  // Helical: path at mid depth, helix angle at the bore surface (as the analytic area assumes).
  const double a = R + g.depth / 2, c = R / std::tan(g.helix_angle), cosb = c / std::hypot(a, c);
  const double q0 = std::sqrt(R * R - std::pow(g.width / 2 * cosb, 2)) - 0.5 * g.depth - a;
  const double q1 = g.depth / 2;
  std::vector<int> sweeps;
  for (int k = 0; k < g.count; ++k)
    sweeps.push_back(helical_sweep(a, c, 2 * pi * k / g.count, (x0 - m) / c, (x1 + m) / c, q0, q1, g.width));
  // Flat ends: keep the sweeps between x0 and x1.
  return gmsh_util::intersect(sweeps, {x_cylinder(x0, x1, R + g.depth + g.width)});
}

// Barrel: tube minus the groove tools minus the hopper opening. `grooves` is replaced by copies
// of the tools (the fluid needs them; cut() consumes its tools).
int build_barrel(const ExtruderParams& p, std::vector<int>& grooves) {
  const auto& b = p.barrel;
  const auto& h = p.hopper;
  const double R = b.diameter / 2, Ro = R + b.wall_thickness, m = b.wall_thickness;
  const int tube = single(gmsh_util::cut({x_cylinder(0, b.length, Ro)}, {x_cylinder(-m, b.length + m, R)}),
                          "boring the barrel");
  // The hopper box starts above the bore's z where |y| = w/2, ends above the barrel.
  const double z0 = 0.5 * std::sqrt(R * R - h.width * h.width / 4);
  const double hx0 = h.position > 0 ? h.position : -m;
  const double hx1 = h.position + h.length < b.length ? h.position + h.length : b.length + m;
  const int hopper = occ::addBox(hx0, -h.width / 2, z0, hx1 - hx0, h.width, Ro + m - z0);
  std::vector<int> tools = grooves;
  tools.push_back(hopper);
  DimTags copies;
  occ::copy(volumes(grooves), copies);
  const int barrel = single(gmsh_util::cut({tube}, tools), "cutting the barrel's grooves and hopper");
  grooves.clear();
  for (auto [dim, tag] : copies) grooves.push_back(tag);
  return barrel;
}

// Fluid: (bore + grooves) over [0, screw length] minus the screw (kept).
int build_fluid(const ExtruderParams& p, int screw, const std::vector<int>& grooves) {
  const double R = p.barrel.diameter / 2, L = p.screw.length(), m = p.barrel.wall_thickness;
  std::vector<int> outer{x_cylinder(-m, L + m, R)};
  outer.insert(outer.end(), grooves.begin(), grooves.end());
  const int fused = single(gmsh_util::fuse(outer), "fusing the bore and the grooves");
  const int channel = single(gmsh_util::intersect({fused}, {x_cylinder(0, L, R + m)}), "trimming the bore");
  return single(gmsh_util::cut({channel}, {screw}, /*remove_tools=*/false), "cutting the screw from the bore");
}
}  // namespace

GeometryModel build_extruder(const ExtruderParams& p, const BuildOptions& options) {
  validate(p);
  gmsh_util::Session session("extruder", p.mesh_size);
  GeometryModel model;
  std::string step = "building the screw";
  try {
    const int screw = build_screw(p);
    step = "building the barrel";
    std::vector<int> grooves = build_groove_tools(p);
    const int barrel = build_barrel(p, grooves);
    int fluid = -1;
    if (options.fluid_domain) {
      step = "building the fluid channel";
      fluid = build_fluid(p, screw, grooves);
    } else if (!grooves.empty()) {
      occ::remove(volumes(grooves), true);
    }
    occ::synchronize();

    step = "meshing the surfaces";
    gmsh::model::mesh::generate(2);
    model.parts.push_back({"barrel", gmsh_util::boundary_mesh({barrel}, "barrel"), analytic::barrel_volume(p)});
    model.parts.push_back({"screw", gmsh_util::boundary_mesh({screw}, "screw"), analytic::screw_volume(p)});
    if (options.fluid_domain) {
      step = "meshing the fluid channel";
      // Only the fluid gets tetrahedra; its faces may be shared with the screw's, so keep those.
      gmsh::model::removeEntities({{3, barrel}, {3, screw}}, /*recursive=*/false);
      gmsh::model::mesh::generate(3);
      FluidDomain f;
      f.boundary = gmsh_util::boundary_mesh({fluid}, "fluid");
      const auto stats = gmsh_util::volume_mesh_stats({fluid});
      f.mesh_volume = stats.volume;
      f.tetrahedra = stats.tetrahedra;
      f.nodes = stats.nodes;
      f.analytic_volume = analytic::screw_channel_volume(p);
      model.fluid = std::move(f);
      if (!options.fluid_msh.empty()) {
        step = "writing " + options.fluid_msh.string();
        gmsh::model::setPhysicalName(3, gmsh::model::addPhysicalGroup(3, {fluid}), "fluid");
        gmsh_util::write_msh(options.fluid_msh);
      }
    }
  } catch (const std::string&) {
    gmsh_util::rethrow_gmsh(step);
  }
  return model;
}

}  // namespace meltsim::geometry
