#pragma once
// STL in and out. Reading accepts binary and ASCII and welds the triangle soup into an indexed mesh.
#include <meltsim/geometry/triangle_mesh.hpp>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace meltsim::geometry {

enum class StlFormat { binary, ascii };

// A malformed file. what() names the file and the position (ASCII line or binary byte offset).
struct StlError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// weld_tolerance: vertices closer than this (in the file's units, metres by convention) are merged.
TriangleMesh read_stl(const std::filesystem::path& file, double weld_tolerance = 1e-9);
// The same for a file's bytes already in memory; `file` only names it in messages.
TriangleMesh parse_stl(std::string_view data, const std::filesystem::path& file, double weld_tolerance = 1e-9);
// Writes to `file` atomically (a temporary beside it, then rename). Throws std::runtime_error on I/O errors.
void write_stl(const std::filesystem::path& file, const TriangleMesh& mesh, StlFormat format,
               const std::string& solid_name = "meltsim");

}  // namespace meltsim::geometry
