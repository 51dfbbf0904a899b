#include <meltsim/solver/materials.hpp>
#include <meltsim/solver/numerics_preset.hpp>
#include <meltsim/solver/scene.hpp>

#include "schema_resolver.hpp"
#include "suggest.hpp"

#include <algorithm>
#include <array>
#include <fstream>
#include <sstream>
#include <string_view>

namespace meltsim::solver {

using nlohmann::json;

extern const std::array<std::pair<std::string_view, std::string_view>, 1> embedded_schema;

namespace {

// Every material value a simulation needs (after a `base` is merged in).
constexpr std::array<const char*, 15> kMaterialKeys = {
    "density", "melt_density", "youngs_modulus", "poisson_ratio", "restitution",
    "friction", "wall_friction", "thermal_conductivity", "heat_capacity", "melting_temperature",
    "latent_heat", "melt_viscosity", "surface_tension", "wall_conductivity", "rolling_friction"};

std::string read_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw SceneError("", file.string() + ": cannot open the scene file");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Parses JSON and reports syntax errors as `file:line:column: message`.
json parse_json(const std::string& text, const std::string& origin) {
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    std::size_t line = 1, column = 1;
    for (std::size_t i = 0; i + 1 < e.byte && i < text.size(); ++i) {
      if (text[i] == '\n') ++line, column = 1;
      else ++column;
    }
    std::string what = e.what();
    const auto at = what.find("syntax error");
    if (at != std::string::npos) what = what.substr(at);
    throw SceneError("", origin + ":" + std::to_string(line) + ":" + std::to_string(column) + ": invalid JSON (" + what + ")");
  } catch (const json::exception& e) {
    // A number out of range (1e999): nlohmann says which literal but not where; find it.
    std::string what = e.what();
    if (const auto at = what.find("] "); at != std::string::npos) what = what.substr(at + 2);
    std::string where;
    const auto q0 = what.find('\''), q1 = what.rfind('\'');
    if (q0 != std::string::npos && q1 > q0) {
      const auto pos = text.find(what.substr(q0 + 1, q1 - q0 - 1));
      if (pos != std::string::npos) {
        const std::size_t line = 1 + std::size_t(std::count(text.begin(), text.begin() + std::ptrdiff_t(pos), '\n'));
        const auto nl = text.rfind('\n', pos);
        const std::size_t column = pos - (nl == std::string::npos ? std::size_t(0) : nl + 1) + 1;
        where = ":" + std::to_string(line) + ":" + std::to_string(column);
      }
    }
    throw SceneError("", origin + where + ": invalid JSON (" + what + ")");
  }
}

// The material as an object of SI values: a name or file expanded, a `base` merged in, checked.
json resolve_material(const detail::SchemaResolver& schema, const json& given, const std::filesystem::path& dir) {
  json raw = given.is_string() ? find_material(given.get<std::string>(), dir) : given;
  std::string origin = given.is_string() ? given.get<std::string>() : "";
  if (!raw.is_object()) throw SceneError("material", "a material file must hold a JSON object");
  if (raw.contains("base")) {
    if (!raw["base"].is_string()) throw SceneError("material.base", "expected a material name");
    json base = find_material(raw["base"].get<std::string>(), dir, "material.base");
    base.erase("sources");
    base.merge_patch(raw);  // the scene's values override the base's
    base.erase("base");
    raw = std::move(base);
  }
  json m;
  try {
    m = schema.resolve(schema.definition("material"), &raw, "material");
  } catch (const SceneError& e) {
    if (origin.empty()) throw;
    const std::string what = e.what();
    throw SceneError(e.key, (e.key.empty() ? what : what.substr(e.key.size() + 2)) + " (in material '" + origin + "')");
  }
  for (const char* key : kMaterialKeys)
    if (!m.contains(key)) throw SceneError(std::string("material.") + key, "missing (a material needs every value; start from \"base\": \"pp-moplen-rp210g\" to override single values)");
  if (!m.contains("name")) m["name"] = origin.empty() ? "custom" : origin;
  return m;
}

// Defaults that depend on other values, and checks across keys that a schema cannot express.
void resolve_dependent(json& scene) {
  json& g = scene["geometry"];
  if (g["kind"] == "melting_apparatus") {
    json& stamp = g["stamp"];
    if (!stamp.contains("position")) stamp["position"] = g["prechamber"]["height"];
  }
  const json& p = scene["particles"];
  if (p.contains("list") && p.contains("fill"))
    throw SceneError("particles.fill", "give either particles.list or particles.fill, not both");
  if (p.contains("fill")) {
    const json& f = p["fill"];
    if (f.contains("mass") == f.contains("count"))
      throw SceneError("particles.fill", "give exactly one of mass or count");
  }
}

}  // namespace

std::string one_line(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\n') out += "\\n";
    else if (c == '\r') out += "\\r";
    else if (u < 0x20 && c != '\t') out += "\\x" + std::string{"0123456789abcdef"[u >> 4], "0123456789abcdef"[u & 15]};
    else if (u == 0x7f) out += "\\x7f";
    else out += c;
  }
  return out;
}

bool scene_holds(const json& now, const json& then) {
  if (!then.is_object() || !now.is_object()) return now == then;
  for (const auto& [key, value] : then.items())
    if (!now.contains(key) || !scene_holds(now[key], value)) return false;
  return true;
}

const json& scene_schema() {
  static const json schema = json::parse(embedded_schema[0].second);
  return schema;
}

void apply_override(json& document, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw SceneError("", "--set " + assignment + ": expected KEY.PATH=VALUE");
  const std::string key = assignment.substr(0, eq), text = assignment.substr(eq + 1);
  json value;
  try {
    value = json::parse(text);
  } catch (const json::parse_error&) {
    // not JSON: a plain string such as "5.5 mm" or helical; JSON strings must be UTF-8 (the
    // resolved scene is written out as JSON)
    try {
      (void)json(text).dump();
    } catch (const json::exception&) {
      throw SceneError(key, "--set: the value is not valid UTF-8 text");
    }
    value = text;
  } catch (const json::exception&) {
    throw SceneError(key, "--set " + assignment + ": the number is out of range");
  }
  json* node = &document;
  std::stringstream parts(key);
  std::string part, walked;
  std::vector<std::string> names;
  while (std::getline(parts, part, '.')) names.push_back(part);
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string& name = names[i];
    if (name.empty()) throw SceneError("", "--set " + assignment + ": empty key in the path");
    walked += (walked.empty() ? "" : ".") + name;
    const bool last = i + 1 == names.size();
    if (node->is_array()) {
      std::size_t index = 0;
      try {
        index = std::stoul(name);
      } catch (...) {
        throw SceneError(walked, "is a list: index it with a number");
      }
      if (index >= node->size()) throw SceneError(walked, "index out of range (the list has " + std::to_string(node->size()) + " items)");
      node = &(*node)[index];
    } else {
      if (!name.empty() && name.find_first_not_of("0123456789") == std::string::npos)
        throw SceneError(walked, "is not a list in the scene file; set the whole value instead (--set " +
                                     walked.substr(0, walked.rfind('.')) + "=[...])");
      if (!node->is_object()) *node = json::object();
      node = &(*node)[name];
    }
    if (last) *node = value;
  }
}

Scene resolve_scene(json document, const std::filesystem::path& directory, const std::vector<std::string>& overrides) {
  if (!document.is_object()) throw SceneError("", "a scene must be a JSON object");
  for (const auto& o : overrides) apply_override(document, o);
  apply_numerics_preset(document);
  const detail::SchemaResolver schema(scene_schema());
  json resolved = schema.resolve(scene_schema(), &document, "");
  resolved["material"] = resolve_material(schema, resolved["material"], directory);
  resolve_dependent(resolved);
  // Part files as absolute paths: the resolved scene (a run's scene.resolved.json, a study case's
  // scene.json) then runs from any folder.
  if (resolved["geometry"].value("kind", "") == "stl" && resolved["geometry"].contains("parts"))
    for (auto& part : resolved["geometry"]["parts"])
      if (part.contains("file") && part["file"].is_string())
        part["file"] = std::filesystem::absolute(directory / part["file"].get<std::string>()).lexically_normal().string();
  Scene scene;
  scene.resolved = std::move(resolved);
  return scene;
}

Scene parse_scene(const std::string& text, const std::string& origin, const std::filesystem::path& directory,
                  const std::vector<std::string>& overrides) {
  return resolve_scene(parse_json(text, origin), directory, overrides);
}

Scene load_scene(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  Scene scene = parse_scene(read_file(file), file.string(), file.parent_path(), overrides);
  scene.file = file;
  return scene;
}

}  // namespace meltsim::solver
