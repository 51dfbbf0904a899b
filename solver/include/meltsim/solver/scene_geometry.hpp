#pragma once
// From a resolved scene to the geometry module's parameters and parts.
#include <meltsim/geometry/builder.hpp>
#include <meltsim/geometry/params.hpp>
#include <meltsim/solver/scene.hpp>

#include <filesystem>
#include <variant>

namespace meltsim::solver {

struct StlSceneParams {
  struct PartFile {
    std::filesystem::path file;
    std::string name;
  };
  std::vector<PartFile> parts;
  double scale = 1;  // file units to metres
  std::optional<geometry::Aabb> domain;
};

using GeometrySpec =
    std::variant<geometry::ApparatusParams, geometry::ExtruderParams, geometry::BoxParams, StlSceneParams>;

// Throws SceneError (key "geometry.<...>") when the parameters do not fit together.
GeometrySpec geometry_spec(const Scene& scene);

// Builds the scene's parts (and fluid domain); geometry problems become SceneErrors naming the key.
geometry::GeometryModel build_geometry(const Scene& scene, const geometry::BuildOptions& options = {});

}  // namespace meltsim::solver
