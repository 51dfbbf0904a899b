#pragma once
// A design study: a base scene and the keys to vary, expanded into cases.
//   {"name": "grooves-speed", "scene": "../scenes/apparatus.json",
//    "set":  {"numerics.end_time": "20 s"},                       every case (optional)
//    "grid": {"geometry.ring.grooves.count": [0, 8], "geometry.ring.rpm": [1, 2, 3]},  all combinations
//    "zip":  {"physics.fluid.cell_size": ["4 mm", "2 mm"], "numerics.dt": ["1e-5 s", "5e-6 s"]},  paired
//    "labels": {"geometry.ring.grooves.count": "grooves"}}         folder-name parts (optional)
// Keys are `--set` key paths, values as in scenes (numbers, or strings with units). Cases are the
// product of the grid keys (the first varies slowest) and the zip rows (one more axis), in that order.
#include <nlohmann/json.hpp>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace meltsim::studies {

// A study that cannot run (its file, a parameter, a case's scene): one line naming the key.
struct StudyError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

struct Parameter {
  std::string key;    // key path, as for --set
  std::string label;  // its part of a case's folder name
  std::vector<nlohmann::json> values;
};

struct Case {
  std::size_t index = 0;               // in expansion order (also the Slurm array index)
  std::string name;                    // folder name, from the parameter values
  std::vector<nlohmann::json> values;  // one per Study::parameters
  std::vector<std::string> overrides;  // the study's `set`, then one KEY=VALUE per parameter
};

struct Study {
  std::filesystem::path file;        // the study file (absolute)
  std::filesystem::path base_scene;  // absolute
  std::string name;
  std::vector<std::string> fixed;    // the `set` overrides
  std::vector<Parameter> parameters;  // grid keys, then zip keys
  std::vector<Case> cases;
};

// Parses and expands a study file. Throws StudyError (bad file, empty list, zip lists of unequal
// length, a key varied twice, two cases with one folder name).
Study load_study(const std::filesystem::path& file);

// Resolves every case's scene (schema, units, geometry parameters) without running anything.
// Throws StudyError naming the case and the key.
void validate_cases(const Study& study);

// The case's scene document: the base scene with the overrides applied and file references
// (material files, STL parts) made absolute, so that it runs from the case folder.
nlohmann::json case_scene(const Study& study, const Case& c);

// The study as meltsim study writes it into OUT/study.resolved.json (for the report and for people).
nlohmann::json study_record(const Study& study);

}  // namespace meltsim::studies
