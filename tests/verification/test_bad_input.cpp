// Bad input as data, replayed by one driver: every malformed scene (bad_input/scenes.json, checked
// with `meltsim check`, or `meltsim run` where the problem shows only when the particles are
// placed) and every malformed STL file (bad_input/stl.json, through `meltsim geometry`) ends with
// exit code 2 and one line that names what is wrong (the expected text: a key path or a file
// position), and a refused run leaves its output folder empty.
#include "../support/files.hpp"
#include "../support/run_command.hpp"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;

namespace {
nlohmann::json cases(const char* file) {
  return nlohmann::json::parse(meltsim::test::slurp(fs::path(MELTSIM_SOURCE_DIR) / "tests/verification/bad_input" / file));
}

void expect_one_clear_line(const meltsim::test::CommandResult& r, const std::string& name, const std::string& expect) {
  EXPECT_EQ(r.exit_code, 2) << name << ":\n" << r.output;
  EXPECT_EQ(r.lines(), 1) << name << ":\n" << r.output;
  EXPECT_NE(r.output.find(expect), std::string::npos) << name << ": expected '" << expect << "' in: " << r.output;
  EXPECT_EQ(r.output.find("terminate"), std::string::npos) << name;  // no crash, no stack trace
}
}  // namespace

TEST(BadInput, EveryMalformedSceneExitsTwoWithOneLineNamingIt) {
  const auto all = cases("scenes.json");
  ASSERT_GE(all.size(), 30u);
  const fs::path dir = fs::temp_directory_path() / "meltsim_bad_scenes";
  for (const auto& c : all) {
    fs::remove_all(dir);
    fs::create_directories(dir);
    std::ofstream(dir / "s.json") << c["scene"].get<std::string>();
    const std::string name = c["name"], command = c["command"];
    const fs::path out = dir / "out";
    const auto r = meltsim::test::run(command + " " + (dir / "s.json").string() +
                                      (command == "run" ? " --quiet --out " + out.string() : ""));
    expect_one_clear_line(r, name, c["expect"]);
    if (command == "run") EXPECT_FALSE(fs::exists(out) && !fs::is_empty(out)) << name << ": a refused run wrote files";
  }
}

TEST(BadInput, EveryMalformedStlExitsTwoWithOneLineNamingIt) {
  const auto all = cases("stl.json");
  ASSERT_GE(all.size(), 10u);
  const fs::path dir = fs::temp_directory_path() / "meltsim_bad_stl";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "s.json")
      << R"({"geometry": {"kind": "stl", "parts": [{"file": "p.stl"}], "domain": {"box": [[-1, -1, -1], [1, 1, 1]]}}})";
  for (const auto& c : all) {
    {
      std::ofstream stl(dir / "p.stl", std::ios::binary | std::ios::trunc);
      if (c.contains("text")) {
        stl << c["text"].get<std::string>();
      } else {  // binary: an 80-byte header, the triangle count, then `binary_bytes` zero bytes
        const std::string header(80, '\0');
        const auto count = c["binary_count"].get<std::uint32_t>();
        stl.write(header.data(), 80);
        stl.write(reinterpret_cast<const char*>(&count), 4);
        const std::string body(c["binary_bytes"].get<std::size_t>(), '\0');
        stl.write(body.data(), std::streamsize(body.size()));
      }
    }
    const auto r = meltsim::test::run("geometry " + (dir / "s.json").string() + " --out " + (dir / "out").string());
    expect_one_clear_line(r, c["name"], c["expect"]);
  }
}
