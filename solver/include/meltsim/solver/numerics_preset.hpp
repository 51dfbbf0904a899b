#pragma once
// numerics.preset: a named set of numerical settings (paper | accurate | fast, SCENE.md), chosen
// from the work-precision front of bench/work_precision (bench/README.md). A preset only fills the
// keys a scene leaves out: what the scene (or --set) gives explicitly wins.
#include <nlohmann/json.hpp>

#include <string>
#include <utility>
#include <vector>

namespace meltsim::solver {

struct NumericsPreset {
  std::string name, description;
  std::vector<std::pair<std::string, nlohmann::json>> values;  // key path -> value (units allowed)
};

const std::vector<NumericsPreset>& numerics_presets();

// Fills the keys of document["numerics"]["preset"] that the (unresolved) document does not give.
// An unknown name is left for the schema to refuse.
void apply_numerics_preset(nlohmann::json& document);

}  // namespace meltsim::solver
