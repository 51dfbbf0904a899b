// The scene layer: schema validation, units, defaults, overrides, materials.
#include <meltsim/solver/materials.hpp>
#include <meltsim/solver/scene.hpp>
#include <meltsim/solver/scene_geometry.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>

using meltsim::solver::SceneError;
using nlohmann::json;
namespace solver = meltsim::solver;

namespace {
const std::filesystem::path examples = std::filesystem::path(MELTSIM_SOURCE_DIR) / "examples";

json minimal_apparatus() { return json::parse(R"({"geometry": {"kind": "melting_apparatus"}})"); }

// The key of the SceneError that resolving `doc` raises ("" if it resolves).
std::string error_key(json doc, const std::vector<std::string>& overrides = {}) {
  try {
    solver::geometry_spec(solver::resolve_scene(std::move(doc), examples / "scenes", overrides));
  } catch (const SceneError& e) {
    return e.key;
  }
  return "";
}

std::string error_text(json doc, const std::vector<std::string>& overrides = {}) {
  try {
    solver::geometry_spec(solver::resolve_scene(std::move(doc), examples / "scenes", overrides));
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Scene, ShippedExamplesResolve) {
  for (const char* name : {"apparatus.json", "screw.json", "box.json"}) {
    SCOPED_TRACE(name);
    const auto scene = solver::load_scene(examples / "scenes" / name);
    EXPECT_NO_THROW(solver::geometry_spec(scene));
  }
}

TEST(Scene, UnitsBecomeSIAndDefaultsAreFilled) {
  const auto s = solver::load_scene(examples / "scenes" / "apparatus.json").resolved;
  EXPECT_DOUBLE_EQ(s["geometry"]["ring"]["diameter"].get<double>(), 0.3);
  EXPECT_DOUBLE_EQ(s["geometry"]["ring"]["temperature"].get<double>(), 473.15);
  EXPECT_DOUBLE_EQ(s["geometry"]["ring"]["grooves"]["width"].get<double>(), 0.0055);
  EXPECT_NEAR(s["geometry"]["ring"]["grooves"]["helix_angle"].get<double>(), 30 * std::numbers::pi / 180, 1e-15);
  EXPECT_DOUBLE_EQ(s["particles"]["fill"]["mass"].get<double>(), 0.012);
  EXPECT_EQ(s["numerics"]["dt"], "auto");
  EXPECT_DOUBLE_EQ(s["physics"]["heat"]["convection"]["fluid_temperature"].get<double>(), 403.15);
  EXPECT_DOUBLE_EQ(s["geometry"]["stamp"]["force"].get<double>(), 1000);
  // defaults the file does not give
  EXPECT_DOUBLE_EQ(s["geometry"]["prechamber"]["wall_thickness"].get<double>(), 0.005);
  EXPECT_EQ(s["numerics"]["rayleigh_fraction"].get<double>(), 0.2);
  EXPECT_DOUBLE_EQ(s["geometry"]["stamp"]["position"].get<double>(), 0.12);  // = prechamber height
  // the material is expanded to SI values
  EXPECT_DOUBLE_EQ(s["material"]["latent_heat"].get<double>(), 80e3);
  EXPECT_DOUBLE_EQ(s["material"]["melting_temperature"].get<double>(), 418.15);
  EXPECT_EQ(s["material"]["name"], "pp-moplen-rp210g");
}

TEST(Scene, MinimalApparatusGetsThePapersDefaults) {
  const auto s = solver::resolve_scene(minimal_apparatus()).resolved;
  EXPECT_EQ(s["geometry"]["ring"]["grooves"]["count"], 17);
  EXPECT_EQ(s["geometry"]["ring"]["grooves"]["pattern"], "helical");
  EXPECT_DOUBLE_EQ(s["geometry"]["ring"]["rpm"].get<double>(), 3);
  EXPECT_EQ(s["physics"]["melting"]["shells"], 3);
}

TEST(Scene, OverridesParseJsonElseString) {
  const auto s = solver::resolve_scene(minimal_apparatus(), {},
                                       {"physics.melting.shells=10", "geometry.ring.grooves.width=6 mm",
                                        "geometry.ring.grooves.pattern=axial", "physics.gravity=[0, 0, -1]"})
                     .resolved;
  EXPECT_EQ(s["physics"]["melting"]["shells"], 10);
  EXPECT_DOUBLE_EQ(s["geometry"]["ring"]["grooves"]["width"].get<double>(), 0.006);
  EXPECT_EQ(s["geometry"]["ring"]["grooves"]["pattern"], "axial");
  EXPECT_DOUBLE_EQ(s["physics"]["gravity"][2].get<double>(), -1);
}

TEST(Scene, APresetFillsWhatTheSceneLeavesOutAndExplicitKeysWin) {
  auto doc = minimal_apparatus();
  doc["numerics"] = {{"preset", "fast"}, {"thermal_interval", 7}};
  doc["physics"] = {{"heat", false}};  // heat off as a whole: nothing of it for the preset to set
  const auto s = solver::resolve_scene(doc, {}, {"physics.melting.shells=5"}).resolved;
  EXPECT_EQ(s["numerics"]["preset"], "fast");
  EXPECT_EQ(s["numerics"]["thermal_interval"], 7);        // the scene's
  EXPECT_EQ(s["physics"]["melting"]["shells"], 5);        // --set's
  EXPECT_EQ(s["numerics"]["coupling_interval"], 100);     // the preset's (paper's)
  EXPECT_DOUBLE_EQ(s["numerics"]["density_scaling"].get<double>(), 49);  // the preset's
  EXPECT_DOUBLE_EQ(s["numerics"]["rayleigh_fraction"].get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(s["geometry"]["mesh"]["size"].get<double>(), 4e-3);
  EXPECT_EQ(s["geometry"]["mesh"]["wall_contacts"], "exact");
  EXPECT_DOUBLE_EQ(s["physics"]["contact"]["youngs_modulus"].get<double>(), 1e8);
  EXPECT_EQ(s["physics"]["heat"], false);
  // every preset resolves on the shipped apparatus, and paper is what the scene itself uses
  for (const char* name : {"paper", "accurate", "fast"}) {
    SCOPED_TRACE(name);
    EXPECT_NO_THROW(solver::load_scene(examples / "scenes" / "apparatus.json", {std::string("numerics.preset=") + name}));
  }
  const auto shipped = solver::load_scene(examples / "scenes" / "apparatus.json").resolved;
  EXPECT_EQ(shipped["numerics"]["preset"], "paper");
  EXPECT_EQ(shipped["numerics"]["thermal_interval"], 50);
  EXPECT_DOUBLE_EQ(shipped["physics"]["contact"]["youngs_modulus"].get<double>(), 1e8);
  EXPECT_DOUBLE_EQ(shipped["geometry"]["mesh"]["size"].get<double>(), 2e-3);
  EXPECT_DOUBLE_EQ(shipped["numerics"]["density_scaling"].get<double>(), 1);
  EXPECT_EQ(shipped["numerics"]["mass_scaling"], false);
  EXPECT_EQ(shipped["geometry"]["mesh"]["wall_contacts"], "triangles");  // the paper's meshed walls
  // accurate: the material's own modulus
  const auto accurate = solver::load_scene(examples / "scenes" / "apparatus.json", {"numerics.preset=accurate"}).resolved;
  EXPECT_FALSE(accurate["physics"]["contact"].contains("youngs_modulus"));
  EXPECT_EQ(accurate["geometry"]["mesh"]["wall_contacts"], "exact");
  EXPECT_EQ(error_key(minimal_apparatus(), {"numerics.preset=quick"}), "numerics.preset");
}

// A checkpoint's scene is the run's if the run's resolved scene has every value of it: keys added
// to the schema since (resolved to their defaults) are no change, an edited value or array is.
TEST(Scene, ACheckpointsSceneHoldsWhenOnlyNewKeysWereAdded) {
  const auto now = solver::load_scene(examples / "scenes" / "apparatus.json").resolved;
  auto then = now;
  EXPECT_TRUE(solver::scene_holds(now, then));
  then["geometry"]["mesh"].erase("wall_contacts");  // a checkpoint from before the key
  then["numerics"].erase("density_scaling");
  EXPECT_TRUE(solver::scene_holds(now, then));
  auto edited = then;
  edited["geometry"]["ring"]["rpm"] = 2;
  EXPECT_FALSE(solver::scene_holds(now, edited));
  edited = then;
  edited["physics"]["gravity"] = {0, 0, -9.8};
  EXPECT_FALSE(solver::scene_holds(now, edited));
  edited = then;
  edited["geometry"]["mesh"]["made_up"] = 1;  // a key the run's scene does not have
  EXPECT_FALSE(solver::scene_holds(now, edited));
  EXPECT_FALSE(solver::scene_holds(now, nlohmann::json()));  // unreadable text
}

TEST(Scene, UnknownKeyNamesPathAndSuggests) {
  auto doc = minimal_apparatus();
  doc["geometry"]["ring"]["grooves"] = {{"cout", 8}};
  EXPECT_EQ(error_key(doc), "geometry.ring.grooves.cout");
  EXPECT_NE(error_text(doc).find("did you mean 'count'"), std::string::npos) << error_text(doc);
  EXPECT_EQ(error_key(minimal_apparatus(), {"physics.melting.shell=3"}), "physics.melting.shell");
}

// Found by fuzz_scene: a key or a --set argument with a newline in it split the error over lines.
TEST(Scene, ErrorsStayOneLineWhateverTheInputHolds) {
  auto doc = minimal_apparatus();
  doc["geometry"]["ring"]["gr\nooves"] = 1;
  EXPECT_EQ(error_key(doc), "geometry.ring.gr\\nooves");
  EXPECT_EQ(error_text(minimal_apparatus(), {"oops\nno-equals"}), "--set oops\\nno-equals: expected KEY.PATH=VALUE");
  EXPECT_EQ(solver::one_line("a\r\x01\tb\\n"), "a\\r\\x01\tb\\n");  // idempotent: a backslash stays
}

TEST(Scene, BadUnitAndWrongQuantity) {
  EXPECT_EQ(error_key(minimal_apparatus(), {"geometry.ring.diameter=300 mmm"}), "geometry.ring.diameter");
  EXPECT_NE(error_text(minimal_apparatus(), {"geometry.ring.diameter=300 mmm"}).find("unknown unit"), std::string::npos);
  EXPECT_NE(error_text(minimal_apparatus(), {"geometry.ring.diameter=3 kg"}).find("not a length"), std::string::npos);
}

TEST(Scene, NegativeAndZeroSizesNameTheKey) {
  EXPECT_EQ(error_key(minimal_apparatus(), {"geometry.ring.diameter=-300 mm"}), "geometry.ring.diameter");
  EXPECT_EQ(error_key(minimal_apparatus(), {"geometry.prechamber.width=0"}), "geometry.prechamber.width");
  EXPECT_EQ(error_key(minimal_apparatus(), {"geometry.ring.grooves.depth=0 mm"}), "geometry.ring.grooves.depth");
  EXPECT_EQ(error_text(minimal_apparatus(), {"particles.diameter=-3 mm"}),
            "particles.diameter: expected a length > 0, got \"-3 mm\"");
}

TEST(Scene, GeometryRulesAcrossKeys) {
  EXPECT_EQ(error_key(minimal_apparatus(), {"geometry.ring.grooves.width=60 mm"}), "geometry.ring.grooves.width");
  EXPECT_EQ(error_key(minimal_apparatus(), {"geometry.ring.grooves.depth=200 mm"}), "geometry.ring.grooves.depth");
  EXPECT_EQ(error_key(minimal_apparatus(), {"geometry.prechamber.depth=50 mm"}), "geometry.prechamber.depth");
  auto screw = json::parse(R"({"geometry": {"kind": "screw_extruder"}})");
  EXPECT_EQ(error_key(screw, {"geometry.screw.clearance=2 mm"}), "geometry.screw.clearance");
}

TEST(Scene, EnumsAndKindsSuggest) {
  EXPECT_NE(error_text(minimal_apparatus(), {"geometry.ring.grooves.pattern=helicl"}).find("did you mean 'helical'"),
            std::string::npos);
  EXPECT_EQ(error_key(json::parse(R"({"geometry": {"kind": "melting_aparatus"}})")), "geometry.kind");
  EXPECT_NE(error_text(json::parse(R"({"geometry": {"kind": "melting_aparatus"}})")).find("melting_apparatus"),
            std::string::npos);
  EXPECT_EQ(error_key(json::parse(R"({"name": "x"})")), "geometry");
}

TEST(Scene, TypesAndRanges) {
  EXPECT_EQ(error_key(minimal_apparatus(), {"physics.melting.shells=0"}), "physics.melting.shells");
  EXPECT_EQ(error_key(minimal_apparatus(), {"physics.melting.shells=201"}), "physics.melting.shells");
  EXPECT_EQ(error_key(minimal_apparatus(), {"physics.melting.shells=2.5"}), "physics.melting.shells");
  EXPECT_EQ(error_key(minimal_apparatus(), {"physics.melting.r_min=1"}), "physics.melting.r_min");
  EXPECT_EQ(error_key(minimal_apparatus(), {"output.vtk=\"yes\""}), "output.vtk");
  EXPECT_EQ(error_key(minimal_apparatus(), {"physics.gravity=[0, 0]"}), "physics.gravity");
  EXPECT_EQ(error_key(minimal_apparatus(), {"numerics.dt=soon"}), "numerics.dt");
  EXPECT_EQ(error_key(minimal_apparatus(), {"numerics.dt=auto"}), "");
  // A bare angle is radians (SI): 30 would be far beyond the allowed range.
  EXPECT_NE(error_text(minimal_apparatus(), {"geometry.ring.grooves.helix_angle=30"}).find("80 deg"), std::string::npos);
  // Whole numbers are whole numbers in the resolved scene, and stay where a C++ integer holds them.
  const auto s = solver::resolve_scene(minimal_apparatus(), {}, {"particles.seed=1e3", "numerics.thermal_interval=2147483647"});
  EXPECT_TRUE(s.resolved["particles"]["seed"].is_number_integer());
  EXPECT_EQ(s.resolved["particles"]["seed"].get<int>(), 1000);
  EXPECT_EQ(error_key(minimal_apparatus(), {"particles.seed=1e300"}), "particles.seed");
  EXPECT_EQ(error_key(minimal_apparatus(), {"numerics.thermal_interval=2147483648"}), "numerics.thermal_interval");
  EXPECT_EQ(error_key(minimal_apparatus(), {"numerics.threads=100000"}), "numerics.threads");
  // A --set string that is not UTF-8 (found by fuzz_scene: the error message's JSON dump threw).
  EXPECT_EQ(error_key(minimal_apparatus(), {"name=box\x89-bed"}), "name");
  EXPECT_EQ(error_key(minimal_apparatus(), {"geometry.ring.grooves.pattern=x\x89"}), "geometry.ring.grooves.pattern");
}

TEST(Scene, MaterialsByNameBaseAndErrors) {
  EXPECT_EQ(solver::shipped_material_names(), std::vector<std::string>{"pp-moplen-rp210g"});
  auto doc = minimal_apparatus();
  doc["material"] = {{"base", "pp-moplen-rp210g"}, {"latent_heat", "60 J/g"}};
  const auto s = solver::resolve_scene(doc).resolved;
  EXPECT_DOUBLE_EQ(s["material"]["latent_heat"].get<double>(), 60e3);
  EXPECT_DOUBLE_EQ(s["material"]["density"].get<double>(), 900);
  EXPECT_NE(error_text(minimal_apparatus(), {"material=pp-moplen"}).find("did you mean 'pp-moplen-rp210g'"),
            std::string::npos);
  doc["material"]["latent_heat"] = "-1 kJ/kg";
  EXPECT_EQ(error_key(doc), "material.latent_heat");
  doc = minimal_apparatus();
  doc["material"] = {{"density", 900}};
  EXPECT_EQ(error_key(doc).rfind("material.", 0), 0u);  // incomplete without a base
}

TEST(Scene, ParticlesFillNeedsMassOrCount) {
  EXPECT_EQ(error_key(minimal_apparatus(), {"particles.fill={}"}), "particles.fill");
  EXPECT_EQ(error_key(minimal_apparatus(), {"particles.fill={\"mass\": \"12 g\", \"count\": 5}"}), "particles.fill");
}

TEST(Scene, SyntaxErrorsGiveLineAndColumn) {
  const auto dir = std::filesystem::temp_directory_path() / "meltsim_scene_test";
  std::filesystem::create_directories(dir);
  const auto file = dir / "broken.json";
  {
    std::ofstream f(file);
    f << "{\n  \"geometry\": {\n    \"kind\": \"box\",\n    \"size\": [1, 2 3]\n  }\n}\n";
  }
  try {
    solver::load_scene(file);
    FAIL() << "expected a SceneError";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.json:4:"), std::string::npos) << e.what();
  }
}
