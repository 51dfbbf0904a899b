#pragma once
// The material library: materials shipped inside the program (examples/materials/*.json) and
// material files next to a scene.
#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace meltsim::solver {

std::vector<std::string> shipped_material_names();
// The raw (unresolved) text of a shipped material, parsed; throws SceneError if unknown.
nlohmann::json shipped_material(const std::string& name, const std::string& key_path = "material");

// A material reference as a scene writes it: a shipped name, or a .json file relative to
// `directory`. Returns the raw material object (units not yet converted).
nlohmann::json find_material(const std::string& reference, const std::filesystem::path& directory,
                             const std::string& key_path = "material");

}  // namespace meltsim::solver
