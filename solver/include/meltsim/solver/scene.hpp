#pragma once
// A scene file: parsed, overridden from the command line, validated against the shipped JSON
// schema, with units converted to SI and every default filled in (the "resolved" scene).
#include <nlohmann/json.hpp>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace meltsim::solver {

// Bad input. what() is one line that names the key path (or the file position), e.g.
// `particles.diameter: expected a length > 0, got "-3 mm"`.
struct SceneError : std::runtime_error {
  SceneError(std::string key_path, const std::string& message)
      : std::runtime_error(key_path.empty() ? message : key_path + ": " + message), key(std::move(key_path)) {}
  std::string key;
};

struct Scene {
  nlohmann::json resolved;           // SI numbers, defaults filled, material expanded
  std::filesystem::path file;        // the scene file (empty for scenes built in memory)
  std::string name() const { return resolved.value("name", "scene"); }
  std::filesystem::path directory() const { return file.empty() ? std::filesystem::current_path() : file.parent_path(); }
};

// Reads, overrides (`KEY.PATH=VALUE`, VALUE parsed as JSON else taken as a string) and resolves.
Scene load_scene(const std::filesystem::path& file, const std::vector<std::string>& overrides = {});
// The same for a document already in memory; `directory` resolves relative file names.
Scene resolve_scene(nlohmann::json document, const std::filesystem::path& directory = {},
                    const std::vector<std::string>& overrides = {});

// Applies one `KEY.PATH=VALUE` override to a raw document (arrays by index: `physics.gravity.2=-1`).
void apply_override(nlohmann::json& document, const std::string& assignment);

// The scene schema shipped with the program (solver/schema/scene.schema.json).
const nlohmann::json& scene_schema();

}  // namespace meltsim::solver
