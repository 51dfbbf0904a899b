// libFuzzer target: the scene loader that `meltsim check` and `meltsim run` start with (JSON
// syntax, schema, units, materials, --set overrides, the geometry rules across keys).
// Input: the scene text, optionally followed by NUL-separated --set assignments (KEY.PATH=VALUE).
// A SceneError is a clean rejection (meltsim exits 2); it must still be one line that says
// something. Anything else escaping, a crash or a sanitizer report is a finding.
#include <meltsim/solver/scene.hpp>
#include <meltsim/solver/scene_geometry.hpp>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const std::size_t nul = input.find('\0');
  const std::string text(input.substr(0, nul));
  std::vector<std::string> overrides;
  for (std::size_t at = nul; at != std::string_view::npos && at < input.size();) {
    const std::size_t next = input.find('\0', at + 1);
    overrides.emplace_back(input.substr(at + 1, next == std::string_view::npos ? next : next - at - 1));
    at = next;
  }
  try {
    // Material files named by the scene are looked up beside the shipped example scenes.
    const auto scene = meltsim::solver::parse_scene(text, "fuzz.json", MELTSIM_SOURCE_DIR "/examples/scenes", overrides);
    meltsim::solver::geometry_spec(scene);
  } catch (const meltsim::solver::SceneError& e) {
    const std::string_view what = e.what();
    if (what.empty() || what.find_first_of("\n\r") != std::string_view::npos) {
      std::fprintf(stderr, "finding: a rejection that is not one line: '%s'\n", e.what());
      std::abort();
    }
  }
  return 0;
}
