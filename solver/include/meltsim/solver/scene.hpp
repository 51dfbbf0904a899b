#pragma once
// A scene file: parsed, overridden from the command line, validated against the shipped JSON
// schema, with units converted to SI and every default filled in (the "resolved" scene).
#include <nlohmann/json.hpp>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace meltsim::solver {

// `text` with control characters escaped (\n, \r, \xNN): user text quoted in a message (a key
// with a newline in it, a --set argument) cannot break it into several lines. Idempotent.
std::string one_line(std::string_view text);

// Bad input. what() is one line that names the key path (or the file position), e.g.
// `particles.diameter: expected a length > 0, got "-3 mm"`.
struct SceneError : std::runtime_error {
  SceneError(const std::string& key_path, const std::string& message) : SceneError(one_line(key_path), one_line(message), 0) {}
  std::string key;

 private:
  SceneError(std::string k, const std::string& m, int)
      : std::runtime_error(k.empty() ? m : k + ": " + m), key(std::move(k)) {}
};

struct Scene {
  nlohmann::json resolved;           // SI numbers, defaults filled, material expanded
  std::filesystem::path file;        // the scene file (empty for scenes built in memory)
  std::string name() const { return resolved.value("name", "scene"); }
  std::filesystem::path directory() const { return file.empty() ? std::filesystem::current_path() : file.parent_path(); }
};

// Reads, overrides (`KEY.PATH=VALUE`, VALUE parsed as JSON else taken as a string) and resolves.
Scene load_scene(const std::filesystem::path& file, const std::vector<std::string>& overrides = {});
// The same for a scene file's text already in memory; `origin` names it in syntax errors.
Scene parse_scene(const std::string& text, const std::string& origin, const std::filesystem::path& directory = {},
                  const std::vector<std::string>& overrides = {});
// The same for a parsed document; `directory` resolves relative file names.
Scene resolve_scene(nlohmann::json document, const std::filesystem::path& directory = {},
                    const std::vector<std::string>& overrides = {});

// Applies one `KEY.PATH=VALUE` override to a raw document (arrays by index: `physics.gravity.2=-1`).
void apply_override(nlohmann::json& document, const std::string& assignment);

// Whether the resolved scene `now` has every value of `then`, a scene a checkpoint was made of: one
// of an older meltsim lacks the keys added since, which `now` resolves to their defaults.
bool scene_holds(const nlohmann::json& now, const nlohmann::json& then);

// The scene schema shipped with the program (solver/schema/scene.schema.json).
const nlohmann::json& scene_schema();

}  // namespace meltsim::solver
