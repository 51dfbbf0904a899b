#pragma once
// ParaView preview of a geometry: all parts in one VTK XML PolyData file, a cell array "part"
// (the index into the parts list) and a field array "part_names".
#include <meltsim/geometry/model.hpp>

#include <filesystem>

namespace meltsim::postprocess {

// Written atomically (temporary beside the target, then rename); throws std::runtime_error.
void write_geometry_vtp(const std::filesystem::path& file, const geometry::GeometryModel& model);

}  // namespace meltsim::postprocess
