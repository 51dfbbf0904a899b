// Writes the fuzzers' seed corpora and dictionaries into OUTDIR (scripts/fuzz runs it each time):
//   OUTDIR/scene/  the shipped example scenes, the malformed scenes of the bad-input battery, and
//                  a few scenes followed by --set overrides (NUL-separated, as fuzz_scene reads them)
//   OUTDIR/stl/    the malformed STL files of the battery and a valid cube, binary and ASCII
//   OUTDIR/scene.dict, OUTDIR/stl.dict  keys, units and keywords for libFuzzer's -dict
#include <meltsim/geometry/stl.hpp>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <string>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const fs::path source = MELTSIM_SOURCE_DIR;

std::string slurp(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + file.string());
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write(const fs::path& file, const std::string& bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + file.string());
}

// Binary STL as the battery stores it: a zero header, the count, then `bytes` zero bytes.
std::string binary_case(std::uint32_t count, std::size_t bytes) {
  std::string s(80, '\0');
  for (int i = 0; i < 4; ++i) s.push_back(char(count >> (8 * i) & 0xff));
  return s + std::string(bytes, '\0');
}

// Every property name and enum string of the scene schema, quoted as JSON strings.
void schema_words(const json& node, std::set<std::string>& out) {
  if (node.is_object()) {
    for (const auto& [key, value] : node.items()) {
      if (key == "properties" && value.is_object())
        for (const auto& [name, unused] : value.items()) out.insert(json(name).dump());
      if ((key == "enum" || key == "const") && (value.is_array() || value.is_string()))
        for (const auto& e : value.is_array() ? value : json::array({value}))
          if (e.is_string()) out.insert(e.dump());
      schema_words(value, out);
    }
  } else if (node.is_array()) {
    for (const auto& e : node) schema_words(e, out);
  }
}

// libFuzzer's dictionary: one quoted token a line, escapes only as \\, \" and \xAB.
void write_dict(const fs::path& file, const std::set<std::string>& words) {
  std::ofstream out(file);
  for (const auto& w : words) {
    out << '"';
    for (unsigned char c : w) {
      if (c == '"' || c == '\\') out << '\\' << c;
      else if (c >= 0x20 && c < 0x7f) out << c;
      else out << "\\x" << "0123456789abcdef"[c >> 4] << "0123456789abcdef"[c & 15];
    }
    out << "\"\n";
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_seeds OUTDIR\n";
    return 2;
  }
  const fs::path out = argv[1];
  fs::remove_all(out);
  fs::create_directories(out / "scene");
  fs::create_directories(out / "stl");
  int n = 0;
  auto seed = [&](const char* dir, const std::string& bytes) { write(out / dir / ("seed-" + std::to_string(n++)), bytes); };

  for (const auto& e : fs::directory_iterator(source / "examples/scenes"))
    if (e.path().extension() == ".json") seed("scene", slurp(e.path()));
  for (const auto& c : json::parse(slurp(source / "tests/verification/bad_input/scenes.json")))
    seed("scene", c["scene"].get<std::string>());
  const std::string box = slurp(source / "examples/scenes/box.json");
  seed("scene", box + '\0' + "geometry.size.0=\"30 mm\"" + '\0' + "numerics.end_time=2");
  seed("scene", box + '\0' + "particles.fill.count=1e12");
  seed("scene", box + '\0' + "physics.gravity.2=-1");
  seed("scene", slurp(source / "examples/scenes/apparatus.json") + '\0' + "geometry.ring.grooves.count=8" + '\0' +
                    "geometry.ring.grooves.width=6 mm");

  for (const auto& c : json::parse(slurp(source / "tests/verification/bad_input/stl.json")))
    seed("stl", c.contains("text") ? c["text"].get<std::string>()
                                   : binary_case(c["binary_count"].get<std::uint32_t>(), c["binary_bytes"].get<std::size_t>()));
  meltsim::geometry::TriangleMesh cube;
  for (int k = 0; k < 8; ++k) cube.vertices.emplace_back(k & 1, k >> 1 & 1, k >> 2 & 1);
  cube.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                    {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (auto format : {meltsim::geometry::StlFormat::binary, meltsim::geometry::StlFormat::ascii}) {
    const fs::path file = out / "cube.stl";
    meltsim::geometry::write_stl(file, cube, format, "cube");
    seed("stl", slurp(file));
    fs::remove(file);
  }

  // Units as they follow a number inside a string, and numbers at the edges of double.
  std::set<std::string> scene_words{" mm", " degC", " rpm", " kg", " g/min", " W/(m K)", " kJ/kg", " deg", " mm^3",
                                    " um", " N", " Pa s", " 1/s", "1e308", "-0", "4294967296", "1e-320"};
  schema_words(json::parse(slurp(source / "solver/schema/scene.schema.json")), scene_words);
  write_dict(out / "scene.dict", scene_words);
  write_dict(out / "stl.dict", {"solid", "endsolid", "facet normal", "outer loop", "vertex", "endloop", "endfacet",
                                "nan", "inf", "1e39", "-0", "\n"});
  std::cout << "fuzz_seeds: " << n << " seeds and 2 dictionaries in " << out.string() << "\n";
  return 0;
}
