#pragma once
// Initial particles of a scene: an explicit list, or a fill (a mass or a count of particles with a
// size distribution) placed without overlap on a jittered lattice in a region, seeded and
// reproducible. Errors name the scene key (`particles.fill`, `particles.list[3].position`).
#include <meltsim/geometry/types.hpp>
#include <meltsim/solver/dem/particles.hpp>

#include <nlohmann/json.hpp>

#include <functional>

namespace meltsim::solver {

struct FillRegion {
  geometry::Aabb box;                                             // where a fill puts centres
  geometry::Aabb domain;                                          // where listed particles may be
  std::function<double(const geometry::Vec3&)> clearance;        // distance to the nearest solid (> 0 free)
};

// `particles`: the resolved scene's particles section; density from the material.
dem::Particles make_particles(const nlohmann::json& particles, double density, const FillRegion& region);

// The largest diameter the size distribution can produce (for cell sizes and time steps).
double largest_diameter(const nlohmann::json& diameter);
double smallest_diameter(const nlohmann::json& diameter);

}  // namespace meltsim::solver
