#pragma once
// Private to postprocess: write VTK XML PolyData and ImageData compressed (zlib, appended) and a
// rendered window as PNG, each atomically.
#include <vtkImageData.h>
#include <vtkPolyData.h>
#include <vtkRenderWindow.h>

#include <filesystem>

namespace meltsim::postprocess::detail {

// Writes beside the target, then renames; throws std::runtime_error naming the file.
void write_polydata_atomically(const std::filesystem::path& file, vtkPolyData* poly);
void write_imagedata_atomically(const std::filesystem::path& file, vtkImageData* image);
// Renders the window and writes its pixels as PNG, beside the target, then renamed.
void write_window_png(vtkRenderWindow* window, const std::filesystem::path& file);

}  // namespace meltsim::postprocess::detail
