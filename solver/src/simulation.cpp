#include <meltsim/geometry/builder.hpp>
#include <meltsim/geometry/surface_query.hpp>
#include <meltsim/solver/dem/box_surfaces.hpp>
#include <meltsim/solver/dem/grooved_ring.hpp>
#include <meltsim/solver/fluid/fluid_system.hpp>
#include <meltsim/solver/melting_analysis.hpp>
#include <meltsim/solver/particle_fill.hpp>
#include <meltsim/solver/scene_geometry.hpp>
#include <meltsim/solver/simulation.hpp>

#include <omp.h>
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numbers>

namespace meltsim::solver {

using geometry::Vec3;
using nlohmann::json;

std::vector<std::string> TimeseriesRow::columns() {
  return {"time_s", "particles", "solid_mass_kg", "molten_mass_percent", "melting_rate_g_per_min",
          "zeta_eq28_percent", "mean_temperature_K", "max_temperature_K", "kinetic_energy_J", "stamp_force_N",
          "stamp_position_m", "heat_walls_J", "heat_friction_J", "heat_convection_J", "latent_heat_J",
          "melt_volume_m3", "melt_out_kg", "dissipated_J", "sensible_heat_J", "heat_friction_walls_J",
          "energy_balance_relative_error", "drag_work_J", "wall_work_J", "mechanical_residual_J",
          "lost_mass_kg", "melted_mass_percent", "melted_rate_g_per_min"};
}

std::vector<double> TimeseriesRow::values() const {
  return {time_s, double(particles), solid_mass_kg, molten_mass_percent, melting_rate_g_per_min, zeta_eq28_percent,
          mean_temperature_K, max_temperature_K, kinetic_energy_J, stamp_force_N, stamp_position_m, heat_walls_J,
          heat_friction_J, heat_convection_J, latent_heat_J, melt_volume_m3, melt_out_kg, dissipated_J,
          sensible_heat_J, heat_friction_walls_J, energy_balance_relative_error, drag_work_J, wall_work_J,
          mechanical_residual_J, lost_mass_kg, melted_mass_percent, melted_rate_g_per_min};
}

json RunSummary::to_json() const {
  json j = {{"status", status}, {"reason", reason}, {"wall_time_s", wall_time_s}, {"simulated_time_s", simulated_time_s},
          {"settle_time_s", settle_time_s}, {"steps", steps}, {"dt_s", dt_s}, {"rayleigh_fraction", rayleigh_fraction},
          {"particles_initial", particles_initial}, {"particles_final", particles_final},
          {"particles_lost", particles_lost}, {"lost_mass_kg", lost_mass_kg},
          {"lost_rate_g_per_min", lost_rate_g_per_min}, {"particle_steps_per_s", particle_steps_per_s},
          {"peak_memory_mb", peak_memory_mb}, {"wall_contacts_without_history", wall_contacts_without_history},
          {"fastest_squeezed_m_per_s", fastest_squeezed_m_per_s},
          {"solid_mass_initial_kg", solid_mass_initial_kg}, {"solid_mass_final_kg", solid_mass_final_kg},
          {"molten_mass_percent", molten_mass_percent}, {"melting_rate_g_per_min", melting_rate_g_per_min},
          {"melted_mass_percent", melted_mass_percent}, {"melted_rate_g_per_min", melted_rate_g_per_min},
          {"melting_rate_window_s", melting_rate_window_s[1] > melting_rate_window_s[0]
                                        ? json::array({melting_rate_window_s[0], melting_rate_window_s[1]}) : json()},
          {"melting_rate_steady", melting_rate_steady},
          {"melting_onset_s", melting_onset_s ? json(*melting_onset_s) : json()},
          {"energy_balance_relative_error", energy_balance_relative_error},
          {"modules", modules}, {"not_run", not_run}, {"threads", threads}, {"contact_model", contact_model}};
  if (!fluid.is_null()) j["fluid"] = fluid;
  if (!mechanical_energy.is_null()) j["mechanical_energy"] = mechanical_energy;
  if (!wall_time_breakdown.is_null()) j["wall_time_breakdown"] = wall_time_breakdown;
  json parts = json::object();
  for (const auto& [name, q] : heat_by_part_J) parts[name] = {{"conduction_J", q[0]}, {"friction_J", q[1]}};
  j["heat_by_part"] = parts;
  return j;
}

namespace {

Vec3 vec(const json& a) { return {a[0].get<double>(), a[1].get<double>(), a[2].get<double>()}; }

// What particle i touches now, for a blow-up's diagnostic: "radius 0.53 mm, touching ring,
// prechamber and 2 granules" (a granule squeezed between two walls, or a melted-down one under load).
std::string surroundings(const dem::DemSystem& dem, std::size_t i) {
  const auto& p = dem.particles();
  const Vec3 x(p.x[i], p.y[i], p.z[i]);
  const double r = p.radius[i];
  std::vector<std::string> touching;
  std::vector<std::uint32_t> triangles;
  for (std::size_t w = 0; w < dem.walls().size(); ++w) {
    const auto& part = dem.walls().part(w);
    bool touches = false;
    if (part.is_plane()) {
      touches = part.sign * (x[part.axis] - part.position) < r;
    } else {
      const Vec3 body = part.motion.to_body(x);
      triangles.clear();
      part.mesh->candidates(body, r, triangles);
      touches = part.mesh->keep_within(body, r, triangles) < r;
    }
    if (touches) touching.push_back(part.name);
  }
  std::size_t granules = 0;
  for (std::size_t j = 0; j < p.size(); ++j) {
    const double dx = p.x[j] - x.x(), dy = p.y[j] - x.y(), dz = p.z[j] - x.z(), reach = r + p.radius[j];
    granules += j != i && dx * dx + dy * dy + dz * dz < reach * reach;
  }
  if (granules) touching.push_back(std::to_string(granules) + (granules == 1 ? " granule" : " granules"));
  char radius[64];
  std::snprintf(radius, sizeof radius, "radius %.3g mm, ", r * 1e3);
  std::string out = radius;
  if (touching.empty()) return out + "touching nothing";
  out += "touching ";
  for (std::size_t k = 0; k < touching.size(); ++k)
    out += (k == 0 ? "" : k + 1 == touching.size() ? " and " : ", ") + touching[k];
  return out;
}

// Everything the walls and particles need from the geometry of one scene kind.
struct SceneWalls {
  dem::Walls walls;
  geometry::Aabb domain;     // particles outside are lost
  geometry::Aabb fill_box;   // where a fill places particles
  std::vector<geometry::SurfaceQuery> solids;  // for the fill's clearance (body frame = world at t = 0)
  std::vector<std::size_t> solid_walls;        // the wall index of each solid
  std::vector<geometry::Aabb> solid_boxes;     // its bounds in its body frame
  std::vector<PartGeometry> part_geometry;     // the mesh parts for the outputs
  geometry::Aabb fluid_box;                    // the box the fluid grid covers
  std::vector<std::pair<int, double>> planes;  // box scenes: (axis*2 + side, position)
  std::vector<std::size_t> plane_walls;        // the wall index of each plane
  int stamp = -1;
  double stamp_face = 0;
};

double wall_temperature(const json& walls_temperature, const char* face) {
  if (walls_temperature.is_number()) return walls_temperature.get<double>();
  return walls_temperature.value(face, 293.15);
}

SceneWalls box_walls(const json& g, double d_max) {
  SceneWalls s;
  const Vec3 lo = vec(g["origin"]), size = vec(g["size"]);
  const json& walls = g["walls"];
  const char* faces[6] = {"xmin", "xmax", "ymin", "ymax", "zmin", "zmax"};
  for (int f = 0; f < 6; ++f) {
    bool open = false;
    for (const auto& o : walls["open"]) open = open || o == faces[f];
    if (open) continue;
    const int axis = f / 2, side = f % 2;
    const double pos = lo[axis] + side * size[axis];
    s.plane_walls.push_back(
        s.walls.add_plane(faces[f], axis, pos, side ? -1 : +1, wall_temperature(walls["temperature"], faces[f])));
    s.planes.emplace_back(f, pos);
  }
  s.fill_box.expand(lo);
  s.fill_box.expand(lo + size);
  s.domain = s.fill_box;
  s.fluid_box = s.fill_box;
  // Open faces: particles may leave; a margin of a few diameters before they count as lost.
  s.domain.lo -= Vec3::Constant(2 * d_max);
  s.domain.hi += Vec3::Constant(2 * d_max);
  return s;
}

void add_part(SceneWalls& s, const geometry::Part& part, dem::RigidMotion motion, double temperature, double bin) {
  s.solid_walls.push_back(s.walls.add_mesh(part.name, part.mesh, motion, temperature, bin));
  s.solids.emplace_back(part.mesh);
  s.part_geometry.push_back({part.name, part.mesh, s.solid_walls.back()});
  geometry::Aabb box;
  for (const auto& v : part.mesh.vertices) box.expand(v);
  s.solid_boxes.push_back(box);
}

SceneWalls apparatus_walls(const Scene& scene, double d_max, double bin) {
  const json& g = scene.resolved["geometry"];
  auto spec = std::get<geometry::ApparatusParams>(geometry_spec(scene));
  const auto model = geometry::build_apparatus(spec, {false, {}});
  SceneWalls s;
  const double R = spec.ring.diameter / 2;
  add_part(s, *model.find("ring"), dem::RigidMotion::rotate(Vec3::UnitX(), Vec3(0, 0, -R), g["ring"]["rpm"]),
           g["ring"]["temperature"], bin);
  const bool exact = g["mesh"]["wall_contacts"] == "exact";
  if (exact)
    s.walls.set_exact_surface(s.solid_walls.back(),
                              std::make_unique<dem::GroovedRing>(R, spec.ring.width, spec.ring.grooves));
  add_part(s, *model.find("prechamber"), dem::RigidMotion::fixed(), g["prechamber"]["temperature"], bin);
  const auto& chamber = spec.prechamber;
  if (exact)  // its walls' lower edges are highest (at the ring's gap) above the ring's top
    s.walls.set_exact_surface(s.solid_walls.back(),
                              std::make_unique<dem::BoxCavity>(Vec3::Zero(), chamber.depth / 2, chamber.width / 2,
                                                               chamber.gap, chamber.height));
  s.stamp = int(s.walls.size());
  add_part(s, *model.find("stamp"),
           // Its face stops at the prechamber's floor, the ring's top (z = 0).
           dem::RigidMotion::servo(-Vec3::UnitZ(), g["stamp"]["force"], g["stamp"]["max_speed"], spec.stamp.position),
           g["stamp"]["temperature"], bin);
  if (exact)
    s.walls.set_exact_surface(
        s.solid_walls.back(),
        std::make_unique<dem::SolidBox>(Vec3(-chamber.depth / 2, -chamber.width / 2, spec.stamp.position),
                                        Vec3(chamber.depth / 2, chamber.width / 2, spec.stamp.position + spec.stamp.thickness)));
  s.stamp_face = spec.stamp.position;
  const auto& c = spec.prechamber;
  // Granules live in the channel (and its grooves); one that gets past the walls is lost.
  const double deepest = R - (spec.ring.grooves.active() ? spec.ring.grooves.depth : 0.0);
  const double z_low = std::sqrt(deepest * deepest - c.width * c.width / 4) - R - d_max;
  s.domain.expand(Vec3(-c.depth / 2 - d_max, -c.width / 2 - d_max, z_low));
  s.domain.expand(Vec3(c.depth / 2 + d_max, c.width / 2 + d_max, c.height + spec.stamp.thickness + d_max));
  s.fill_box.expand(Vec3(-c.depth / 2, -c.width / 2, 0.0));
  s.fill_box.expand(Vec3(c.depth / 2, c.width / 2, spec.stamp.position));
  return s;
}

SceneWalls extruder_walls(const Scene& scene, double d_max, double bin) {
  const json& g = scene.resolved["geometry"];
  auto spec = std::get<geometry::ExtruderParams>(geometry_spec(scene));
  const auto model = geometry::build_extruder(spec, {false, {}});
  SceneWalls s;
  const json& t = g["barrel"]["temperature"];
  add_part(s, *model.find("barrel"), dem::RigidMotion::fixed(), t.is_array() ? t[0].get<double>() : t.get<double>(), bin);
  add_part(s, *model.find("screw"), dem::RigidMotion::rotate(Vec3::UnitX(), Vec3::Zero(), g["screw"]["rpm"]),
           g["screw"]["temperature"], bin);
  const double Rb = spec.barrel.diameter / 2 + spec.barrel.grooves.depth;
  s.domain.expand(Vec3(-d_max, -Rb - d_max, -Rb - d_max));
  s.domain.expand(Vec3(spec.barrel.length + d_max, Rb + d_max, Rb + spec.barrel.wall_thickness + 0.05));
  // The hopper opening: particles are placed in the channel below it.
  s.fill_box.expand(Vec3(spec.hopper.position, -spec.hopper.width / 2, -spec.barrel.diameter / 2));
  s.fill_box.expand(Vec3(spec.hopper.position + spec.hopper.length, spec.hopper.width / 2, spec.barrel.diameter / 2));
  return s;
}

SceneWalls stl_walls(const Scene& scene, double bin) {
  const json& g = scene.resolved["geometry"];
  const auto model = build_geometry(scene);
  SceneWalls s;
  const auto& parts = g["parts"];
  for (std::size_t k = 0; k < model.parts.size(); ++k) {
    const json& m = parts[k].value("motion", json::object());
    dem::RigidMotion motion = dem::RigidMotion::fixed();
    if (m.contains("rotate"))
      motion = dem::RigidMotion::rotate(vec(m["rotate"]["axis"]), vec(m["rotate"]["origin"]), m["rotate"]["rpm"]);
    else if (m.contains("translate"))
      motion = dem::RigidMotion::translate(vec(m["translate"]["velocity"]));
    else if (m.contains("servo"))
      motion = dem::RigidMotion::servo(vec(m["servo"]["axis"]), m["servo"]["force"], m["servo"]["max_speed"]);
    if (motion.kind() == dem::RigidMotion::Kind::servo && s.stamp < 0) s.stamp = int(k);
    add_part(s, model.parts[k], motion, parts[k]["temperature"], bin);
  }
  if (!g.contains("domain")) throw SceneError("geometry.domain", "an stl scene needs a domain box around its parts");
  s.domain.expand(vec(g["domain"]["box"][0]));
  s.domain.expand(vec(g["domain"]["box"][1]));
  s.fill_box = s.domain;
  return s;
}

// physics.heat as an object with every option (the scene may say just true or false).
json heat_options(const json& heat) {
  json h = {{"enabled", true}, {"conduction", true}, {"area_correction", true}, {"friction_heating", true},
            {"convection", {{"model", "li_mason"}, {"h", 10.0}, {"fluid_temperature", 293.15}}}};
  if (heat.is_boolean()) {
    h["enabled"] = heat.get<bool>();
    return h;
  }
  for (auto it = heat.begin(); it != heat.end(); ++it)
    if (it.key() == "convection") h["convection"].update(it.value());
    else h[it.key()] = it.value();
  return h;
}

double seconds_since(std::chrono::steady_clock::time_point from) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - from).count();
}

std::string fmt(const char* f, double a, double b = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}

// The wall parts as solids (their inside tests, kept in `store`; planes as half spaces), for the
// fluid's open cells and the buried-granule check. The meshes are only valid while `s` lives.
std::vector<fluid::FluidSolid> wall_solids(SceneWalls& s, const dem::Walls& walls,
                                           std::vector<geometry::SurfaceQuery>& store) {
  std::vector<fluid::FluidSolid> solids;
  store = std::move(s.solids);
  for (std::size_t k = 0; k < store.size(); ++k) {
    fluid::FluidSolid fsld;
    fsld.query = &store[k];
    fsld.mesh = &s.part_geometry[k].mesh;
    fsld.motion = &walls.part(s.solid_walls[k]).motion;
    fsld.body_box = s.solid_boxes[k];
    fsld.temperature = walls.part(s.solid_walls[k]).temperature;
    fsld.wall = s.solid_walls[k];
    solids.push_back(fsld);
  }
  for (std::size_t k = 0; k < s.planes.size(); ++k) {
    const auto [face, pos] = s.planes[k];
    fluid::FluidSolid plane;
    plane.axis = face / 2, plane.position = pos, plane.sign = face % 2 ? -1 : 1;
    plane.temperature = walls.part(s.plane_walls[k]).temperature;
    plane.wall = s.plane_walls[k];
    solids.push_back(plane);
  }
  return solids;
}

// The fluid grid over the scene's fluid box, its walls (mesh parts in their motion's pose, planes),
// outlets and initial melt. Throws SceneError for settings that cannot work.
std::unique_ptr<fluid::FluidSystem> make_fluid(const json& r, SceneWalls& s, double d_max, const dem::Walls& walls,
                                               std::vector<geometry::SurfaceQuery>& solids_store) {
  const json& f = r["physics"]["fluid"];
  const double h = f["cell_size"];
  if (h < d_max)
    throw SceneError("physics.fluid.cell_size", fmt("%.3g mm is smaller than the largest particle (%.3g mm): in "
                                                     "unresolved CFD-DEM a cell holds at least one particle", h * 1e3, d_max * 1e3));
  geometry::Aabb box = s.fluid_box.empty() ? s.domain : s.fluid_box;
  fluid::FluidSettings fs;
  fs.grid = fluid::Grid::covering(box, h);
  const double cells = double(fs.grid.nx) * fs.grid.ny * fs.grid.nz;
  if (cells > 5e7)
    throw SceneError("physics.fluid.cell_size", fmt("%.3g mm gives %.3g cells: too many for this machine; use larger cells", h * 1e3, cells));
  const json& mat = r["material"];
  const json& air = mat["air"];
  fs.properties = {air["density"], air["heat_capacity"], air["thermal_conductivity"], mat["melt_density"],
                   mat["heat_capacity"], mat["thermal_conductivity"], mat["melting_temperature"], air["viscosity"],
                   mat["melt_viscosity"]};
  fs.drag = f.value("drag", "gidaspow");
  fs.mode = f.value("mode", "flow");
  fs.surface_tension = mat.value("surface_tension", 0.0);
  fs.initial_temperature = heat_options(r["physics"]["heat"])["convection"]["fluid_temperature"];
  fs.reference_temperature = r["particles"]["temperature"];
  fs.gravity = vec(r["physics"]["gravity"]);
  const auto grid_box = [&] {
    geometry::Aabb b;
    b.expand(fs.grid.origin);
    b.expand(fs.grid.origin + fs.grid.h * Vec3(fs.grid.nx, fs.grid.ny, fs.grid.nz));
    return b;
  }();
  const auto overlaps = [&](const geometry::Aabb& b) {
    return (b.lo.array() <= grid_box.hi.array()).all() && (b.hi.array() >= grid_box.lo.array()).all();
  };
  const auto read_box = [&](const json& j) {
    geometry::Aabb b;
    b.expand(vec(j[0]));
    b.expand(vec(j[1]));
    return b;
  };
  const json outlets = f.value("outlets", json::array()), initial = f.value("initial", json::array());
  for (std::size_t k = 0; k < outlets.size(); ++k) {
    const geometry::Aabb b = read_box(outlets[k]["box"]);
    if (!overlaps(b))
      throw SceneError("physics.fluid.outlets[" + std::to_string(k) + "].box",
                       fmt("the outlet lies outside the fluid domain (x %.4g..", grid_box.lo.x(), grid_box.hi.x()) +
                           fmt("%.4g, y %.4g..", grid_box.hi.x(), grid_box.lo.y()) +
                           fmt("%.4g, z %.4g..", grid_box.hi.y(), grid_box.lo.z()) + fmt("%.4g m)", grid_box.hi.z()));
    fs.outlets.push_back(b);
  }
  for (const auto& m : initial) fs.initial_melt.push_back({read_box(m["box"]), m.value("alpha_melt", 1.0)});
  auto fluid = std::make_unique<fluid::FluidSystem>(std::move(fs), wall_solids(s, walls, solids_store));
  if (fluid->open_cells() == 0)
    throw SceneError("physics.fluid", "the fluid domain has no open cells: every cell of the grid lies inside a wall part");
  return fluid;
}

}  // namespace

Simulation::~Simulation() = default;

Simulation::Simulation(const Scene& scene, int threads) : scene_(scene), threads_(threads) {
  const json& r = scene.resolved;
  const json& mat = r["material"];
  const json& contact = r["physics"]["contact"];
  const json& num = r["numerics"];
  const double d_max = largest_diameter(r["particles"]["diameter"]);
  const double d_min = smallest_diameter(r["particles"]["diameter"]);
  const double E = contact.contains("youngs_modulus") ? contact["youngs_modulus"].get<double>() : mat["youngs_modulus"].get<double>();
  const double nu = mat["poisson_ratio"];
  const double E_wall = mat.value("wall_youngs_modulus", 2e11), nu_wall = mat.value("wall_poisson_ratio", 0.3);
  const double skin = 0.5 * 0.5 * d_max;

  // Time step: a fraction of the Rayleigh time of the smallest particle, which, when particles
  // melt, is one shrunk to r_min (the Rayleigh time scales with the radius: a time step that is
  // stable for the granules as fed makes melting ones blow up).
  const json& heat_scene = r["physics"]["heat"];
  const bool shrinking = r["physics"]["melting"]["enabled"].get<bool>() &&
                         (heat_scene.is_boolean() ? heat_scene.get<bool>() : heat_scene.value("enabled", true));
  // With mass scaling a melting granule keeps the Rayleigh time of the smallest granule fed
  // (Particles::inertial_radius), so that one sets the step.
  const bool mass_scaling = shrinking && num["mass_scaling"].get<bool>();
  const bool melts_down = shrinking && !mass_scaling;  // the step is set by a granule at r_min
  const double r_smallest = 0.5 * d_min * (melts_down ? r["physics"]["melting"]["r_min"].get<double>() : 1.0);
  const double density_scaling = num["density_scaling"];
  rayleigh_ = dem::rayleigh_time(r_smallest, density_scaling * mat["density"].get<double>(), E, nu);
  youngs_modulus_ = E;
  if (num["dt"] == "auto") {
    const double f = num["rayleigh_fraction"];
    dt_ = f * rayleigh_;
    if (f > 0.5 && !num["force_dt"].get<bool>())
      throw SceneError("numerics.rayleigh_fraction", fmt("%g is above 0.5, where contacts are unstable", f) +
                                                         " (a pressed bed already is at 0.2 of a granule's Rayleigh time: docs/stress.md)."
                                                         " Use a smaller fraction or numerics.force_dt");
    if (f > 0.25)
      warnings_.push_back(fmt("numerics.rayleigh_fraction = %g is above 0.25 (paper 0.2, fast 0.25); the pressed apparatus "
                              "holds at 0.35 and creates energy from 0.5 on (docs/stress.md)", f));
  } else {
    dt_ = num["dt"];
    const double f = dt_ / rayleigh_;
    if (f > 0.5 && !num["force_dt"].get<bool>())
      throw SceneError("numerics.dt", fmt("%.3g s is %.0f %% of the Rayleigh time", dt_, 100 * f) +
                                          fmt(" (%.3g s", rayleigh_) +
                                          (melts_down ? fmt(" of a particle melted down to r_min, %.3g mm", r_smallest * 1e3) : "") +
                                          "); above 50 % contacts are unstable. Use a smaller dt, \"auto\"" +
                                          (melts_down ? ", a larger physics.melting.r_min" : "") + " or numerics.force_dt");
    if (f > 0.2) warnings_.push_back(fmt("numerics.dt = %.3g s is %.0f %% of the Rayleigh time (above the usual 20 %%)", dt_, 100 * f));
  }

  const std::string kind = r["geometry"]["kind"];
  const double bin = d_max + skin;
  SceneWalls s = kind == "box"                 ? box_walls(r["geometry"], d_max)
                 : kind == "melting_apparatus" ? apparatus_walls(scene, d_max, bin)
                 : kind == "screw_extruder"    ? extruder_walls(scene, d_max, bin)
                                               : stl_walls(scene, bin);
  stamp_ = s.stamp;
  stamp_face0_ = s.stamp_face;
  part_geometry_ = s.part_geometry;
  if (kind == "melting_apparatus") {
    const json& g = r["geometry"];
    const double depth = g["ring"]["grooves"]["count"].get<int>() > 0 && g["ring"]["grooves"]["pattern"] != "none"
                             ? g["ring"]["grooves"]["depth"].get<double>() : 0.0;
    const double passage = depth + g["prechamber"]["gap"].get<double>();
    if (passage >= d_min)
      warnings_.push_back(fmt("granules can ride out under the prechamber walls: groove depth + gap = %.3g mm is not below "
                              "the smallest granule (%.3g mm); they will be counted as lost",
                              passage * 1e3, d_min * 1e3));
  }

  FillRegion region;
  region.box = s.fill_box;
  region.domain = s.domain;
  region.clearance = [&s](const Vec3& x) {
    double c = std::numeric_limits<double>::max();
    for (const auto& q : s.solids) c = std::min(c, q.signed_distance(x));
    for (auto [face, pos] : s.planes) c = std::min(c, face % 2 ? pos - x[face / 2] : x[face / 2] - pos);
    return c;
  };
  dem::Particles particles = make_particles(r["particles"], mat["density"], region);
  if (mass_scaling) particles.inertial_radius = 0.5 * d_min;  // the fed granules are all at least that: unchanged
  if (density_scaling != 1) {
    particles.inertia_factor = density_scaling;
    for (std::size_t i = 0; i < particles.size(); ++i) particles.set_radius(i, particles.radius[i]);
  }
  temperature_ = r["particles"]["temperature"];
  initial_count_ = particles.size();
  initial_mass_ = particles.solid_mass_total();

  dem::DemSettings settings;
  settings.normal = contact["normal"], settings.tangential = contact["tangential"], settings.rolling = contact["rolling"];
  const bool limit = contact.value("limit_force", false);
  const double v_char = contact.value("characteristic_velocity", 1.0);
  settings.particle_particle = dem::MaterialPair::between(E, nu, E, nu, mat["restitution"], mat["friction"],
                                                          mat["rolling_friction"], v_char, limit);
  settings.particle_wall = dem::MaterialPair::between(E, nu, E_wall, nu_wall, mat["restitution"], mat["wall_friction"],
                                                      mat["rolling_friction"], v_char, limit);
  // A granule pressed flat (Hertz overlap = its radius) stores (8/15) Y* R^3 and, let go, moves at
  // sqrt(0.25 Y* / rho): no contact throws one faster than sqrt(Y* / rho) (rho with the inertia's
  // scaling: the same energy moves a heavier granule less fast).
  squeeze_speed_limit_ = std::sqrt(std::max(settings.particle_particle.youngs, settings.particle_wall.youngs) /
                                   (num["density_scaling"].get<double>() * mat["density"].get<double>()));
  // Heat at contacts (the paper's Eqs. 5-6, 25-27): conductances from the conductivities and the
  // contact area, corrected back to the real Young's modulus if the contact is softened.
  const json& phys = r["physics"];
  const json heat = heat_options(phys["heat"]);
  const bool heat_on = heat["enabled"];
  const bool melting_on = phys["melting"]["enabled"].get<bool>();
  if (heat_on) {
    conduction_ = heat["conduction"], friction_heating_ = heat["friction_heating"];
    const double k = mat["thermal_conductivity"], kw = mat["wall_conductivity"];
    const double E_real = mat["youngs_modulus"];
    double scale_pp = 1, scale_pw = 1;
    if (heat["area_correction"].get<bool>()) {
      // At a given force the overlap scales as Y*^(-1/exponent): 2/3 for Hertz, 1 for Hooke.
      const double expo = settings.normal == "hertz" ? 2.0 / 3.0 : 1.0;
      scale_pp = std::pow(dem::MaterialPair::between(E, nu, E, nu, 0.5, 0, 0, 1, false).youngs /
                              dem::MaterialPair::between(E_real, nu, E_real, nu, 0.5, 0, 0, 1, false).youngs, expo);
      scale_pw = std::pow(dem::MaterialPair::between(E, nu, E_wall, nu_wall, 0.5, 0, 0, 1, false).youngs /
                              dem::MaterialPair::between(E_real, nu, E_wall, nu_wall, 0.5, 0, 0, 1, false).youngs, expo);
    }
    settings.heat.conduction = conduction_, settings.heat.friction = friction_heating_;
    settings.heat.pp_conductivity = 4 * k * k / (k + k), settings.heat.pw_conductivity = 4 * k * kw / (k + kw);
    settings.heat.pp_overlap_scale = scale_pp, settings.heat.pw_overlap_scale = scale_pw;
    settings.heat.pw_particle_share = k / (k + kw);
    if (!settings.heat.on()) settings.heat.conduction = true;  // convection only: keep the heat kernel's books
    thermal_interval_ = num["thermal_interval"];
    if (melting_on) {
      const double tm = mat["melting_temperature"];
      for (double t : particles.temperature)
        if (t > tm)
          throw SceneError("material.melting_temperature",
                           fmt("%.2f K is below the particles' initial temperature (%.2f K): they would start molten", tm, t));
    }
  }
  settings.gravity = vec(r["physics"]["gravity"]);
  settings.dt = dt_;
  settings.skin = skin;
  settings.domain = s.domain;
  omp_set_num_threads(threads_);
  dem_ = std::make_unique<dem::DemSystem>(std::move(particles), std::move(s.walls), settings);
  dem_->set_deterministic(num["deterministic"].get<bool>());
  const double every = num["checkpoint_interval"];
  if (every > 0) checkpoint_steps_ = std::max<std::size_t>(1, std::size_t(std::llround(every / dt_)));
  scene_text_ = r.dump();
  if (dem_->lost()) throw SceneError("particles", std::to_string(dem_->lost()) + " particles start outside the domain");

  if (heat_on) {
    heat::ThermalSettings ts;
    ts.material = {mat["density"], mat["thermal_conductivity"], mat["heat_capacity"], mat["melting_temperature"],
                   mat["latent_heat"], phys["melting"]["r_min"]};
    ts.shells = phys["melting"]["shells"];
    ts.melting = melting_on;
    const json& conv = heat["convection"];
    ts.convection = heat::make_convection_model(conv["model"], conv["h"]);
    const json& air = mat["air"];
    ts.gas.density = air["density"], ts.gas.viscosity = air["viscosity"];
    ts.gas.conductivity = air["thermal_conductivity"], ts.gas.heat_capacity = air["heat_capacity"];
    ts.gas_temperature = conv["fluid_temperature"];
    thermal_ = std::make_unique<heat::ThermalSystem>(dem_->particles(), std::move(ts));
  }

  settle_ = r["particles"].contains("fill") ? num["settle_time"].get<double>() : 0.0;
  end_ = num["end_time"];
  interval_ = r["output"]["interval"];
  modules_ = {"dem"};
  if (dem_->walls().size()) modules_.push_back("walls");
  if (heat_on) modules_.push_back("heat");
  if (heat_on && melting_on) modules_.push_back("melting");
  // Never skip physics silently: what the scene asks for and this run does not do is listed.
  if (melting_on && !heat_on) {
    not_run_.push_back("physics.melting");
    warnings_.push_back("physics.melting is enabled but physics.heat is off: nothing can melt in this run");
  }
  if (phys["fluid"]["enabled"].get<bool>()) {
    fluid_ = make_fluid(r, s, d_max, dem_->walls(), solids_);
    coupling_interval_ = num["coupling_interval"];
    modules_.push_back("fluid");
  } else {
    buried_solids_ = wall_solids(s, dem_->walls(), solids_);
    for (auto& solid : buried_solids_) solid.mesh = nullptr;  // s's, gone after the constructor
  }
  double hottest = std::max({temperature_, mat["melting_temperature"].get<double>(),
                             heat_options(phys["heat"])["convection"]["fluid_temperature"].get<double>()});
  for (double t : dem_->particles().temperature) hottest = std::max(hottest, t);
  for (std::size_t w = 0; w < dem_->walls().size(); ++w)
    if (std::isfinite(dem_->walls().part(w).temperature)) hottest = std::max(hottest, dem_->walls().part(w).temperature);
  temperature_limit_ = hottest + 1000.0;
}



void Simulation::checkpoint(StateArchive& ar) {
  {
    const auto meta = ar.scope("meta");
    int version = 1;
    ar.value("version", version);
    if (version != 1) throw std::runtime_error("checkpoint: format version " + std::to_string(version) + ", this meltsim reads 1");
    std::string scene = scene_text_;
    ar.text("scene", scene);
    if (scene != scene_text_ && !scene_holds(json::parse(scene_text_), json::parse(scene, nullptr, false)))
      throw SceneError("--resume", "the checkpoint is of another scene than DIR/scene.resolved.json (edited since?)");
    double t = std::max(0.0, dem_->time() - time0_);
    ar.value("time_s", t);
  }
  {
    const auto s = ar.scope("dem");
    dem_->checkpoint(ar);
    if (ar.loading())
      for (const std::string& part : dem_->walls().remeshed())
        warnings_.push_back("checkpoint: the " + part + "'s triangles are not those the checkpoint was made with (another or "
                            "an older meltsim meshed it): its wall contacts are found anew and their friction history "
                            "starts afresh");
  }
  if (thermal_) {
    const auto s = ar.scope("thermal");
    thermal_->checkpoint(ar);
  }
  if (fluid_) {
    const auto s = ar.scope("fluid");
    fluid_->checkpoint(ar);
  }
  const auto s = ar.scope("run");
  ar.value("running", running_), ar.value("k", k_), ar.value("snapshot", snapshot_), ar.value("next_output", next_output_);
  ar.value("time0", time0_), ar.value("max_alpha", max_alpha_), ar.value("fluid_seconds", fluid_seconds_);
  if (!ar.loading() || ar.has("dem_seconds")) {
    ar.value("dem_seconds", dem_seconds_), ar.value("thermal_seconds", thermal_seconds_);
    ar.value("output_seconds", output_seconds_);
    std::vector<double> phases = dem_phases();
    if (!ar.loading())  // the phases so far: those before the last resume and this process's
      for (std::size_t k = 0; k < std::min(phases.size(), dem_phases_before_.size()); ++k) phases[k] += dem_phases_before_[k];
    ar.array("dem_phases", phases);
    if (ar.loading()) dem_phases_before_ = phases;
  }
  ar.value("wall_before", wall_before_), ar.value("particle_steps_before", particle_steps_before_);
  ar.value("initial_mass", initial_mass_), ar.value("initial_count", initial_count_);
  ar.array_of<double>("molten_history", molten_history_, 2);
  if (!ar.loading() || ar.has("lost_history")) ar.array_of<double>("lost_history", lost_history_, 2);
  if (!ar.loading() || ar.has("warned_lost")) ar.value("warned_lost", warned_lost_);
  if (!ar.loading() || ar.has("squeezed")) {
    const auto& f = fastest_squeezed_;
    std::vector<double> squeezed{double(f.id), f.speed, f.time, f.position.x(), f.position.y(), f.position.z()};
    ar.array("squeezed", squeezed);
    ar.text("squeezed_touching", squeezed_touching_);
    if (ar.loading() && squeezed.size() == 6)
      fastest_squeezed_ = {std::uint32_t(squeezed[0]), squeezed[1], squeezed[2], Vec3(squeezed[3], squeezed[4], squeezed[5])};
  }
  if (ar.loading()) restored_ = true;
}

std::vector<double> Simulation::dem_phases() const {
  std::vector<double> out;
  for (const auto& f : dem_->phase_times()) out.insert(out.end(), {f.forces - f.walls, f.walls, f.kick, f.serial, f.wait, f.finish});
  return out;
}

double Simulation::molten_mass() const { return thermal_ ? thermal_->books().melted_mass : 0.0; }

std::vector<std::pair<double, double>> Simulation::molten_and_lost_history() const {
  // A checkpoint from before lost_history was kept has fewer lost rows: those count the first known.
  auto h = molten_history_;
  const std::size_t skip = h.size() - std::min(h.size(), lost_history_.size());
  for (std::size_t i = 0; i < h.size(); ++i)
    h[i].second += lost_history_.empty() ? 0.0 : lost_history_[i < skip ? 0 : i - skip].second;
  return h;
}

TimeseriesRow Simulation::make_row() const {
  TimeseriesRow row;
  const auto& p = dem_->particles();
  row.time_s = std::max(0.0, dem_->time() - time0_);
  row.particles = p.size();
  row.solid_mass_kg = p.solid_mass_total();
  // shared/SCENE.md: (1 - m / m_total) 100, m the solid left in the domain, m_total the initial
  // solid; the solid lost out of the domain counts, as in the paper's Eq. 28. From the books when
  // heat runs (melted + lost, without the round-off of a difference of sums).
  const double lost = dem_->lost_mass();
  const double gone = thermal_ ? molten_mass() + lost : initial_mass_ - row.solid_mass_kg;
  row.molten_mass_percent = initial_mass_ > 0 ? 100 * gone / initial_mass_ : 0.0;
  row.melted_mass_percent = initial_mass_ > 0 ? 100 * (gone - lost) / initial_mass_ : 0.0;
  row.zeta_eq28_percent = row.solid_mass_kg > 0 ? 100 * (initial_mass_ / row.solid_mass_kg - 1) : 0.0;
  if (!molten_history_.empty()) {
    const auto [t0, m0] = molten_history_.back();
    const double l0 = lost_history_.empty() ? lost : lost_history_.back().second;
    if (row.time_s > t0) {
      const double per_min = 1e3 * 60 / (row.time_s - t0);
      row.melted_rate_g_per_min = (molten_mass() - m0) * per_min;
      row.melting_rate_g_per_min = (molten_mass() - m0 + lost - l0) * per_min;
    }
  }
  if (thermal_) {
    row.mean_temperature_K = thermal_->mean_temperature();
    row.max_temperature_K = thermal_->max_temperature();
    const auto& b = thermal_->books();
    row.heat_walls_J = dem_->heat_from_walls();
    row.heat_friction_J = dem_->friction_heat_particles();
    row.heat_convection_J = b.convection;
    row.latent_heat_J = b.latent;
    row.sensible_heat_J = b.sensible;
    row.heat_friction_walls_J = dem_->friction_heat_walls();
    row.energy_balance_relative_error =
        thermal_->balance_error(p, row.heat_walls_J + row.heat_friction_J + (fluid_ ? fluid_->drag_heat_to_particles() : 0.0));
    // without a fluid grid all melt leaves
    row.melt_out_kg = fluid_ ? fluid_->melt().out() : b.melted_mass;
  } else {
    row.mean_temperature_K = row.max_temperature_K = temperature_;
  }
  if (fluid_) row.melt_volume_m3 = fluid_->melt().total_volume();
  row.kinetic_energy_J = dem_->kinetic_energy();
  if (stamp_ >= 0) {
    const auto& motion = dem_->walls().part(stamp_).motion;
    row.stamp_force_N = motion.servo_force();
    row.stamp_position_m = stamp_face0_ + motion.shift().dot(Vec3::UnitZ());
  }
  row.dissipated_J = dem_->dissipated();
  row.drag_work_J = dem_->drag_work();
  row.wall_work_J = dem_->wall_work();
  row.mechanical_residual_J = dem_->mechanical_residual();
  row.lost_mass_kg = dem_->lost_mass();
  return row;
}

Snapshot Simulation::make_snapshot(int index) const {
  Snapshot s;
  s.time_s = std::max(0.0, dem_->time() - time0_);
  s.index = index;
  s.particles = &dem_->particles();
  s.fluid = fluid_.get();
  const std::size_t n = dem_->particles().size();
  s.temperature_mean_K.resize(n), s.temperature_center_K.resize(n), s.shells.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    s.temperature_mean_K[i] = thermal_ ? thermal_->shells().mean_temperature(i) : dem_->particles().temperature[i];
    s.temperature_center_K[i] = thermal_ ? thermal_->shells().centre_temperature(i) : dem_->particles().temperature[i];
    s.shells[i] = thermal_ ? thermal_->shells().shells_left(i) : 1;
  }
  for (std::size_t w = 0; w < dem_->walls().size(); ++w) {
    const auto& part = dem_->walls().part(w);
    if (part.is_plane()) continue;
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    const Vec3 o = part.motion.to_world(Vec3::Zero());
    for (int c = 0; c < 3; ++c) T.block<3, 1>(0, c) = part.motion.to_world_direction(Vec3::Unit(c));
    T.block<3, 1>(0, 3) = o;
    s.parts.push_back({part.name, T, part.motion.kind() != dem::RigidMotion::Kind::fixed});
  }
  return s;
}

void Simulation::check_health() {
  const auto& p = dem_->particles();
  // A particle faster than contacts can throw one has gained energy from nowhere (too large a time
  // step): stop before NaNs reach the outputs. Below that, fast is not proof of a blow-up.
  const auto& lost = dem_->fastest_lost();
  // One that has left may have been fast: a granule pressed under a wall (the ring's groove
  // carrying it against a wall's edge) holds the contacts' elastic energy and takes it along when
  // it slips out (50 m/s seen in the shipped apparatus). Only a speed beyond what its contacts
  // could have stored (squeeze_speed_limit_) or a NaN is a blow-up. More than half lost fast (faster
  // than a drift) stops the run too: an opening. Those that drift out slowly, however many (a ring
  // carrying granules out under a wall in its grooves: a result of the geometry, warned about at
  // 10 % of the mass and in the summary), do not count, nor does the odd one squeezed out fast.
  if (!(lost.speed <= squeeze_speed_limit_) || 2 * dem_->lost_fast() > initial_count_) {
    char buf[512];
    if (!(lost.speed <= squeeze_speed_limit_))
      std::snprintf(buf, sizeof buf,
                    "numerical blow-up: particle %u left the domain at t = %.6g s at %.3g m/s from (%.4g, %.4g, %.4g) m, "
                    "faster than contacts can throw a granule (%.3g m/s; %zu of %zu particles lost); likely cause: the "
                    "time step (%.3g s, %.0f %% of the Rayleigh time) is too large for the contact stiffness",
                    lost.id, lost.time - time0_, lost.speed, lost.position.x(), lost.position.y(), lost.position.z(),
                    squeeze_speed_limit_, dem_->lost(), initial_count_, dt_, 100 * dt_ / rayleigh_);
    else
      std::snprintf(buf, sizeof buf,
                    "%zu of %zu particles left the domain faster than %.3g m/s (more than half; %zu lost in all), the "
                    "fastest (particle %u) at t = %.6g s at %.3g m/s from (%.4g, %.4g, %.4g) m; likely cause: an opening "
                    "in the walls (an open face, a gap under a wall) or a time step (%.3g s, %.0f %% of the Rayleigh "
                    "time) too large for the contacts",
                    dem_->lost_fast(), initial_count_, dem::DemSystem::kDriftSpeed, dem_->lost(), lost.id,
                    lost.time - time0_, lost.speed, lost.position.x(), lost.position.y(), lost.position.z(), dt_,
                    100 * dt_ / rayleigh_);
    throw RunFailure(buf);
  }
  // No source in a scene heats anything far past its hottest wall, granule or gas: a temperature
  // beyond that (or a non-finite one) is an unstable heat exchange, stopped before it spreads.
  const double hot = temperature_limit_, cold = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!(p.temperature[i] > cold && p.temperature[i] < hot)) {
      char buf[400];
      std::snprintf(buf, sizeof buf,
                    "numerical blow-up: particle %u at t = %.6g s (step %zu) has a surface temperature of %.4g K at "
                    "(%.4g, %.4g, %.4g) m; likely cause: an unstable heat exchange (numerics.thermal_interval too long "
                    "for its contacts, or the fluid energy below)",
                    p.id[i], dem_->time() - time0_, dem_->steps(), p.temperature[i], p.x[i], p.y[i], p.z[i]);
      throw RunFailure(buf);
    }
  if (fluid_) {
    const auto& T = fluid_->energy().temperature();
    const auto& g = fluid_->grid();
    for (std::size_t c = 0; c < T.size(); ++c)
      if (fluid_->open_fraction()[c] > 0 && !(T[c] > cold && T[c] < hot)) {
        const auto [i, j, k] = g.ijk(c);
        const Vec3 x = g.center(i, j, k);
        char buf[400];
        std::snprintf(buf, sizeof buf,
                      "numerical blow-up: fluid cell (%d, %d, %d) at (%.4g, %.4g, %.4g) m has a temperature of %.4g K at "
                      "t = %.6g s; likely cause: the melt/air flow moves more through a nearly closed cell than it holds "
                      "(walls or particles moving fast through the grid: a shorter numerics.coupling_interval helps)",
                      i, j, k, x.x(), x.y(), x.z(), T[c], dem_->time() - time0_);
        throw RunFailure(buf);
      }
  }
  // In the domain the same holds: a granule pinched between the ring's groove and a wall's edge is
  // thrown by the contacts' elastic energy (60 m/s seen in the shipped apparatus' pressed bed, still
  // touching both). Up to what contacts can store it is named (the fastest, in a warning and the
  // summary) and the mechanical book below decides; beyond, or as NaN, it is a blow-up.
  const double squeezed_before = fastest_squeezed_.speed;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double v2 = p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i];
    if (!std::isfinite(v2) || !std::isfinite(p.x[i] + p.y[i] + p.z[i]) || !(v2 <= squeeze_speed_limit_ * squeeze_speed_limit_)) {
      char buf[700];
      std::snprintf(buf, sizeof buf,
                    "numerical blow-up: particle %u at t = %.6g s (step %zu) moves at %.3g m/s at (%.4g, %.4g, %.4g) m "
                    "(%s), faster than contacts can throw a granule (%.3g m/s); likely cause: the time step (%.3g s, "
                    "%.0f %% of the Rayleigh time) is too large for the contact stiffness, or a wall moves through the "
                    "particles too fast",
                    p.id[i], dem_->time() - time0_, dem_->steps(), std::sqrt(v2), p.x[i], p.y[i], p.z[i],
                    surroundings(*dem_, i).c_str(), squeeze_speed_limit_, dt_, 100 * dt_ / rayleigh_);
      throw RunFailure(buf);
    }
    if (v2 > kSpeedLimit * kSpeedLimit && v2 > fastest_squeezed_.speed * fastest_squeezed_.speed) {
      fastest_squeezed_ = {p.id[i], std::sqrt(v2), dem_->time() - time0_, Vec3(p.x[i], p.y[i], p.z[i])};
      squeezed_touching_.clear();  // found below, once for this check's fastest
    }
  }
  if (fastest_squeezed_.speed > squeezed_before)
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.id[i] == fastest_squeezed_.id) squeezed_touching_ = surroundings(*dem_, i);
  check_energy_created();
}

void Simulation::check_buried() const {
  // A granule pressed into a wall deeper than its radius has no contact left to push it out and
  // stays in the part: silent garbage (the stress suite's 5000 N at 60 rpm on the ring's triangles).
  // Looked for at each output, against the parts' inside tests (the fluid's, or kept for this alone).
  const auto& p = dem_->particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 x(p.x[i], p.y[i], p.z[i]);
    const auto b = fluid_ ? fluid_->buried(x, p.radius[i]) : fluid::find_buried(buried_solids_, x, p.radius[i]);
    if (b.solid < 0) continue;
    char buf[700];
    std::snprintf(buf, sizeof buf,
                  "numerical blow-up: particle %u at t = %.6g s has gone into the %s: its centre, at (%.4g, %.4g, %.4g) m, "
                  "is %.3g mm inside it, deeper than its radius (%.3g mm), where no contact pushes it back out; likely "
                  "cause: a load beyond what the contact stiffness holds (physics.contact.youngs_modulus %.3g Pa; the "
                  "stamp's force, the ring's speed): a stiffer modulus or a smaller load",
                  p.id[i], dem_->time() - time0_, dem_->walls().part(b.wall).name.c_str(), p.x[i], p.y[i], p.z[i],
                  b.depth * 1e3, p.radius[i] * 1e3, youngs_modulus_);
    throw RunFailure(buf);
  }
}

void Simulation::check_energy_created() const {
  // Passive contacts and drag only dissipate what gravity, the moving walls and the fluid put in
  // (the rest the contacts store, elastically): energy beyond kEnergyCreatedLimit of the turnover
  // that came from nowhere is the time integration's, and everything downstream of it (frictional
  // heat, melting) would be too.
  const double residual = dem_->mechanical_residual();
  const double turnover = dem_->initial_kinetic_energy() + dem_->initial_elastic_energy() + std::abs(dem_->gravity_work()) +
                          std::abs(dem_->wall_work()) + std::abs(dem_->drag_work()) + dem_->dissipated();
  if (!(residual >= -kEnergyCreatedLimit * turnover)) {
    // Where it went, for the next one to be found: the fastest particle now and what it touches
    // (a 2-thread run does not repeat step for step, so one without a checkpoint cannot be replayed).
    const auto& p = dem_->particles();
    std::size_t fastest = 0;
    double v2_max = -1;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double v2 = p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i];
      if (v2 > v2_max) v2_max = v2, fastest = i;
    }
    char where[400] = "";
    if (p.size())
      std::snprintf(where, sizeof where, "; the fastest particle then: %u at %.3g m/s at (%.4g, %.4g, %.4g) m (%s)",
                    p.id[fastest], std::sqrt(v2_max), p.x[fastest], p.y[fastest], p.z[fastest],
                    surroundings(*dem_, fastest).c_str());
    char buf[600];
    std::snprintf(buf, sizeof buf,
                  "numerical blow-up: by t = %.6g s (step %zu) the contacts and the drag have dissipated %.3g J, %.3g J "
                  "more than gravity, the moving walls and the fluid put in (%.0f %% of the mechanical energy "
                  "turnover, created by the time integration); likely cause: the time step (%.3g s, %.0f %% of the "
                  "Rayleigh time) is too long for contacts under load (a pressed bed is stiffer than the Rayleigh "
                  "time assumes): use a smaller numerics.rayleigh_fraction",
                  std::max(0.0, dem_->time() - time0_), dem_->steps(), dem_->dissipated() - std::min(0.0, dem_->drag_work()),
                  -residual, 100 * -residual / turnover, dt_, 100 * dt_ / rayleigh_);
    throw RunFailure(std::string(buf) + where);
  }
}

RunSummary Simulation::run(RunObserver& observer) {
  for (const auto& w : warnings_) observer.warning(w);
  RunSummary sum;
  sum.threads = threads_;
  sum.dt_s = dt_;
  sum.rayleigh_fraction = dt_ / rayleigh_;
  sum.particles_initial = initial_count_;
  sum.solid_mass_initial_kg = initial_mass_;
  sum.contact_model = dem_->kernel().name();
  sum.modules = modules_;
  sum.not_run = not_run_;
  sum.settle_time_s = settle_;
  auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  std::size_t particle_steps = 0;
  const std::size_t report_every = std::max<std::size_t>(1, std::size_t(0.01 / dt_));  // progress every 10 ms simulated
  try {
    omp_set_num_threads(threads_);
    // Settling: walls at rest, no heat, time does not count yet (a restored run is set as saved).
    if (!restored_) {
      dem_->set_walls_moving(false);
      dem_->set_heat(false, false);
    }
    // The DEM runs in chunks up to the next step where something else happens (one parallel
    // region per chunk, not per step).
    const auto next_multiple = [](std::size_t k, std::size_t m) { return (k / m + 1) * m; };
    const auto run_dem = [&](std::size_t steps) {
      const std::size_t before = dem_->particle_steps();
      const auto from = std::chrono::steady_clock::now();
      dem_->run(steps);
      dem_seconds_ += seconds_since(from);
      particle_steps += dem_->particle_steps() - before;
    };
    // A checkpoint is due at multiples of checkpoint_steps_ DEM steps (settling included), and
    // whenever the observer asks the run to stop.
    bool interrupted = false;
    const auto at_checkpoint = [&] {
      const bool due = checkpoint_steps_ && dem_->steps() % checkpoint_steps_ == 0;
      const bool stop = observer.stop_requested();
      if (!due && !stop) return false;
      const auto from = std::chrono::steady_clock::now();
      wall_before_ += elapsed(), particle_steps_before_ += particle_steps;
      start = std::chrono::steady_clock::now(), particle_steps = 0;
      StateArchive ar;
      checkpoint(ar);
      observer.checkpoint(ar);
      output_seconds_ += seconds_since(from);
      interrupted = stop;
      return stop;
    };
    const auto next_checkpoint = [&] {
      return checkpoint_steps_ ? next_multiple(dem_->steps(), checkpoint_steps_) - dem_->steps() : ~std::size_t(0);
    };
    while (!running_ && dem_->time() < settle_ - 0.5 * dt_) {
      const auto left = std::size_t(std::max(1.0, std::ceil((settle_ - 0.5 * dt_ - dem_->time()) / dt_)));
      run_dem(std::min({left, next_multiple(dem_->steps(), report_every) - dem_->steps(), next_checkpoint()}));
      if (dem_->steps() % report_every == 0) {
        check_health();
        observer.progress("settling", dem_->time(), settle_, particle_steps / std::max(elapsed(), 1e-9));
      }
      if (at_checkpoint()) break;
    }
    if (!running_ && !interrupted) {
      dem_->set_walls_moving(true);
      dem_->set_heat(conduction_, friction_heating_);
      time0_ = dem_->time();
      if (fluid_) {
        fluid_->couple(dem_->particles(), 0.0);
        fluid_->particle_forces(dem_->particles());
        dem_->set_fluid_forces(true, fluid_->flow() != nullptr);
      }
      running_ = true;
      observer.row(make_row());
      molten_history_.emplace_back(0.0, molten_mass());
      lost_history_.emplace_back(0.0, dem_->lost_mass());
      observer.snapshot(make_snapshot(snapshot_++));
      next_output_ = interval_;
    }
    const std::size_t steps_total = std::size_t(std::llround(end_ / dt_));
    for (std::size_t& k = k_; !interrupted && k < steps_total;) {
      std::size_t to = std::min(steps_total, next_multiple(k, report_every));
      if (thermal_) to = std::min(to, next_multiple(k, thermal_interval_));
      if (fluid_) to = std::min(to, next_multiple(k, coupling_interval_));
      if (checkpoint_steps_) to = std::min(to, k + next_checkpoint());
      const double output_step = std::ceil((next_output_ - 0.5 * dt_) / dt_);  // where t first reaches it
      to = std::min(to, output_step > double(k) ? std::size_t(output_step) : k + 1);
      run_dem(to - k);
      k = to;
      if (thermal_ && (k % thermal_interval_ == 0 || k == steps_total)) {
        const auto thermal_from = std::chrono::steady_clock::now();
        const double since = (k % thermal_interval_ == 0 ? thermal_interval_ : k % thermal_interval_) * dt_;
        heat::FluidExchange exchange;
        if (fluid_) {  // convection sees the gas temperature of the particle's cell
          thermal_->convective_conductances(dem_->particles(), conductance_);
          for (double& g : conductance_) g *= since;
          fluid_->exchange_temperatures(dem_->particles(), conductance_, gas_temperature_);
          exchange = {&gas_temperature_, &melted_, &convective_};
        }
        // Melt leaves a moving particle with its share of the kinetic energy (the mechanical book).
        const double kinetic_before = dem_->kinetic_energy();
        const std::size_t gone = thermal_->update(dem_->particles(), since, molten_, exchange);
        dem_->add_removed_kinetic_energy(kinetic_before - dem_->kinetic_energy());
        if (fluid_) {  // the melt goes to the cell holding the particle (Eq. 15's source), the gas gives the heat
          auto& q = dem_->particles();
          try {
            for (std::size_t i = 0; i < q.size(); ++i) {
              const Vec3 x(q.x[i], q.y[i], q.z[i]);
              if (melted_[i] > 0) fluid_->add_melt(x, melted_[i]);
              if (convective_[i] != 0) fluid_->add_heat(x, -convective_[i]);
              if (molten_[i]) fluid_->collect_drag_heat(dem_->particles(), i);
            }
          } catch (const std::runtime_error& e) {
            throw RunFailure(std::string("fluid: ") + e.what() + fmt(" at t = %.6g s", dem_->time() - time0_));
          }
        }
        if (gone) dem_->remove(molten_);
        thermal_seconds_ += seconds_since(thermal_from);
      }
      if (fluid_ && (k % coupling_interval_ == 0 || k == steps_total)) {
        const double fluid_from = elapsed();
        try {
          const std::size_t since = k % coupling_interval_ == 0 ? coupling_interval_ : k % coupling_interval_;
          fluid_->couple(dem_->particles(), since * dt_);
          fluid_->particle_forces(dem_->particles());
          max_alpha_ = std::max(max_alpha_, fluid_->melt().max_alpha());
        } catch (const std::runtime_error& e) {
          throw RunFailure(std::string("fluid: ") + e.what() + fmt(" at t = %.6g s", dem_->time() - time0_));
        }
        fluid_seconds_ += elapsed() - fluid_from;
      }
      const double t = dem_->time() - time0_;
      if (k % report_every == 0) {
        check_health();
        observer.progress("running", t, end_, particle_steps / std::max(elapsed(), 1e-9));
      }
      if (t >= next_output_ - 0.5 * dt_ || k == steps_total) {
        check_health();
        const auto output_from = std::chrono::steady_clock::now();
        observer.row(make_row());
        molten_history_.emplace_back(t, molten_mass());
        lost_history_.emplace_back(t, dem_->lost_mass());
        if (!warned_lost_ && dem_->lost_mass() > 0.1 * initial_mass_) {
          const auto& f = dem_->fastest_lost();
          char buf[400];
          std::snprintf(buf, sizeof buf,
                        "%.3g g of solid (%zu particles, %.0f %% of the initial mass) has left the domain by t = %.4g s, "
                        "at most %.3g m/s (the fastest from (%.1f, %.1f, %.1f) mm); it is counted as lost (lost_mass_kg) "
                        "and, as solid no longer in the domain, in molten_mass_percent; melted_mass_percent is what melted",
                        dem_->lost_mass() * 1e3, dem_->lost(), 100 * dem_->lost_mass() / initial_mass_, t, f.speed,
                        f.position.x() * 1e3, f.position.y() * 1e3, f.position.z() * 1e3);
          observer.warning(buf);
          warned_lost_ = true;
        }
        check_buried();
        observer.snapshot(make_snapshot(snapshot_++));
        next_output_ += interval_;
        output_seconds_ += seconds_since(output_from);
      }
      if (k < steps_total && at_checkpoint()) break;
    }
    if (interrupted) {
      sum.status = "interrupted";
      sum.reason = fmt("stopped at t = %.6g s", std::max(0.0, dem_->time() - time0_)) +
                   " (a signal); meltsim run --resume continues from the checkpoint written then";
    }
  } catch (const RunFailure& e) {
    sum.status = "failed";
    sum.reason = e.what();
  }
  const auto& p = dem_->particles();
  sum.wall_time_s = wall_before_ + elapsed();
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) == 0) sum.peak_memory_mb = double(usage.ru_maxrss) / 1024;  // Linux: kB
  sum.simulated_time_s = std::max(0.0, dem_->time() - time0_);
  sum.steps = dem_->steps();
  sum.particles_final = p.size();
  sum.particles_lost = dem_->lost();
  sum.lost_mass_kg = dem_->lost_mass();
  sum.wall_contacts_without_history = dem_->walls().contacts_without_history();
  sum.fastest_squeezed_m_per_s = fastest_squeezed_.speed;
  sum.mechanical_energy = {{"initial_kinetic_J", dem_->initial_kinetic_energy()},
                           {"initial_elastic_J", dem_->initial_elastic_energy()}, {"gravity_work_J", dem_->gravity_work()},
                           {"wall_work_J", dem_->wall_work()}, {"drag_work_J", dem_->drag_work()},
                           {"kinetic_J", dem_->kinetic_energy()}, {"removed_kinetic_J", dem_->removed_kinetic_energy()},
                           {"dissipated_J", dem_->dissipated()}, {"residual_J", dem_->mechanical_residual()}};
  sum.particle_steps_per_s = double(particle_steps_before_ + particle_steps) / std::max(sum.wall_time_s, 1e-9);
  sum.solid_mass_final_kg = p.solid_mass_total();
  const double lost = dem_->lost_mass();
  const double gone = thermal_ ? molten_mass() + lost : initial_mass_ - sum.solid_mass_final_kg;
  sum.molten_mass_percent = initial_mass_ > 0 ? 100 * gone / initial_mass_ : 0.0;  // as make_row's
  sum.melted_mass_percent = initial_mass_ > 0 ? 100 * (gone - lost) / initial_mass_ : 0.0;
  // The rate and its window from the molten mass of the contract (melted + lost); the onset from
  // what melted, since solid can leave before anything melts.
  const auto melting = analyse_melting(molten_and_lost_history(), initial_mass_);
  sum.melting_rate_g_per_min = melting.rate_g_per_min;
  sum.melting_rate_window_s[0] = melting.window_s[0], sum.melting_rate_window_s[1] = melting.window_s[1];
  sum.melting_rate_steady = melting.steady;
  if (thermal_) {
    sum.melting_onset_s = analyse_melting(molten_history_, initial_mass_).onset_s;
    sum.energy_balance_relative_error =
        thermal_->balance_error(p, dem_->heat_from_walls() + dem_->friction_heat_particles() +
                                       (fluid_ ? fluid_->drag_heat_to_particles() : 0.0));
    const auto& walls = dem_->walls();
    for (std::size_t w = 0; w < walls.size(); ++w)
      sum.heat_by_part_J.push_back({walls.part(w).name, {dem_->heat_from_wall(w), dem_->friction_heat_from_wall(w)}});
  }
  {
    // Over the same rows, so melted + lost = the melting rate (least-squares slopes add).
    const bool window = sum.melting_rate_window_s[1] > sum.melting_rate_window_s[0];
    const double from = window ? sum.melting_rate_window_s[0] : 0.0;
    const double to = window ? sum.melting_rate_window_s[1] : sum.simulated_time_s;
    sum.lost_rate_g_per_min = rate_over(lost_history_, from, to);
    sum.melted_rate_g_per_min = thermal_ ? rate_over(molten_history_, from, to) : 0.0;
  }
  if (fluid_) {
    const auto& m = fluid_->melt();
    const auto& g = fluid_->grid();
    sum.fluid = {{"mode", fluid_->flow() ? "flow" : "static"}, {"cell_size_m", g.h}, {"cells", {g.nx, g.ny, g.nz}},
                 {"open_cells", fluid_->open_cells()}, {"open_volume_m3", fluid_->open_volume()},
                 {"melt_mass_kg", m.mass()}, {"melt_initial_kg", m.initial()}, {"melted_in_kg", m.melted_in()},
                 {"melt_out_kg", m.out()}, {"melt_out_of_reach_kg", m.out_of_reach()}, {"melt_moved_kg", m.moved()},
                 {"melt_balance_relative_error", m.balance_error()},
                 {"alpha_melt_max", max_alpha_}, {"open_fraction_updates", fluid_->mask_updates()}};
    const auto& e = fluid_->energy();
    double t_mean = 0, v = 0;
    for (std::size_t c = 0; c < g.cells(); ++c) {
      const double w = fluid_->open_fraction()[c] * fluid_->void_fraction()[c];
      t_mean += w * e.temperature(c), v += w;
    }
    sum.fluid["temperature_mean_K"] = v > 0 ? t_mean / v : 0.0;
    sum.fluid["wall_time_s"] = fluid_seconds_;  // the couplings: open fraction, void fraction, melt, heat, drag
    sum.fluid["wall_time_share"] = sum.wall_time_s > 0 ? fluid_seconds_ / sum.wall_time_s : 0.0;
    sum.fluid["energy"] = {{"stored_J", e.stored()}, {"from_walls_J", e.books().walls},
                           {"from_particles_J", e.books().particles}, {"melt_in_J", e.books().melt_in},
                           {"melt_out_J", e.books().melt_out}, {"displaced_J", e.books().displaced},
                           {"drag_heat_J", e.books().drag}, {"drag_heat_to_particles_J", fluid_->drag_heat_to_particles()},
                           {"balance_relative_error", e.balance_error()}};
    if (const auto* flow = fluid_->flow()) {
      // Newton's third law: the drag impulse the particles received against the momentum the flow's
      // drag term K (<u_p> - u) gave the fluid (the particles relax towards the fluid velocity of
      // the last coupling, the flow's drag term is implicit in its new velocity: they differ by that lag)
      const auto& st = flow->stats();
      const Vec3 jp = dem_->drag_impulse(), jf = st.drag_to_fluid, jw = st.drag_to_walls;
      const double scale = std::max({jp.norm(), jf.norm(), 1e-300});
      sum.fluid["flow"] = {{"steps", st.steps}, {"linear_iterations", st.linear_iterations},
                           {"max_continuity_error", st.max_continuity_error}, {"solid_updates", st.solid_updates},
                           {"drag_impulse_particles_Ns", {jp.x(), jp.y(), jp.z()}},
                           {"drag_impulse_fluid_Ns", {jf.x(), jf.y(), jf.z()}},
                           {"drag_impulse_walls_Ns", {jw.x(), jw.y(), jw.z()}},
                           {"drag_impulse_relative_mismatch", (jp + jf + jw).norm() / scale}};
    }
  }
  {
    // Per thread (a resume on another thread count adds its threads' phases to the first ones)
    auto phases = dem_phases();
    if (phases.size() < dem_phases_before_.size()) phases.resize(dem_phases_before_.size(), 0.0);
    for (std::size_t k = 0; k < dem_phases_before_.size(); ++k) phases[k] += dem_phases_before_[k];
    json threads = json::array();
    for (std::size_t t = 0; t + 6 <= phases.size(); t += 6)
      threads.push_back({{"pair_forces", phases[t]}, {"wall_contacts", phases[t + 1]}, {"integration", phases[t + 2]},
                         {"rebuild_and_first_barrier", phases[t + 3]}, {"waiting_for_other_threads", phases[t + 4]},
                         {"ghost_sums_and_kick", phases[t + 5]}});
    const double accounted = dem_seconds_ + thermal_seconds_ + fluid_seconds_ + output_seconds_;
    const auto by_team = dem_->steps_by_team();
    sum.wall_time_breakdown = {
        {"dem_s", dem_seconds_}, {"dem_threads_s", threads},
        {"dem_steps_on_one_thread", by_team[0]}, {"dem_steps_on_more_threads", by_team[1]},
        {"heat_shells_melting_s", thermal_seconds_}, {"fluid_s", fluid_seconds_}, {"output_s", output_seconds_},
        {"other_s", std::max(0.0, sum.wall_time_s - accounted)}};
  }
  if (fluid_ && fluid_->melt().out_of_reach() > 0)
    observer.warning(fmt("%.3g g of melt formed in pockets cut off from the fluid domain (granules under a wall) and left "
                         "it (counted in melt_out_kg; summary.json: fluid.melt_out_of_reach_kg)",
                         fluid_->melt().out_of_reach() * 1e3));
  if (sum.wall_contacts_without_history)
    observer.warning(fmt("%zu wall contact-steps found all %d friction history slots of their particle taken (that many wall "
                         "contacts at once) and had no tangential spring in that step (summary.json: "
                         "wall_contacts_without_history)",
                         sum.wall_contacts_without_history, dem::Walls::kSlots));
  if (dem_->lost()) {
    const auto& f = dem_->fastest_lost();
    char buf[800];
    std::snprintf(buf, sizeof buf,
                  "%zu particles left the domain and were removed (%.3g g, %.3g g/min over %s; in molten_mass_percent "
                  "and melting_rate_g_per_min, not in melted_*); the fastest, particle %u, at t = %.4g s from (%.1f, %.1f, %.1f) mm at %.3g m/s",
                  dem_->lost(), dem_->lost_mass() * 1e3, sum.lost_rate_g_per_min,
                  sum.melting_rate_window_s[1] > sum.melting_rate_window_s[0] ? "the melting rate's window" : "the run", f.id, f.time - time0_, f.position.x() * 1e3,
                  f.position.y() * 1e3, f.position.z() * 1e3, f.speed);
    if (f.speed > kSpeedLimit) {  // squeezed out under a wall, not a blow-up (check_health)
      const std::size_t used = std::strlen(buf);
      std::snprintf(buf + used, sizeof buf - used,
                    " (faster than %.3g m/s: a granule pressed under a wall that slipped out with its contacts' elastic "
                    "energy; below %.3g m/s, what those contacts can hold)",
                    kSpeedLimit, squeeze_speed_limit_);
    }
    observer.warning(buf);
  }
  if (fastest_squeezed_.speed > 0) {
    const auto& f = fastest_squeezed_;
    char buf[900];
    std::snprintf(buf, sizeof buf, "particle %u moved at %.3g m/s in the domain at t = %.4g s, at (%.1f, %.1f, %.1f) mm (%s; "
                         "fastest_squeezed_m_per_s): faster than %.3g m/s, within what contacts can throw a granule "
                         "(%.3g m/s): most likely a granule squeezed between a moving part and a wall's edge that slipped "
                         "out with the contacts' elastic energy; the mechanical energy book, not the speed, tells a "
                         "blow-up",
                         f.id, f.speed, f.time, f.position.x() * 1e3, f.position.y() * 1e3, f.position.z() * 1e3,
                         squeezed_touching_.c_str(), kSpeedLimit, squeeze_speed_limit_);
    observer.warning(buf);
  }
  return sum;
}

}  // namespace meltsim::solver
