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
#include <set>
#include <stdexcept>
#include <utility>

namespace meltsim::geometry {

namespace {
namespace occ = gmsh::model::occ;
using gmsh_util::DimTags;
constexpr double pi = std::numbers::pi;
constexpr int spline_points_per_turn = 20;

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
  const int turns = std::max(1, static_cast<int>(std::ceil((t1 - t0) / (2 * pi))));
  const int n = turns * spline_points_per_turn;
  std::vector<int> path;
  for (int i = 0; i <= n; ++i) path.push_back(at(t0 + (t1 - t0) * i / n, 0, 0));
  const int spline = occ::addSpline(path);
  // One spline keeps the path C2, but booleans with faces winding more than once around the axis
  // fail on the root's cone: split it (same curve) into one edge per turn.
  DimTags cuts, pieces;
  for (int i = spline_points_per_turn; i < n; i += spline_points_per_turn) cuts.emplace_back(0, path[i]);
  std::vector<int> edges{spline};
  if (!cuts.empty()) {
    std::vector<DimTags> map;
    occ::fragment({{1, spline}}, cuts, pieces, map);
    edges.clear();
    for (auto [dim, tag] : map[0]) edges.push_back(tag);
    // fragment() does not promise the order; the wire needs the edges head to tail.
    auto x_min = [](int curve) {
      double x0, y0, z0, x1, y1, z1;
      occ::getBoundingBox(1, curve, x0, y0, z0, x1, y1, z1);
      return x0;
    };
    std::sort(edges.begin(), edges.end(), [&](int a, int b) { return x_min(a) < x_min(b); });
  }
  const int wire = occ::addWire(edges);
  const std::vector<int> corners{at(t0, q0, -w / 2), at(t0, q1, -w / 2), at(t0, q1, w / 2), at(t0, q0, w / 2)};
  std::vector<int> sides;
  for (int i = 0; i < 4; ++i) sides.push_back(occ::addLine(corners[i], corners[(i + 1) % 4]));
  const int profile = occ::addPlaneSurface({occ::addCurveLoop(sides)});
  DimTags out;
  occ::addPipe({{2, profile}}, wire, out, "Frenet");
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
  // Root: one solid of revolution (a cylinder-cone-cylinder fuse would not merge into one).
  std::vector<int> outline;
  for (auto [x, r] : {std::pair{-ext, 0.0}, {L + ext, 0.0}, {L + ext, rm}, {x2, rm}, {x1, rf}, {-ext, rf}})
    outline.push_back(occ::addPoint(x, r, 0));
  std::vector<int> edges;
  for (std::size_t i = 0; i < outline.size(); ++i)
    edges.push_back(occ::addLine(outline[i], outline[(i + 1) % outline.size()]));
  DimTags revolved;
  occ::revolve({{2, occ::addPlaneSurface({occ::addCurveLoop(edges)})}}, 0, 0, 0, 1, 0, 0, 2 * pi, revolved);
  std::vector<int> pieces;
  for (auto [dim, tag] : revolved)
    if (dim == 3) pieces.push_back(tag);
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

// The bore with the feed-bush grooves over x in [-m, barrel length + m]: cut from the barrel and,
// trimmed to the screw, the fluid's outer surface. One fuse here instead of cutting the grooves
// from the barrel and fusing them with the fluid: booleans between helical sweeps cost seconds.
int build_cavity(const ExtruderParams& p) {
  const auto& b = p.barrel;
  const auto& g = b.grooves;
  const double R = b.diameter / 2, m = b.wall_thickness;
  std::vector<int> pieces{x_cylinder(-m, b.length + m, R)};
  if (!g.active()) return pieces.front();
  // Grooves from inside the bore (corners included) to the bottom; open at the feed end, flat at
  // grooves_length (unless they run the barrel's full length).
  const double x0 = -m, x1 = b.grooves_length >= b.length ? b.length + m : b.grooves_length;
  if (g.pattern == GroovePattern::axial || g.helix_angle == 0) {
    const double inner = std::sqrt(R * R - g.width * g.width / 4) - 0.5 * g.depth;
    for (int k = 0; k < g.count; ++k) {
      const int box = occ::addBox(x0, inner, -g.width / 2, x1 - x0, R + g.depth - inner, g.width);
      occ::rotate({{3, box}}, 0, 0, 0, 1, 0, 0, 2 * pi * k / g.count);
      pieces.push_back(box);
    }
  } else {
    // Path at mid depth, helix angle at the bore surface (as the analytic area assumes).
    const double a = R + g.depth / 2, c = R / std::tan(g.helix_angle), cosb = c / std::hypot(a, c);
    const double q0 = std::sqrt(R * R - std::pow(g.width / 2 * cosb, 2)) - 0.5 * g.depth - a;
    const double q1 = g.depth / 2, over = g.width + g.depth;  // the profile's axial half extent < over
    for (int k = 0; k < g.count; ++k) {
      const int sweep = helical_sweep(a, c, 2 * pi * k / g.count, (x0 - over) / c, (x1 + over) / c, q0, q1, g.width);
      // One at a time: trimming all sweeps in one boolean is ten times slower. (The grooves stay
      // inside the wall, validate() checks it.)
      pieces.push_back(single(gmsh_util::intersect({sweep}, {x_cylinder(x0, x1, R + m)}), "trimming a groove"));
    }
  }
  return single(gmsh_util::fuse(pieces), "fusing the bore and its grooves");
}

// Barrel: tube minus the cavity minus the hopper opening.
int build_barrel(const ExtruderParams& p, int cavity) {
  const auto& b = p.barrel;
  const auto& h = p.hopper;
  const double R = b.diameter / 2, Ro = R + b.wall_thickness, m = b.wall_thickness;
  // The hopper box starts above the bore's z where |y| = w/2, ends above the barrel.
  const double z0 = 0.5 * std::sqrt(R * R - h.width * h.width / 4);
  const double hx0 = h.position > 0 ? h.position : -m;
  const double hx1 = h.position + h.length < b.length ? h.position + h.length : b.length + m;
  const int hopper = occ::addBox(hx0, -h.width / 2, z0, hx1 - hx0, h.width, Ro + m - z0);
  return single(gmsh_util::cut({x_cylinder(0, b.length, Ro)}, {cavity, hopper}), "cutting the barrel's bore and hopper");
}

// Fluid: the cavity over [0, screw length] minus the screw (kept).
int build_fluid(const ExtruderParams& p, int cavity, int screw) {
  const double R = p.barrel.diameter / 2, L = p.screw.length(), m = p.barrel.wall_thickness;
  const int channel = single(gmsh_util::intersect({cavity}, {x_cylinder(0, L, R + m)}), "trimming the bore");
  return single(gmsh_util::cut({channel}, {screw}, /*remove_tools=*/false), "cutting the screw from the bore");
}

// Removes what is not part of a solid (profiles, paths, spline points), which would be meshed.
void drop_construction_entities() {
  DimTags level, all, stray;
  gmsh::model::getEntities(level, 3);
  std::set<std::pair<int, int>> used(level.begin(), level.end());
  while (!level.empty()) {
    DimTags below;
    gmsh::model::getBoundary(level, below, /*combined=*/false, /*oriented=*/false, /*recursive=*/false);
    level.clear();
    for (auto [dim, tag] : below)
      if (used.insert({dim, std::abs(tag)}).second) level.emplace_back(dim, std::abs(tag));
  }
  gmsh::model::getEntities(all);
  for (const auto& e : all)
    if (!used.count(e)) stray.push_back(e);
  gmsh::model::removeEntities(stray);
}

// Physical groups of the fluid mesh (the .msh then holds only these): the volume, the inlet
// (x = 0) and outlet (x = screw length) faces, the barrel's faces (bore and grooves) and the screw's.
void tag_fluid(const ExtruderParams& p, int fluid) {
  const double R = p.barrel.diameter / 2, L = p.screw.length(), tol = 1e-3 * p.mesh_size;
  std::vector<int> inlet, outlet, barrel, screw;
  DimTags faces;
  gmsh::model::getBoundary({{3, fluid}}, faces, true, false, false);
  for (auto [dim, tag] : faces) {
    // Classify by the face's mesh nodes (exactly on the face, unlike a BSpline's bounding box).
    std::vector<std::size_t> nodes;
    std::vector<double> xyz, uv;
    gmsh::model::mesh::getNodes(nodes, xyz, uv, 2, std::abs(tag), /*includeBoundary=*/true);
    double x_lo = 1e300, x_hi = -1e300, r_max = 0;
    for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) {
      x_lo = std::min(x_lo, xyz[i]), x_hi = std::max(x_hi, xyz[i]);
      r_max = std::max(r_max, std::hypot(xyz[i + 1], xyz[i + 2]));
    }
    auto& group = x_hi < tol ? inlet : x_lo > L - tol ? outlet : r_max > R - p.screw.clearance / 2 ? barrel : screw;
    group.push_back(std::abs(tag));
  }
  gmsh::model::setPhysicalName(3, gmsh::model::addPhysicalGroup(3, {fluid}), "fluid");
  for (auto [name, tags] : {std::pair{"inlet", &inlet}, {"outlet", &outlet}, {"barrel", &barrel}, {"screw", &screw}})
    if (!tags->empty()) gmsh::model::setPhysicalName(2, gmsh::model::addPhysicalGroup(2, *tags), name);
}
}  // namespace

GeometryModel build_extruder(const ExtruderParams& p, const BuildOptions& options) {
  validate(p);
  gmsh_util::Session session("extruder", p.mesh_size);
  GeometryModel model;
  std::string step = "building the screw";
  try {
    // Options last until the session ends (gmsh::initialize resets them).
    // fuse() would merge faces on the same surface afterwards (ShapeUpgrade_UnifySameDomain),
    // which takes minutes on multi-turn helical sweeps; nothing here needs it.
    gmsh::option::setNumber("Geometry.OCCUnionUnify", 0);
    // Frontal-Delaunay leaves triangles far above the mesh size on the root strips that wind
    // round the axis several times (-1.6 % screw volume); Delaunay keeps to the size.
    gmsh::option::setNumber("Mesh.Algorithm", 5);
    const int screw = build_screw(p);
    step = "building the bore and grooves";
    const int cavity = build_cavity(p);
    int fluid = -1;
    if (options.fluid_domain) {
      step = "building the fluid channel";
      DimTags copy;
      occ::copy({{3, cavity}}, copy);
      fluid = build_fluid(p, copy.front().second, screw);
    }
    step = "building the barrel";
    const int barrel = build_barrel(p, cavity);
    occ::synchronize();
    drop_construction_entities();

    step = "meshing the surfaces";
    gmsh::model::mesh::generate(2);
    model.parts.push_back({"barrel", gmsh_util::boundary_mesh({barrel}, "barrel"), analytic::barrel_volume(p)});
    model.parts.push_back({"screw", gmsh_util::boundary_mesh({screw}, "screw"), analytic::screw_volume(p)});
    if (!options.fluid_domain) return model;

    step = "meshing the fluid channel";
    // Tetrahedra for the fluid only; its faces may be the screw's own, so keep the surfaces.
    gmsh::model::removeEntities({{3, barrel}, {3, screw}}, /*recursive=*/false);
    gmsh::model::mesh::generate(3);
    model.fluid = gmsh_util::fluid_domain({fluid}, analytic::screw_channel_volume(p));
    if (!options.fluid_msh.empty()) {
      step = "writing " + options.fluid_msh.string();
      tag_fluid(p, fluid);
      gmsh_util::write_msh(options.fluid_msh);
    }
  } catch (const std::string&) {
    gmsh_util::rethrow_gmsh(step);
  }
  return model;
}

}  // namespace meltsim::geometry
