// `meltsim run`: outputs of a short run, bad input (exit 2, one line naming the key), and a
// numerical blow-up that stops with a diagnostic and status failed.
#include "../support/run_command.hpp"
#include "../support/files.hpp"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

using meltsim::test::run;
namespace fs = std::filesystem;

namespace {
fs::path scene_file(const std::string& name, const std::string& text) { return meltsim::test::write_file("meltsim_run_test", name, text); }

const char* kBox = R"({
  "geometry": {"kind": "box", "size": ["30 mm", "30 mm", "60 mm"], "walls": {"open": ["zmax"]}},
  "particles": {"fill": {"count": 200}, "diameter": "3.5 mm", "temperature": "20 degC"},
  "physics": {"contact": {"youngs_modulus": "1e7 Pa"}, "fluid": {"enabled": false}},
  "numerics": {"settle_time": "0.05 s", "end_time": "0.05 s"},
  "output": {"interval": "0.01 s"}
})";

using meltsim::test::slurp;

// One granule on a floor at 150 degC in gas at 250 degC, 10 s: it melts away completely. `numerics`
// is added to the numerics section, `output` is the output section's inside.
std::string melting_granule(const std::string& numerics, const std::string& output) {
  return R"({
    "geometry": {"kind": "box", "size": ["10 mm", "10 mm", "10 mm"], "walls": {"temperature": "150 degC"}},
    "particles": {"list": [{"position": ["5 mm", "5 mm", "1.7 mm"]}], "diameter": "3.5 mm", "temperature": "130 degC"},
    "physics": {"contact": {"youngs_modulus": "1e7 Pa"},
                "heat": {"convection": {"model": "fixed", "h": 400, "fluid_temperature": "250 degC"}},
                "melting": {"shells": 10, "r_min": 0.3}, "fluid": {"enabled": false}},
    "numerics": {"end_time": "10 s", "thermal_interval": 10)" +
         numerics + R"(},
    "output": {)" + output + R"(}
  })";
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
  for (const char* f : {"scene.resolved.json", "summary.json", "timeseries.csv", "particles_final.csv", "vtk/particles.pvd",
                        "run.h5", "run.xmf"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(summary["status"], "ok");
  EXPECT_EQ(summary["particles_initial"], 200);
  EXPECT_EQ(summary["particles_lost"], 0);
  EXPECT_EQ(summary["threads"], 2);
  EXPECT_GT(summary["peak_memory_mb"].get<double>(), 1.0);  // the process' resident peak: a binary this size
  EXPECT_LT(summary["peak_memory_mb"].get<double>(), 2000.0);
  EXPECT_NEAR(summary["simulated_time_s"].get<double>(), 0.05, summary["dt_s"].get<double>());
  EXPECT_GT(summary["particle_steps_per_s"].get<double>(), 0);
  // Where the wall time went: the parts measured add up to no more than the whole, the DEM's phases
  // (thread 0, inside its chunks) to no more than the DEM's time and most of it.
  const auto& b = summary["wall_time_breakdown"];
  const double wall = summary["wall_time_s"].get<double>(), dem = b["dem_s"].get<double>();
  double parts = 0, phases = 0;
  for (const char* k : {"dem_s", "heat_shells_melting_s", "fluid_s", "output_s"}) {
    EXPECT_GE(b[k].get<double>(), 0) << k;
    parts += b[k].get<double>();
  }
  ASSERT_GE(b["dem_threads_s"].size(), 1u) << b.dump();  // 200 particles: below the parallel minimum, one thread
  for (const auto& [name, v] : b["dem_threads_s"][0].items()) {
    EXPECT_GE(v.get<double>(), 0) << name;
    phases += v.get<double>();
  }
  EXPECT_LE(parts, wall * (1 + 1e-6));
  EXPECT_GT(dem, 0.2 * wall) << b.dump();
  EXPECT_LE(phases, dem * 1.01) << b.dump();
  EXPECT_GT(phases, 0.5 * dem) << b.dump();
  for (const auto& t : b["dem_threads_s"]) {
    EXPECT_GT(t["pair_forces"].get<double>(), 0);
    EXPECT_GT(t["wall_contacts"].get<double>(), 0);
  }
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
  const fs::path dir = meltsim::test::test_folder("meltsim_run_test");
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

// A granule thrown along a slot narrower than itself, touching both sides: at 60 m/s (past the
// 50 m/s at which a particle in the domain is named, as a granule squeezed out between a groove and
// a wall's edge is) the run goes on and the warning names it and what it touches; beyond what
// contacts can throw a granule (sqrt(Y* / rho), 115 m/s at E = 1e7 Pa against steel) it is a
// blow-up, with the same diagnostic.
TEST(RunCommand, AFastParticleIsReportedWithWhatItTouches) {
  const auto slot = [](const char* speed) {
    return std::string(R"({
    "geometry": {"kind": "box", "size": ["400 mm", "3.45 mm", "30 mm"]},
    "particles": {"list": [{"position": ["20 mm", "1.725 mm", "5 mm"], "velocity": [")") +
           speed + R"(", 0, 0]}],
                  "diameter": "3.5 mm", "temperature": "20 degC"},
    "physics": {"gravity": [0, 0, 0], "contact": {"youngs_modulus": "1e7 Pa"}, "fluid": {"enabled": false}},
    "numerics": {"settle_time": 0, "end_time": "0.004 s"},
    "output": {"interval": "0.001 s"}
  })";
  };
  const fs::path out = fs::temp_directory_path() / "meltsim_run_fast_particle";
  fs::remove_all(out);
  auto r = run("run " + scene_file("slot.json", slot("60 m/s")).string() + " --out " + out.string() + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("particle 0 moved at 5"), std::string::npos) << r.output;  // slowed by the slot's friction
  EXPECT_NE(r.output.find("(radius 1.75 mm, touching ymin and ymax; fastest_squeezed_m_per_s)"), std::string::npos)
      << r.output;
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(summary["status"], "ok");
  EXPECT_GT(summary["fastest_squeezed_m_per_s"].get<double>(), 50.0);
  EXPECT_LE(summary["fastest_squeezed_m_per_s"].get<double>(), 60.0);
  fs::remove_all(out);
  r = run("run " + scene_file("slot_blown.json", slot("200 m/s")).string() + " --out " + out.string() + " --quiet");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("numerical blow-up: particle 0 at t = 0.001"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("(radius 1.75 mm, touching ymin and ymax), faster than contacts can throw a granule"),
            std::string::npos)
      << r.output;
}

// A granule pressed into mesh parts deeper than its radius, in a run without fluid: a plate driven
// down into a block squeezes it between them until its centre is past both surfaces by more than
// its radius, where no triangle reaches it and no contact pushes it back out. The check at each
// output (the parts' inside tests, kept for it when there is no fluid) stops the run.
TEST(RunCommand, AGranulePressedIntoAPartStopsTheRunWithoutFluid) {
  const fs::path dir = meltsim::test::test_folder("meltsim_run_test");
  using P = std::array<double, 3>;
  const auto box = [&](const char* name, P lo, P hi) {  // a closed box, outward facets
    std::ofstream stl(dir / name);
    stl << "solid box\n";
    const auto quad = [&](const P& a, const P& b, const P& c, const P& d) {
      for (const auto& t : {std::array<P, 3>{a, b, c}, std::array<P, 3>{a, c, d}}) {
        stl << "facet normal 0 0 0\nouter loop\n";
        for (const P& v : t) stl << "vertex " << v[0] << " " << v[1] << " " << v[2] << "\n";
        stl << "endloop\nendfacet\n";
      }
    };
    const P p000{lo[0], lo[1], lo[2]}, p100{hi[0], lo[1], lo[2]}, p110{hi[0], hi[1], lo[2]}, p010{lo[0], hi[1], lo[2]};
    const P p001{lo[0], lo[1], hi[2]}, p101{hi[0], lo[1], hi[2]}, p111{hi[0], hi[1], hi[2]}, p011{lo[0], hi[1], hi[2]};
    quad(p000, p010, p110, p100), quad(p001, p101, p111, p011);  // bottom, top
    quad(p000, p100, p101, p001), quad(p010, p011, p111, p110);  // y = lo, y = hi
    quad(p000, p001, p011, p010), quad(p100, p110, p111, p101);  // x = lo, x = hi
    stl << "endsolid box\n";
  };
  box("block.stl", {-0.02, -0.02, -0.02}, {0.02, 0.02, 0.02});
  box("plate.stl", {-0.02, -0.02, 0.0236}, {0.02, 0.02, 0.0276});
  // The granule (1.75 mm radius) rests 0.05 mm above the block; the plate, 0.05 mm above it, comes
  // down at 5 m/s and passes 10 mm into the block by 3 ms.
  const auto scene = scene_file("pressed_in.json", R"({
    "geometry": {"kind": "stl", "parts": [{"file": "block.stl"},
                                          {"file": "plate.stl", "motion": {"translate": {"velocity": [0, 0, "-5 m/s"]}}}],
                 "domain": {"box": [[-0.05, -0.05, -0.05], [0.05, 0.05, 0.05]]}},
    "particles": {"list": [{"position": [0, 0, "21.8 mm"]}], "diameter": "3.5 mm", "temperature": "20 degC"},
    "physics": {"gravity": [0, 0, 0], "contact": {"youngs_modulus": "1e7 Pa"}, "fluid": {"enabled": false}},
    "numerics": {"settle_time": 0, "end_time": "0.003 s"},
    "output": {"interval": "5e-4 s", "vtk": false}
  })");
  const fs::path out = fs::temp_directory_path() / "meltsim_run_pressed_in";
  fs::remove_all(out);
  const auto r = run("run " + scene.string() + " --out " + out.string() + " --quiet");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("numerical blow-up: particle 0 at t = "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("deeper than its radius (1.75 mm), where no contact pushes it back out"), std::string::npos)
      << r.output;
  EXPECT_EQ(nlohmann::json::parse(slurp(out / "summary.json"))["status"], "failed");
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
  const auto scene = scene_file("melt.json", melting_granule("", R"("interval": "0.5 s", "vtk": false)"));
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

// numerics.mass_scaling: the step is 20 % of the fed granule's Rayleigh time, not of one melted to
// r_min (pi r sqrt(rho / G) / (0.1631 nu + 0.8766), computed here from the resolved material), and
// the books still close with the real mass: the granule of the run above melts away completely,
// every joule accounted for, at the same pace (the weight that grows as it shrinks presses it a
// little harder onto the floor: its melt-out time within 3 % of the unscaled run's). The same with
// numerics.density_scaling, which scales every granule's inertia.
TEST(RunCommand, MassScalingLengthensTheStepAndKeepsTheBooks) {
  const auto scene_with = [](bool scaling, double density) {
    return melting_granule(std::string(", \"mass_scaling\": ") + (scaling ? "true" : "false") +
                               ", \"density_scaling\": " + std::to_string(density),
                           R"("interval": "0.02 s", "vtk": false, "hdf5": false, "images": false)");
  };
  struct Outcome {
    double dt, rayleigh, melt_out = -1;
    nlohmann::json summary;
  };
  const auto run_with = [&](bool scaling, double density) {
    const std::string name = std::string(scaling ? "scaled" : "unscaled") + (density != 1 ? "_dense" : "");
    const auto scene = scene_file(name + ".json", scene_with(scaling, density));
    const fs::path out = fs::temp_directory_path() / ("meltsim_mass_" + name);
    const auto r = run("run " + scene.string() + " --out " + out.string() + " --quiet --threads 1");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    Outcome o;
    o.summary = nlohmann::json::parse(slurp(out / "summary.json"));
    const auto resolved = nlohmann::json::parse(slurp(out / "scene.resolved.json"));
    const double rho = resolved["material"]["density"], nu = resolved["material"]["poisson_ratio"];
    const double G = resolved["physics"]["contact"]["youngs_modulus"].get<double>() / (2 * (1 + nu));
    o.rayleigh = std::numbers::pi * 1.75e-3 * std::sqrt(rho / G) / (0.1631 * nu + 0.8766);
    o.dt = o.summary["dt_s"];
    std::istringstream csv(slurp(out / "timeseries.csv"));
    std::string line;
    std::getline(csv, line);
    while (std::getline(csv, line) && o.melt_out < 0) {
      double t = 0;
      int particles = 0;
      std::sscanf(line.c_str(), "%lf,%d", &t, &particles);
      if (particles == 0) o.melt_out = t;
    }
    return o;
  };
  const Outcome scaled = run_with(true, 1), unscaled = run_with(false, 1), dense = run_with(true, 4);
  std::printf("mass scaling: dt %.4g s (%.4g of the fed granule's Rayleigh time), without %.4g s; melted out at %.2f s, "
              "without at %.2f s; energy balance error %.2e\n",
              scaled.dt, scaled.dt / scaled.rayleigh, unscaled.dt, scaled.melt_out, unscaled.melt_out,
              scaled.summary["energy_balance_relative_error"].get<double>());
  EXPECT_NEAR(scaled.dt / (0.2 * scaled.rayleigh), 1.0, 1e-9);
  EXPECT_NEAR(unscaled.dt / (0.2 * 0.3 * unscaled.rayleigh), 1.0, 1e-9);
  // numerics.density_scaling 4: a material 4x as dense has twice the Rayleigh time.
  std::printf("density scaling 4: dt %.4g s, melted out at %.2f s\n", dense.dt, dense.melt_out);
  EXPECT_NEAR(dense.dt / (0.2 * 2 * dense.rayleigh), 1.0, 1e-9);
  EXPECT_NEAR(dense.melt_out / unscaled.melt_out, 1.0, 0.03);
  EXPECT_NEAR(dense.summary["molten_mass_percent"].get<double>(), 100.0, 1e-9);
  EXPECT_EQ(scaled.summary["particles_final"], 0);
  EXPECT_NEAR(scaled.summary["molten_mass_percent"].get<double>(), 100.0, 1e-9);
  EXPECT_LT(scaled.summary["energy_balance_relative_error"].get<double>(), 1e-9);
  // The mechanical book with the scaled masses: no energy created (the residual is what the contact
  // stored elastically and lost as the granule shrank out of its overlap: positive, as unscaled).
  for (const Outcome* o : {&scaled, &unscaled, &dense}) {
    const auto& mech = o->summary["mechanical_energy"];
    const double turnover = std::abs(mech["gravity_work_J"].get<double>()) + mech["dissipated_J"].get<double>() +
                            mech["removed_kinetic_J"].get<double>();
    std::printf("mechanical book%s: residual %.3e J of a turnover of %.3e J\n", o == &unscaled ? "" : " (scaled)",
                mech["residual_J"].get<double>(), turnover);
    EXPECT_GT(mech["residual_J"].get<double>(), -1e-6 * turnover);
  }
  ASSERT_GT(scaled.melt_out, 0);
  ASSERT_GT(unscaled.melt_out, 0);
  EXPECT_NEAR(scaled.melt_out / unscaled.melt_out, 1.0, 0.03);
}

// physics.heat.area_correction: with a softened Young's modulus the conduction through a contact
// is that of the real modulus' contact. A granule at rest on a hot floor (lumped, no convection):
// T rises as dT (1 - exp(-H t / (m c))), H = 4 k kw / (k + kw) sqrt(pi d (2 r - d)) with d the
// overlap the real modulus gives under the granule's weight.
TEST(RunCommand, AreaCorrectionRestoresTheRealContactConductance) {
  const double r = 1.75e-3, rho = 900, g = 9.81, k = 0.2, kw = 50, c = 2000, nu = 0.4, E_wall = 2e11, nu_wall = 0.3;
  const double mass = rho * 4.0 / 3.0 * M_PI * r * r * r;
  auto y_eff = [&](double E) { return 1 / ((1 - nu * nu) / E + (1 - nu_wall * nu_wall) / E_wall); };
  auto rest_overlap = [&](double E) { return std::pow(3 * mass * g / (4 * y_eff(E) * std::sqrt(r)), 2.0 / 3.0); };
  const double E_soft = 1e7, E_real = 1e9;
  char text[2000];
  std::snprintf(text, sizeof text, R"({
    "geometry": {"kind": "box", "size": ["10 mm", "10 mm", "10 mm"],
                 "walls": {"temperature": {"zmin": "200 degC", "xmin": "20 degC", "xmax": "20 degC", "ymin": "20 degC",
                                           "ymax": "20 degC", "zmax": "20 degC"}}},
    "material": {"base": "pp-moplen-rp210g", "youngs_modulus": %.17g},
    "particles": {"list": [{"position": [0.005, 0.005, %.17g]}], "diameter": "3.5 mm", "temperature": "20 degC"},
    "physics": {"contact": {"youngs_modulus": %.17g}, "heat": {"convection": {"model": "none"}},
                "melting": {"enabled": false, "shells": 1}, "fluid": {"enabled": false}},
    "numerics": {"end_time": "2 s"},
    "output": {"interval": "1 s"}
  })", E_real, r - rest_overlap(E_soft), E_soft);
  const auto scene = scene_file("area.json", text);
  const fs::path out = fs::temp_directory_path() / "meltsim_area_run";
  // numerics.density_scaling 100 scales the granule's inertia, not its weight: the same overlap and
  // the same heating (with the weight scaled too the overlap would be 100^(2/3) = 22x as deep).
  for (const auto [corrected, density] : {std::pair{true, 1}, std::pair{false, 1}, std::pair{true, 100}}) {
    const auto res = run("run " + scene.string() + " --out " + out.string() + " --quiet --threads 1 --set physics.heat.area_correction=" +
                         (corrected ? "true" : "false") + " --set numerics.density_scaling=" + std::to_string(density));
    ASSERT_EQ(res.exit_code, 0) << res.output;
    const std::string csv = slurp(out / "timeseries.csv");
    const auto last = csv.substr(csv.rfind('\n', csv.size() - 2) + 1);
    std::vector<double> v;
    std::stringstream ss(last);
    for (std::string cell; std::getline(ss, cell, ',');) v.push_back(std::stod(cell));
    const double t = v[0], T = v[6];  // time_s, mean_temperature_K
    const double d = rest_overlap(corrected ? E_real : E_soft);
    const double H = 4 * k * kw / (k + kw) * std::sqrt(M_PI * d * (2 * r - d));
    const double expected = 293.15 + 180 * (1 - std::exp(-H * t / (mass * c)));
    std::printf("area correction %s, density scaling %3d: T rise %.6f K after %.3f s, expected %.6f K (%.2e)\n",
                corrected ? "on " : "off", density, T - 293.15, t, expected - 293.15, (T - 293.15) / (expected - 293.15) - 1);
    EXPECT_NEAR(T - 293.15, expected - 293.15, 0.01 * (expected - 293.15));
  }
}

// numerics.thermal_interval: thermal updates every k DEM steps stay exactly conservative; their
// error against updates every step is measured here (one granule on a 150 degC floor in 250 degC
// gas, 10 shells: the molten mass after 2 s).
TEST(RunCommand, ThermalIntervalErrorIsMeasured) {
  const auto scene = scene_file("interval.json", R"({
    "geometry": {"kind": "box", "size": ["10 mm", "10 mm", "10 mm"], "walls": {"temperature": "150 degC"}},
    "particles": {"list": [{"position": ["5 mm", "5 mm", "1.7 mm"]}], "diameter": "3.5 mm", "temperature": "130 degC"},
    "physics": {"contact": {"youngs_modulus": "1e7 Pa"},
                "heat": {"convection": {"model": "fixed", "h": 400, "fluid_temperature": "250 degC"}},
                "melting": {"shells": 10, "r_min": 0.3}, "fluid": {"enabled": false}},
    "numerics": {"end_time": "2 s"},
    "output": {"interval": "1 s"}
  })");
  const fs::path out = fs::temp_directory_path() / "meltsim_interval_run";
  double reference = 0;
  for (const int k : {1, 10, 100, 1000}) {
    const auto r = run("run " + scene.string() + " --out " + out.string() + " --quiet --threads 1 --set numerics.thermal_interval=" +
                       std::to_string(k));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
    const double molten = summary["molten_mass_percent"], dt = summary["dt_s"];
    if (k == 1) reference = molten;
    std::printf("thermal_interval %4d (%.3g s): molten %.5f %% after 2 s (%+.2e relative to every step), energy balance %.1e\n",
                k, k * dt, molten, molten / reference - 1, summary["energy_balance_relative_error"].get<double>());
    EXPECT_LT(summary["energy_balance_relative_error"].get<double>(), 1e-9);
    EXPECT_GT(molten, 10.0);
    if (k <= 100) {
      EXPECT_NEAR(molten, reference, 0.01 * reference) << "interval " << k;
    }
  }
}

// Particles that leave the domain: removed, counted and booked (lost_mass_kg in summary.json and the
// timeseries, lost_rate_g_per_min), warned about at 10 % of the mass. Six granules coast out of a
// box's open side without gravity: at 0.05 m/s (a slow drift, like granules a ring carries out
// under a wall) the run completes although all are lost; at 5 m/s, more than half lost stops it.
TEST(RunCommand, ParticlesThatDriftOutAreCountedAndOnlyFastLossesStopTheRun) {
  // Six particles heading out through the open face, the first `fast` of them at v_fast; at
  // staggered depths, so that the slow ones leave one by one (0.25-0.55 s at 0.05 m/s).
  const auto scene_at = [](double v, int fast = 0, double v_fast = 0) {
    std::string list;
    for (int k = 0; k < 6; ++k)
      list += std::string(k ? "," : "") + "{\"position\": [\"" + std::to_string(10 + 3 * k) + " mm\", \"" + std::to_string(5 + 4 * k) +
              " mm\", \"15 mm\"], \"velocity\": [" + std::to_string(k < fast ? v_fast : v) +
              ", 0, 0], \"diameter\": \"3.5 mm\"}";
    return R"({
      "geometry": {"kind": "box", "size": ["30 mm", "30 mm", "30 mm"], "walls": {"open": ["xmax"]}},
      "particles": {"list": [)" + list + R"(], "temperature": "20 degC"},
      "physics": {"gravity": [0, 0, 0], "contact": {"youngs_modulus": "1e7 Pa"}, "fluid": {"enabled": false}},
      "numerics": {"settle_time": "0 s", "end_time": "0.6 s"},
      "output": {"interval": "0.05 s", "vtk": false, "hdf5": false}
    })";
  };
  const fs::path out = fs::temp_directory_path() / "meltsim_run_drift";
  fs::remove_all(out);
  auto r = run("run " + scene_file("drift.json", scene_at(0.05)).string() + " --out " + out.string() + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(summary["status"], "ok");
  EXPECT_EQ(summary["particles_lost"], 6);
  const double m = summary["solid_mass_initial_kg"].get<double>();
  EXPECT_NEAR(summary["lost_mass_kg"].get<double>(), m, 1e-12 * m);
  EXPECT_GT(summary["lost_rate_g_per_min"].get<double>(), 0);
  // shared/SCENE.md: molten_mass_percent = (1 - m / m_total) 100 with m the solid left in the
  // domain, so all of it, and the melting rate is the lost rate; nothing melted at 20 degC.
  EXPECT_NEAR(summary["molten_mass_percent"].get<double>(), 100.0, 1e-9);
  EXPECT_EQ(summary["melted_mass_percent"].get<double>(), 0.0);
  EXPECT_EQ(summary["melted_rate_g_per_min"].get<double>(), 0.0);
  EXPECT_NEAR(summary["melting_rate_g_per_min"].get<double>(), summary["lost_rate_g_per_min"].get<double>(),
              1e-9 * summary["lost_rate_g_per_min"].get<double>());
  EXPECT_NE(r.output.find("has left the domain by t ="), std::string::npos) << r.output;  // the 10 % warning
  EXPECT_NE(r.output.find("6 particles left the domain"), std::string::npos) << r.output;
  // The timeseries' last row books the same mass.
  std::istringstream csv(slurp(out / "timeseries.csv"));
  std::string header, line, last;
  std::getline(csv, header);
  while (std::getline(csv, line))
    if (!line.empty()) last = line;
  std::vector<std::string> names, values;
  for (std::istringstream h(header); std::getline(h, line, ',');) names.push_back(line);
  for (std::istringstream v(last); std::getline(v, line, ',');) values.push_back(line);
  const auto col = std::find(names.begin(), names.end(), "lost_mass_kg") - names.begin();
  ASSERT_LT(std::size_t(col), values.size()) << header;
  EXPECT_NEAR(std::stod(values[std::size_t(col)]), m, 1e-9 * m);
  const auto molten_col = std::find(names.begin(), names.end(), "molten_mass_percent") - names.begin();
  EXPECT_NEAR(std::stod(values[std::size_t(molten_col)]), 100.0, 1e-6);

  fs::remove_all(out);
  r = run("run " + scene_file("shot.json", scene_at(5.0)).string() + " --out " + out.string() + " --quiet");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("6 of 6 particles left the domain faster than 1 m/s (more than half; 6 lost in all)"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("blow-up"), std::string::npos) << r.output;  // 5 m/s is not a blow-up's speed
  EXPECT_EQ(nlohmann::json::parse(slurp(out / "summary.json"))["status"], "failed");

  // One shot out among those drifting out (the apparatus: a granule squeezed out under a wall while
  // the grooves carry the others out) does not make them an opening's losses: the run goes on.
  fs::remove_all(out);
  r = run("run " + scene_file("drift_one_shot.json", scene_at(0.05, 1, 5.0)).string() + " --out " + out.string() +
          " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(nlohmann::json::parse(slurp(out / "summary.json"))["status"], "ok");
  EXPECT_EQ(nlohmann::json::parse(slurp(out / "summary.json"))["particles_lost"], 6);
  // Even at 60 m/s, past the 50 m/s at which a particle is named (a granule pressed under a wall
  // takes its contacts' elastic energy along: 50 m/s in the shipped apparatus): it is named, and
  // the run goes on. Beyond what contacts can throw a granule at (sqrt(Y* / rho): about
  // 115 m/s here, E = 1e7 Pa against steel), a lost one is a blow-up.
  fs::remove_all(out);
  r = run("run " + scene_file("drift_one_squeezed.json", scene_at(0.05, 1, 60.0)).string() + " --out " + out.string() +
          " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(nlohmann::json::parse(slurp(out / "summary.json"))["status"], "ok");
  EXPECT_NE(r.output.find("the fastest, particle 0, at t = "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("at 60 m/s (faster than 50 m/s: a granule pressed under a wall"), std::string::npos)
      << r.output;
  fs::remove_all(out);
  r = run("run " + scene_file("drift_one_blown.json", scene_at(0.05, 1, 400.0)).string() + " --out " + out.string() +
          " --quiet");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("numerical blow-up: particle 0 left the domain"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("at 400 m/s from"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("faster than contacts can throw a granule (115 m/s"), std::string::npos) << r.output;
  // More than half of them fast stops it.
  fs::remove_all(out);
  r = run("run " + scene_file("four_shot.json", scene_at(0.05, 4, 5.0)).string() + " --out " + out.string() +
          " --quiet");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("4 of 6 particles left the domain faster than 1 m/s"), std::string::npos) << r.output;
}
