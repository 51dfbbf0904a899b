#pragma once
// ParaView preview of a geometry: all parts in one VTK XML PolyData file, a cell array "part"
// (the index into the parts list) and a field array "part_names".
#include <meltsim/geometry/model.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace meltsim::postprocess {

// Written atomically (temporary beside the target, then rename); throws std::runtime_error.
void write_geometry_vtp(const std::filesystem::path& file, const geometry::GeometryModel& model);

// The same file from named meshes (the run's parts use it too); `float_points`: single precision.
struct NamedMesh {
  const std::string& name;
  const geometry::TriangleMesh& mesh;
};
void write_meshes_vtp(const std::filesystem::path& file, const std::vector<NamedMesh>& meshes, bool float_points);

}  // namespace meltsim::postprocess
