// `meltsim run`: outputs of a short run, bad input (exit 2, one line naming the key), and a
// numerical blow-up that stops with a diagnostic and status failed.
#include "../support/run_command.hpp"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

using meltsim::test::run;
namespace fs = std::filesystem;

namespace {
fs::path scene_file(const std::string& name, const std::string& text) {
  const fs::path dir = fs::temp_directory_path() / "meltsim_run_test";
  fs::create_directories(dir);
  std::ofstream(dir / name) << text;
  return dir / name;
}

const char* kBox = R"({
  "geometry": {"kind": "box", "size": ["30 mm", "30 mm", "60 mm"], "walls": {"open": ["zmax"]}},
  "particles": {"fill": {"count": 200}, "diameter": "3.5 mm", "temperature": "20 degC"},
  "physics": {"contact": {"youngs_modulus": "1e7 Pa"}, "fluid": {"enabled": false}},
  "numerics": {"settle_time": "0.05 s", "end_time": "0.05 s"},
  "output": {"interval": "0.01 s"}
})";

std::string slurp(const fs::path& f) {
  std::ifstream in(f);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void expect_bad_input(const std::string& args, const std::string& key) {
  const auto r = run(args);
  EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
  EXPECT_EQ(r.lines(), 1) << r.output;
  EXPECT_NE(r.output.find(key), std::string::npos) << "expected '" << key << "' in: " << r.output;
}
}  // namespace

TEST(RunCommand, ShortBoxRunWritesTheContractFiles) {
  const auto scene = scene_file("box.json", kBox);
  const fs::path out = fs::temp_directory_path() / "meltsim_run_box";
  fs::remove_all(out);
  const auto r = run("run " + scene.string() + " --out " + out.string() + " --threads 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"scene.resolved.json", "summary.json", "timeseries.csv", "particles_final.csv", "vtk/particles.pvd"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(summary["status"], "ok");
  EXPECT_EQ(summary["particles_initial"], 200);
  EXPECT_EQ(summary["particles_lost"], 0);
  EXPECT_EQ(summary["threads"], 2);
  EXPECT_NEAR(summary["simulated_time_s"].get<double>(), 0.05, summary["dt_s"].get<double>());
  EXPECT_GT(summary["particle_steps_per_s"].get<double>(), 0);
  const std::string csv = slurp(out / "timeseries.csv");
  EXPECT_EQ(csv.rfind("time_s,particles,solid_mass_kg,molten_mass_percent,melting_rate_g_per_min,zeta_eq28_percent,"
                      "mean_temperature_K,max_temperature_K,kinetic_energy_J,stamp_force_N,stamp_position_m,heat_walls_J,"
                      "heat_friction_J,heat_convection_J,latent_heat_J,melt_volume_m3,melt_out_kg",
                      0),
            0u);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 6);  // header, t = 0 and every 0.01 s
  const std::string final_csv = slurp(out / "particles_final.csv");
  EXPECT_EQ(std::count(final_csv.begin(), final_csv.end(), '\n'), 1 + 200);
  EXPECT_TRUE(fs::exists(out / "vtk/particles_00005.vtp"));
}

TEST(RunCommand, TimeStepAboveTheLimit) {
  const auto scene = scene_file("box.json", kBox);
  expect_bad_input("run " + scene.string() + " --out /tmp/meltsim_x --set 'numerics.dt=1e-3 s'", "numerics.dt");
}

TEST(RunCommand, ParticlesThatCannotBePlaced) {
  const auto scene = scene_file("box.json", kBox);
  expect_bad_input("run " + scene.string() + " --out /tmp/meltsim_x --set particles.fill.count=5000", "particles.fill");
}

TEST(RunCommand, ListedParticleOutsideTheWalls) {
  const auto scene = scene_file("list.json", R"({
    "geometry": {"kind": "box", "size": ["30 mm", "30 mm", "60 mm"]},
    "particles": {"list": [{"position": ["10 mm", "10 mm", "10 mm"]}, {"position": ["10 mm", "10 mm", "-5 mm"]}],
                  "diameter": "3.5 mm"},
    "physics": {"fluid": {"enabled": false}}
  })");
  expect_bad_input("run " + scene.string() + " --out /tmp/meltsim_x", "particles.list[1].position");
}

TEST(RunCommand, PartFileThatIsNotClosed) {
  const fs::path dir = fs::temp_directory_path() / "meltsim_run_test";
  fs::create_directories(dir);
  std::ofstream(dir / "open.stl") << "solid o\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
                                     "endloop\nendfacet\nendsolid o\n";
  const auto scene = scene_file("stl.json", R"({
    "geometry": {"kind": "stl", "parts": [{"file": "open.stl"}], "domain": {"box": [[-1, -1, -1], [1, 1, 1]]}},
    "physics": {"fluid": {"enabled": false}}
  })");
  expect_bad_input("run " + scene.string() + " --out /tmp/meltsim_x", "geometry.parts[0].file");
}

TEST(RunCommand, BlowUpStopsWithADiagnosticAndStatusFailed) {
  // Forcing a time step far beyond the stability limit: the run must stop, not write NaNs.
  const auto scene = scene_file("box.json", kBox);
  const fs::path out = fs::temp_directory_path() / "meltsim_run_blowup";
  fs::remove_all(out);
  const auto r = run("run " + scene.string() + " --out " + out.string() +
                     " --set 'numerics.dt=3e-4 s' --set numerics.force_dt=true --set numerics.settle_time=0 --quiet");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("numerical blow-up: particle"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("time step"), std::string::npos) << r.output;
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(summary["status"], "failed");
  EXPECT_NE(summary["reason"].get<std::string>().find("blow-up"), std::string::npos);
  EXPECT_EQ(slurp(out / "timeseries.csv").find("nan"), std::string::npos);
}

// Heat and melting input (issue 4): one line naming the key, exit 2.
TEST(RunCommand, BadHeatAndMeltingInput) {
  std::string text = kBox;
  text.insert(1, R"("material": {"base": "pp-moplen-rp210g"},)");
  const auto scene = scene_file("box-material.json", text).string();
  const std::string run_box = "run " + scene + " --out /tmp/meltsim_x ";
  expect_bad_input(run_box + "--set 'material.melting_temperature=10 degC'", "material.melting_temperature");
  expect_bad_input(run_box + "--set material.thermal_conductivity=0", "material.thermal_conductivity");
  expect_bad_input(run_box + "--set 'material.thermal_conductivity=-0.2 W/(m K)'", "material.thermal_conductivity");
  expect_bad_input(run_box + "--set material.heat_capacity=0", "material.heat_capacity");
  expect_bad_input(run_box + "--set 'material.heat_capacity=-2000 J/(kg K)'", "material.heat_capacity");
  expect_bad_input(run_box + "--set material.latent_heat=0", "material.latent_heat");
  expect_bad_input(run_box + "--set 'material.latent_heat=-80 kJ/kg'", "material.latent_heat");
  expect_bad_input(run_box + "--set physics.melting.shells=0", "physics.melting.shells");
  expect_bad_input(run_box + "--set physics.melting.shells=201", "physics.melting.shells");
  expect_bad_input(run_box + "--set physics.melting.r_min=0", "physics.melting.r_min");
  expect_bad_input(run_box + "--set physics.melting.r_min=1", "physics.melting.r_min");
  expect_bad_input(run_box + "--set physics.melting.r_min=1.5", "physics.melting.r_min");
  expect_bad_input(run_box + "--set physics.heat.convection.model=newton", "physics.heat.convection.model");
}

// A whole melting run through the program: one granule in hot gas (fixed h) on a floor melts
// away completely; every joule is accounted for (energy_balance_relative_error, summary.json).
TEST(RunCommand, MeltingRunClosesTheEnergyBooks) {
  const auto scene = scene_file("melt.json", R"({
    "geometry": {"kind": "box", "size": ["10 mm", "10 mm", "10 mm"], "walls": {"temperature": "150 degC"}},
    "particles": {"list": [{"position": ["5 mm", "5 mm", "1.7 mm"]}], "diameter": "3.5 mm", "temperature": "130 degC"},
    "physics": {"contact": {"youngs_modulus": "1e7 Pa"},
                "heat": {"convection": {"model": "fixed", "h": 400, "fluid_temperature": "250 degC"}},
                "melting": {"shells": 10, "r_min": 0.3}, "fluid": {"enabled": false}},
    "numerics": {"end_time": "10 s", "thermal_interval": 10},
    "output": {"interval": "0.5 s", "vtk": false}
  })");
  const fs::path out = fs::temp_directory_path() / "meltsim_melt_run";
  const auto r = run("run " + scene.string() + " --out " + out.string() + " --quiet --threads 1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  std::printf("melting run: molten %.6f %%, energy balance error %.3e, particles left %d\n",
              summary["molten_mass_percent"].get<double>(), summary["energy_balance_relative_error"].get<double>(),
              summary["particles_final"].get<int>());
  EXPECT_EQ(summary["particles_final"], 0);
  EXPECT_NEAR(summary["molten_mass_percent"].get<double>(), 100.0, 1e-9);
  EXPECT_LT(summary["energy_balance_relative_error"].get<double>(), 1e-9);
  const std::string csv = slurp(out / "timeseries.csv");
  EXPECT_EQ(csv.find("nan"), std::string::npos);
}
