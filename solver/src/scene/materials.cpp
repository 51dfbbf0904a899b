#include <meltsim/solver/materials.hpp>
#include <meltsim/solver/scene.hpp>

#include "suggest.hpp"

#include <array>
#include <fstream>
#include <sstream>
#include <string_view>

namespace meltsim::solver {

using nlohmann::json;

// examples/materials/*.json, compiled in (cmake/MeltsimEmbed.cmake).
extern const std::array<std::pair<std::string_view, std::string_view>, MELTSIM_MATERIAL_COUNT> embedded_materials;

std::vector<std::string> shipped_material_names() {
  std::vector<std::string> names;
  for (const auto& [file, text] : embedded_materials) names.emplace_back(file.substr(0, file.size() - 5));
  return names;
}

json shipped_material(const std::string& name, const std::string& key_path) {
  for (const auto& [file, text] : embedded_materials)
    if (file.substr(0, file.size() - 5) == name) return json::parse(text);
  std::string msg = "unknown material '" + name + "'. Valid: " + detail::join(shipped_material_names()) +
                    ", or a .json file relative to the scene";
  const std::string near = detail::closest(name, shipped_material_names());
  if (!near.empty()) msg += " (did you mean '" + near + "'?)";
  throw SceneError(key_path, msg);
}

json find_material(const std::string& reference, const std::filesystem::path& directory, const std::string& key_path) {
  if (reference.size() > 5 && reference.substr(reference.size() - 5) == ".json") {
    const auto file = directory / reference;
    std::ifstream in(file);
    if (!in) throw SceneError(key_path, "cannot open material file " + file.string());
    std::ostringstream s;
    s << in.rdbuf();
    try {
      return json::parse(s.str());
    } catch (const json::parse_error& e) {
      throw SceneError(key_path, file.string() + ": invalid JSON (byte " + std::to_string(e.byte) + ")");
    } catch (const json::exception& e) {  // a number out of range
      throw SceneError(key_path, file.string() + ": invalid JSON (" + std::string(e.what()) + ")");
    }
  }
  return shipped_material(reference, key_path);
}

}  // namespace meltsim::solver
