// The meltsim command's contract for bad input: exit code 2 and one line naming the key.
#include "../support/run_command.hpp"

#include <gtest/gtest.h>

#include <filesystem>

using meltsim::test::run;
using meltsim::test::source;

namespace {
const std::string apparatus = source("examples/scenes/apparatus.json");
const std::string screw = source("examples/scenes/screw.json");

// Expects exit 2 and a single error line that mentions `key`.
void expect_bad_input(const std::string& args, const std::string& key) {
  const auto r = run(args);
  EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
  EXPECT_EQ(r.lines(), 1) << args << "\n" << r.output;
  EXPECT_NE(r.output.find("error: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(key), std::string::npos) << "expected '" << key << "' in: " << r.output;
}
}  // namespace

TEST(Cli, NegativeOrZeroSizes) {
  expect_bad_input("check " + apparatus + " --set 'geometry.ring.diameter=-300 mm'", "geometry.ring.diameter");
  expect_bad_input("check " + apparatus + " --set geometry.prechamber.height=0", "geometry.prechamber.height");
  expect_bad_input("check " + screw + " --set 'geometry.screw.pitch=0 mm'", "geometry.screw.pitch");
}

TEST(Cli, GroovesWiderThanTheCircumferenceAllows) {
  expect_bad_input("check " + apparatus + " --set 'geometry.ring.grooves.width=56 mm'", "geometry.ring.grooves.width");
}

TEST(Cli, GrooveDepthLargerThanTheRingRadius) {
  expect_bad_input("check " + apparatus + " --set 'geometry.ring.grooves.depth=160 mm'", "geometry.ring.grooves.depth");
}

TEST(Cli, FlightClearanceLargerThanTheChannel) {
  expect_bad_input("check " + screw + " --set 'geometry.screw.clearance=2 mm'", "geometry.screw.clearance");
}

TEST(Cli, UnknownKeyWithSuggestion) {
  expect_bad_input("check " + apparatus + " --set geometry.ring.grooves.cout=3", "did you mean 'count'");
  expect_bad_input("check " + apparatus + " --set geometry.rng.rpm=3", "geometry.rng");
}

TEST(Cli, BadUnit) {
  expect_bad_input("check " + apparatus + " --set 'geometry.ring.width=40 mmm'", "geometry.ring.width");
  expect_bad_input("check " + apparatus + " --set 'geometry.ring.temperature=200 kg'", "geometry.ring.temperature");
}

TEST(Cli, GeometryRefusesBadInputBeforeWritingAnything) {
  const auto out = std::filesystem::temp_directory_path() / "meltsim_cli_no_output";
  std::filesystem::remove_all(out);
  expect_bad_input("geometry " + apparatus + " --out " + out.string() + " --set 'geometry.ring.grooves.depth=160 mm'",
                   "geometry.ring.grooves.depth");
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(Cli, FilesAndOptions) {
  expect_bad_input("check /nonexistent/scene.json", "/nonexistent/scene.json");
  expect_bad_input("geometry " + apparatus + " --out /proc/meltsim-cannot-write", "--out");
  expect_bad_input("frobnicate", "frobnicate");
  expect_bad_input("materials no-such-material", "no-such-material");
  expect_bad_input("check " + apparatus + " --set novalue", "KEY.PATH=VALUE");
}

TEST(Cli, HelpForEveryCommand) {
  for (const char* cmd : {"", "geometry ", "check ", "materials "}) {
    const auto r = run(std::string(cmd) + "--help");
    EXPECT_EQ(r.exit_code, 0) << cmd;
    EXPECT_NE(r.output.find("Usage"), std::string::npos) << cmd << r.output;
  }
}

TEST(Cli, CheckAndMaterialsSucceed) {
  auto r = run("check " + apparatus);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("OK"), std::string::npos);
  r = run("materials");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("pp-moplen-rp210g"), std::string::npos);
  r = run("materials pp-moplen-rp210g");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("Lanyi"), std::string::npos);  // values come with their sources
}
