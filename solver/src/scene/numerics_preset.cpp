#include <meltsim/solver/numerics_preset.hpp>

#include <algorithm>
#include <sstream>

namespace meltsim::solver {

using nlohmann::json;

namespace {
using Values = std::vector<std::pair<std::string, json>>;

// `base` with the keys of `changes` replaced (or added) and the keys in `drop` left out.
Values derived(Values base, const Values& changes, const std::vector<std::string>& drop = {}) {
  std::erase_if(base, [&](const auto& kv) { return std::find(drop.begin(), drop.end(), kv.first) != drop.end(); });
  for (const auto& change : changes) {  // not a structured binding: clang 14 cannot capture one
    const std::string& key = change.first;
    const auto it = std::find_if(base.begin(), base.end(), [&](const auto& kv) { return kv.first == key; });
    if (it != base.end()) it->second = change.second;
    else base.emplace_back(key, change.second);
  }
  return base;
}
}  // namespace

const std::vector<NumericsPreset>& numerics_presets() {
  // The figures behind these choices: bench/README.md "bench_work_precision".
  static const Values paper = {{"numerics.dt", "auto"},
                               {"numerics.rayleigh_fraction", 0.2},
                               {"numerics.coupling_interval", 100},
                               {"numerics.thermal_interval", 50},
                               {"physics.melting.shells", 3},
                               {"physics.fluid.cell_size", "4 mm"},
                               {"physics.contact.youngs_modulus", "1e8 Pa"},
                               {"physics.heat.area_correction", true},
                               {"geometry.mesh.size", "2 mm"}};
  static const std::vector<NumericsPreset> presets = {
      {"paper",
       "the shipped apparatus' settings, after the paper: 3 shells, fluid every 100 DEM steps, 4 mm cells, E softened to "
       "1e8 Pa with the conduction areas corrected back, heat every 50 steps, the walls meshed at 2 mm, the time step 20 % "
       "of the Rayleigh time of a granule melted to r_min",
       paper},
      // The softened modulus was the largest error of `paper` on the work-precision scene; the
      // material's own modulus costs sqrt(E / 1e8) more steps (3.2x for PP).
      // Both below also take the parts' exact surfaces where they are known (the apparatus' ring,
      // stamp and prechamber; docs/dem.md): exact geometry, and their contacts cost less.
      {"accurate", "as paper, but the material's own Young's modulus (no softening) and the parts' exact surfaces",
       derived(paper, {{"geometry.mesh.wall_contacts", "exact"}},
               {"physics.contact.youngs_modulus", "physics.heat.area_correction"})},
      // A softer modulus, or a step sized for whole granules (mass scaling), made the pressed apparatus
      // unstable or inflated its frictional heat; more inertia keeps every contact's step against its period, so the step
      // grows with sqrt(density_scaling) at the same accuracy as long as inertia does not matter
      // (the pressed bed's inertial number: about 6e-4, 6e-3 scaled; the weight stays real). Heat about every 0.3 ms
      // (paper: 0.09 ms), the fluid as paper in steps; the parts' exact surfaces, their triangles at 4 mm.
      // The factor: the rate's bias grows about with its square root (+1.4 % at 25, +2-3 % at 100,
      // +2.8 % at 64 over three runs, +0.7 % at 49 over seven: docs/work-precision.md), the step
      // does not move it (half the step at 100: the same rate); so 49 and a step of 25 % of the
      // scaled Rayleigh time (the stress suite's pressed apparatus holds at 35 %, stops at 50 %).
      {"fast",
       "as paper, but the granules' inertia scaled by 49 (numerics.density_scaling) and the step 25 % of their Rayleigh "
       "time (8.75x paper's, for a bed pressed quasi-statically), heat every 17 DEM steps, the parts' exact surfaces "
       "(their triangles, where still needed, at 4 mm)",
       derived(paper, {{"numerics.density_scaling", 49},
                       {"numerics.rayleigh_fraction", 0.25},
                       {"numerics.thermal_interval", 17},
                       {"geometry.mesh.size", "4 mm"},
                       {"geometry.mesh.wall_contacts", "exact"}})},
  };
  return presets;
}

void apply_numerics_preset(json& document) {
  if (!document.is_object() || !document.contains("numerics") || !document["numerics"].is_object()) return;
  const json& name = document["numerics"].value("preset", json());
  if (!name.is_string()) return;
  for (const auto& preset : numerics_presets()) {
    if (preset.name != name.get<std::string>()) continue;
    for (const auto& [key, value] : preset.values) {
      json* node = &document;
      std::stringstream path(key);
      std::string part;
      std::vector<std::string> parts;
      while (std::getline(path, part, '.')) parts.push_back(part);
      bool settable = true;
      for (std::size_t i = 0; i + 1 < parts.size() && settable; ++i) {
        if (!node->contains(parts[i])) (*node)[parts[i]] = json::object();
        node = &(*node)[parts[i]];
        // e.g. "heat": false switches heat off as a whole: nothing of it to set
        settable = node->is_object();
      }
      if (settable && !node->contains(parts.back())) (*node)[parts.back()] = value;
    }
  }
}

}  // namespace meltsim::solver
