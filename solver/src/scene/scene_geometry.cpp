// The scene's geometry section -> the geometry module's parameters, checked (no gmsh, no CGAL:
// `meltsim check` and the scene fuzzer stop here). Building the parts is in scene_build.cpp.
#include <meltsim/solver/scene_geometry.hpp>

namespace meltsim::solver {

using nlohmann::json;
namespace g = meltsim::geometry;

namespace {

g::GroovePattern pattern(const json& grooves) {
  const std::string p = grooves.at("pattern");
  if (grooves.at("count").get<int>() == 0 || p == "none") return g::GroovePattern::none;
  return p == "axial" ? g::GroovePattern::axial : g::GroovePattern::helical;
}

g::GrooveParams grooves_from(const json& j) {
  g::GrooveParams out;
  out.count = j.at("count");
  out.width = j.at("width");
  out.depth = j.at("depth");
  out.pattern = pattern(j);
  out.helix_angle = out.pattern == g::GroovePattern::helical ? j.at("helix_angle").get<double>() : 0.0;
  return out;
}

g::ApparatusParams apparatus(const json& j) {
  g::ApparatusParams p;
  const json& r = j.at("ring");
  p.ring.diameter = r.at("diameter");
  p.ring.width = r.at("width");
  p.ring.inner_diameter = r.at("inner_diameter");
  p.ring.grooves = grooves_from(r.at("grooves"));
  const json& c = j.at("prechamber");
  p.prechamber.width = c.at("width");
  p.prechamber.depth = c.at("depth");
  p.prechamber.height = c.at("height");
  p.prechamber.wall_thickness = c.at("wall_thickness");
  p.prechamber.gap = c.at("gap");
  const json& s = j.at("stamp");
  p.stamp.thickness = s.at("thickness");
  p.stamp.position = s.at("position");
  p.mesh_size = j.at("mesh").at("size");
  return p;
}

g::ExtruderParams extruder(const json& j) {
  g::ExtruderParams p;
  const json& b = j.at("barrel");
  p.barrel.diameter = b.at("diameter");
  p.barrel.length = b.at("length");
  p.barrel.wall_thickness = b.at("wall_thickness");
  p.barrel.grooves = grooves_from(b.at("grooves"));
  p.barrel.grooves_length = b.at("grooves").at("length");
  const json& s = j.at("screw");
  p.screw.pitch = s.at("pitch");
  p.screw.flight_width = s.at("flight_width");
  p.screw.clearance = s.at("clearance");
  p.screw.channel_depth_feed = s.at("channel_depth").at("feed");
  p.screw.channel_depth_metering = s.at("channel_depth").at("metering");
  p.screw.zone_feed = s.at("zones").at("feed");
  p.screw.zone_compression = s.at("zones").at("compression");
  p.screw.zone_metering = s.at("zones").at("metering");
  p.screw.flights = s.at("flights");
  const json& h = j.at("hopper");
  p.hopper.length = h.at("length");
  p.hopper.width = h.at("width");
  p.hopper.position = h.at("position");
  p.mesh_size = j.at("mesh").at("size");
  return p;
}

g::Vec3 vec(const json& a) { return {a.at(0).get<double>(), a.at(1).get<double>(), a.at(2).get<double>()}; }

StlSceneParams stl(const json& j, const std::filesystem::path& dir) {
  StlSceneParams p;
  const std::string u = j.at("units");
  p.scale = u == "mm" ? 1e-3 : u == "cm" ? 1e-2 : u == "in" ? 0.0254 : 1.0;
  for (const auto& part : j.at("parts")) {
    const std::filesystem::path file = part.at("file").get<std::string>();
    p.parts.push_back({dir / file, part.value("name", file.stem().string())});
  }
  if (j.contains("domain")) {
    g::Aabb box;
    box.expand(vec(j["domain"]["box"][0]));
    box.expand(vec(j["domain"]["box"][1]));
    p.domain = box;
  }
  return p;
}

}  // namespace

GeometrySpec geometry_spec(const Scene& scene) {
  const json& j = scene.resolved.at("geometry");
  const std::string kind = j.at("kind");
  try {
    if (kind == "melting_apparatus") {
      auto p = apparatus(j);
      g::validate(p);
      return p;
    }
    if (kind == "screw_extruder") {
      auto p = extruder(j);
      g::validate(p);
      return p;
    }
    if (kind == "box") {
      g::BoxParams p;
      p.size = vec(j.at("size"));
      p.origin = vec(j.at("origin"));
      g::validate(p);
      return p;
    }
  } catch (const g::ParameterError& e) {
    throw SceneError("geometry." + e.key, e.what());
  }
  StlSceneParams p = stl(j, scene.directory());
  for (std::size_t i = 0; i < p.parts.size(); ++i)
    if (!std::filesystem::is_regular_file(p.parts[i].file))
      throw SceneError("geometry.parts[" + std::to_string(i) + "].file", "no such file: " + p.parts[i].file.string());
  return p;
}

}  // namespace meltsim::solver
