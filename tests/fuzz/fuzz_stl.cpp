// libFuzzer target: the STL reader (binary and ASCII, told apart as read_stl does, then welded).
// An StlError is a clean rejection (meltsim exits 2 naming the file position); it must be one line.
// A mesh that is accepted must be well formed: indices in range, coordinates finite.
// Anything else escaping, a crash, a sanitizer report, a hang or a huge allocation is a finding.
#include <meltsim/geometry/stl.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

namespace {
[[noreturn]] void finding(const char* what) {
  std::fprintf(stderr, "finding: %s\n", what);
  std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace meltsim::geometry;
  try {
    const TriangleMesh mesh = parse_stl({reinterpret_cast<const char*>(data), size}, "fuzz.stl");
    if (mesh.triangles.empty()) finding("a mesh without triangles was accepted");
    for (const auto& t : mesh.triangles)
      for (auto v : t)
        if (v >= mesh.vertices.size()) finding("a triangle index beyond the vertices");
    for (const auto& p : mesh.vertices)
      if (!p.allFinite()) finding("a non-finite vertex was accepted");
  } catch (const StlError& e) {
    const std::string_view what = e.what();
    if (what.empty() || what.find('\n') != std::string_view::npos) {
      std::fprintf(stderr, "finding: a rejection that is not one line: '%s'\n", e.what());
      std::abort();
    }
  }
  return 0;
}
