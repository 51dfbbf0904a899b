#pragma once
// The files of `meltsim geometry`: one STL per part, geometry.json (checks per part) and
// geometry.vtp (ParaView preview). fluid.msh is written by the builder itself (gmsh).
#include <meltsim/geometry/mesh_check.hpp>
#include <meltsim/geometry/model.hpp>
#include <meltsim/geometry/stl.hpp>
#include <meltsim/solver/scene.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>

namespace meltsim::postprocess {

struct GeometryOutputs {
  nlohmann::json report;                       // the content of geometry.json
  std::vector<std::filesystem::path> files;    // everything written, in order
};

GeometryOutputs write_geometry_outputs(const solver::Scene& scene, const geometry::GeometryModel& model,
                                       const std::filesystem::path& out_dir, geometry::StlFormat format);

// Writes text to `file` atomically (temporary beside it, then rename); throws OutputError.
void write_text_atomically(const std::filesystem::path& file, const std::string& text);

}  // namespace meltsim::postprocess
