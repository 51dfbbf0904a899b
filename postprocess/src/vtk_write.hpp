#pragma once
// Private to postprocess: write VTK XML PolyData and ImageData compressed (zlib, appended) and atomically.
#include <vtkImageData.h>
#include <vtkPolyData.h>

#include <filesystem>

namespace meltsim::postprocess::detail {

// Writes beside the target, then renames; throws std::runtime_error naming the file.
void write_polydata_atomically(const std::filesystem::path& file, vtkPolyData* poly);
void write_imagedata_atomically(const std::filesystem::path& file, vtkImageData* image);

}  // namespace meltsim::postprocess::detail
