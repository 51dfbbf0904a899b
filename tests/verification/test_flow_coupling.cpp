// The melt/air flow coupled into the run (physics.fluid.mode = flow): a whole melting run keeps the
// melt books, alpha bounds and energy balance; static and flow melt alike where the air stays at
// rest; a granule sinking in melt gives the fluid the momentum the drag takes from it (Newton's
// third law at the terminal velocity, where the granule's drag impulse is its weight less buoyancy
// times t); and the pressure drop through a settled DEM bed against Ergun's equation (void fraction
// + drag + flow solve together).
#include "../support/run_command.hpp"
#include "../support/files.hpp"

#include <meltsim/solver/fluid/flow_coupling.hpp>
#include <meltsim/solver/fluid/void_fraction.hpp>

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

using namespace meltsim::solver;
using meltsim::geometry::Vec3;
namespace fs = std::filesystem;

namespace {
using meltsim::test::slurp;
fs::path scene_file(const std::string& name, const std::string& text) { return meltsim::test::write_file("meltsim_flow_coupling_test", name, text); }
nlohmann::json run_scene(const fs::path& scene, const std::string& out, const std::string& extra = "") {
  const fs::path dir = fs::temp_directory_path() / out;
  fs::remove_all(dir);
  const auto r = meltsim::test::run("run " + scene.string() + " --out " + dir.string() + " --quiet --threads 1 " + extra);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return nlohmann::json::parse(slurp(dir / "summary.json"));
}
// The rows of a CSV file as numbers (header skipped).
std::vector<std::vector<double>> read_csv(const fs::path& f) {
  std::stringstream in(slurp(f));
  std::string line;
  std::getline(in, line);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) v.push_back(std::stod(x));
    rows.push_back(v);
  }
  return rows;
}
}  // namespace

// (a) 60 granules just below the melting temperature in a closed 20 mm box with hot walls melt
// (small latent heat); the melt flows (gravity, surface tension, drag), drains at an outlet in a
// bottom corner. The books: melt in the field = melted - out (1e-10), alpha in [0, 1] (1e-8), the
// particles' and the fluid's energy balances, the flow's continuity.
TEST(FlowCouplingRun, AWholeMeltingRunKeepsTheBooks) {
  const fs::path scene = fs::path(MELTSIM_SOURCE_DIR) / "examples/scenes/melting-box.json";
  const auto s = run_scene(scene, "meltsim_flow_run",
                           "--set physics.fluid.mode=flow --set numerics.end_time=1.5 --set numerics.coupling_interval=40 "
                           "--set output.interval=0.25 --set output.vtk=false");
  ASSERT_EQ(s["status"], "ok") << s["reason"];
  const auto& f = s["fluid"];
  const auto& flow = f["flow"];
  const double melted = f["melted_in_kg"], in_grid = f["melt_mass_kg"], out = f["melt_out_kg"];
  std::printf("flow run: melted %.6g g, in the grid %.6g g, out %.6g g, melt books %.2e, alpha max %.12f\n", melted * 1e3,
              in_grid * 1e3, out * 1e3, f["melt_balance_relative_error"].get<double>(), f["alpha_melt_max"].get<double>());
  std::printf("flow: %zu steps, %zu linear iterations, max continuity error %.2e; energy: particles %.2e, fluid %.2e\n",
              flow["steps"].get<std::size_t>(), flow["linear_iterations"].get<std::size_t>(),
              flow["max_continuity_error"].get<double>(), s["energy_balance_relative_error"].get<double>(),
              f["energy"]["balance_relative_error"].get<double>());
  // Newton's third law is not asserted here: in a melting run the lagged exchange does not close (docs/fluid.md)
  std::printf("drag impulse: particles %.3g N s, fluid %.3g N s, walls %.3g N s (z); relative mismatch %.2f\n",
              flow["drag_impulse_particles_Ns"][2].get<double>(), flow["drag_impulse_fluid_Ns"][2].get<double>(),
              flow["drag_impulse_walls_Ns"][2].get<double>(), flow["drag_impulse_relative_mismatch"].get<double>());
  EXPECT_EQ(f["mode"], "flow");
  EXPECT_TRUE(s["not_run"].empty());
  const double molten = s["melted_mass_percent"].get<double>() / 100 * s["solid_mass_initial_kg"].get<double>();
  EXPECT_GT(molten, 0.3 * s["solid_mass_initial_kg"].get<double>());
  EXPECT_NEAR(melted / molten, 1.0, 1e-9);  // what the particles melted reached the field
  EXPECT_LT(std::abs(melted - in_grid - out) / melted, 1e-10);
  EXPECT_LT(f["melt_balance_relative_error"].get<double>(), 1e-10);
  EXPECT_GT(out, 0.0);  // the melt reached the outlet and left
  EXPECT_LE(f["alpha_melt_max"].get<double>(), 1 + 1e-8);
  EXPECT_LT(flow["max_continuity_error"].get<double>(), 1e-9);
  EXPECT_GT(flow["steps"].get<std::size_t>(), 0u);
  EXPECT_LT(s["energy_balance_relative_error"].get<double>(), 1e-9);
  EXPECT_LT(f["energy"]["balance_relative_error"].get<double>(), 1e-9);
  // the gas lies between the coldest (the granules at Tm) and the hottest (250 degC at the start) temperature
  EXPECT_GT(f["temperature_mean_K"].get<double>(), 418.0);
  EXPECT_LT(f["temperature_mean_K"].get<double>(), 523.15);
  // every row of the time series: melt volume x density + out = melted so far, alpha bounded
  const auto rows = read_csv(fs::temp_directory_path() / "meltsim_flow_run" / "timeseries.csv");
  ASSERT_GE(rows.size(), 6u);
  const double m0 = s["solid_mass_initial_kg"];
  for (const auto& r : rows) {
    const double melted_so_far = r[25] / 100 * m0;  // melted_mass_percent
    EXPECT_NEAR(r[15] * 753 + r[16], melted_so_far, 1e-9 * m0) << "t = " << r[0];
  }
}

// (b) The same bed on a hot floor in both modes: granules just below Tm rest on a 250 degC floor
// and melt slowly (about 4 % in 2 s, a small latent heat), so the melt stays in the bottom cells
// and the air is (nearly) at rest. The melting rate (the slope over the last half) must agree within 3 %; what
// flow adds (a drag towards a fluid velocity of ~0, the gas heat moving with the flow) changes
// it only through the little melt that moves.
TEST(FlowCouplingRun, StaticAndFlowMeltAlikeWhereTheAirStaysAtRest) {
  const auto scene = scene_file("floor.json", R"({
    "geometry": {"kind": "box", "size": ["24 mm", "24 mm", "12 mm"],
                 "walls": {"temperature": {"zmin": "250 degC", "xmin": "140 degC", "xmax": "140 degC",
                                           "ymin": "140 degC", "ymax": "140 degC", "zmax": "140 degC"}}},
    "particles": {"fill": {"count": 30}, "diameter": "3.5 mm", "temperature": "144 degC", "seed": 4},
    "material": {"base": "pp-moplen-rp210g", "latent_heat": "1 kJ/kg"},
    "physics": {"contact": {"youngs_modulus": "1e7 Pa"},
                "heat": {"convection": {"model": "li_mason", "fluid_temperature": "140 degC"}},
                "melting": {"shells": 4, "r_min": 0.3},
                "fluid": {"mode": "static", "cell_size": "4 mm"}},
    "numerics": {"settle_time": "0.05 s", "end_time": "2 s", "coupling_interval": 100},
    "output": {"interval": "0.2 s", "vtk": false}
  })");
  const auto st = run_scene(scene, "meltsim_floor_static");
  const auto fl = run_scene(scene, "meltsim_floor_flow", "--set physics.fluid.mode=flow");
  ASSERT_EQ(st["status"], "ok") << st["reason"];
  ASSERT_EQ(fl["status"], "ok") << fl["reason"];
  const double rs = st["melting_rate_g_per_min"], rf = fl["melting_rate_g_per_min"];
  std::printf("hot floor: melting rate static %.5g g/min, flow %.5g g/min (%+.2f %%); molten %.3f %% / %.3f %%; alpha max %.3g / %.3g\n",
              rs, rf, 100 * (rf / rs - 1), st["molten_mass_percent"].get<double>(), fl["molten_mass_percent"].get<double>(),
              st["fluid"]["alpha_melt_max"].get<double>(), fl["fluid"]["alpha_melt_max"].get<double>());
  EXPECT_GT(rs, 0.0);
  EXPECT_GT(fl["molten_mass_percent"].get<double>(), 1.0);
  EXPECT_LT(fl["molten_mass_percent"].get<double>(), 20.0);  // little melt: the air stays at rest
  EXPECT_NEAR(rf / rs, 1.0, 0.03);
  EXPECT_LT(fl["fluid"]["melt_balance_relative_error"].get<double>(), 1e-10);
}

// A granule sinks through melt (8 mm cells, far from walls): the drag impulse it receives, and the
// momentum the flow's drag term gives the fluid, against (m - rho_l V) g t once it sinks steadily
// (the drag then carries its weight less buoyancy), and against each other (Newton's third law;
// they differ only while the velocities change, by the lag of one coupling).
TEST(FlowCouplingRun, ASinkingGranuleGivesTheMeltTheMomentumTheDragTakes) {
  const double d = 3.5e-3, rho_p = 900, rho_l = 753, g = 9.81, T = 0.004;
  const double vp = std::numbers::pi / 6 * d * d * d;
  const auto scene = scene_file("sink.json", R"({
    "geometry": {"kind": "box", "size": ["24 mm", "24 mm", "48 mm"]},
    "particles": {"list": [{"position": ["12 mm", "12 mm", "20 mm"]}], "diameter": "3.5 mm", "temperature": "20 degC"},
    "physics": {"heat": false, "melting": {"enabled": false},
                "fluid": {"mode": "flow", "cell_size": "8 mm", "initial": [{"box": [[0, 0, 0], ["24 mm", "24 mm", "40 mm"]]}]}},
    "numerics": {"end_time": "0.004 s", "coupling_interval": 10},
    "output": {"interval": "0.002 s", "vtk": false}
  })");
  const auto s = run_scene(scene, "meltsim_sink_flow");
  ASSERT_EQ(s["status"], "ok") << s["reason"];
  const auto& f = s["fluid"]["flow"];
  const double jp = f["drag_impulse_particles_Ns"][2], jf = f["drag_impulse_fluid_Ns"][2];
  const double expected = (rho_p - rho_l) * vp * g * T;  // the relaxation (~1 us) is instantaneous here
  std::printf("sinking granule: drag impulse on it %.6g N s, on the fluid %.6g N s, (m - rho_l V) g t = %.6g N s; "
              "mismatch %.2e\n", jp, jf, expected, f["drag_impulse_relative_mismatch"].get<double>());
  EXPECT_NEAR(jp / expected, 1.0, 0.01);
  EXPECT_NEAR(-jf / jp, 1.0, 0.01);
  EXPECT_LT(f["drag_impulse_relative_mismatch"].get<double>(), 0.01);
}

namespace {
struct BedFlow {
  double U, eps, re, dpdx, ergun;
};

// The Ergun check: a bed of 3.5 mm spheres settled by the program's DEM (fill + 0.3 s of settling),
// the void fraction of its interior (6 x 6 x 10 cells of 4 mm, away from the walls and the free
// surface) by the divided model, air driven through it by a body force (the pressure gradient
// dp/dx = rho G) with every side periodic. At the steady state the superficial velocity U is the
// mean of the face fluxes over the cross-section; returned with Ergun's pressure gradient at U and
// the bed's mean eps.
BedFlow ergun_flow(const std::vector<std::vector<double>>& bed, double G) {
  const double h = 4e-3, rho = 1.2, mu = 1.8e-5, d = 3.5e-3;
  fluid::Grid big;
  big.h = h, big.nx = 10, big.ny = 10, big.nz = 25;  // the whole box, 40 x 40 x 100 mm
  dem::Particles all;
  all.density = 900;
  for (const auto& r : bed) all.add(r[1], r[2], r[3], 0.5 * r[7]);
  std::vector<double> solid;
  fluid::DividedVoidFraction::solid_volume(all, big, solid);
  fluid::Grid sub;
  sub.h = h, sub.nx = 6, sub.ny = 6, sub.nz = 10, sub.origin = Vec3(2 * h, 2 * h, 2 * h);
  std::vector<double> eps(sub.cells());
  double eps_mean = 0;
  for (int k = 0; k < sub.nz; ++k)
    for (int j = 0; j < sub.ny; ++j)
      for (int i = 0; i < sub.nx; ++i) {
        const double e = 1 - solid[big.index(i + 2, j + 2, k + 2)] / big.cell_volume();
        eps[sub.index(i, j, k)] = e;
        eps_mean += e / double(sub.cells());
      }
  dem::Particles inside;  // the particles whose centre lies in the sub-grid: their drag
  inside.density = 900;
  for (const auto& r : bed) {
    int i, j, k;
    if (sub.locate(Vec3(r[1], r[2], r[3]), i, j, k)) inside.add(r[1], r[2], r[3], 0.5 * r[7]);
  }
  fluid::FlowSettings fs;
  fs.fluid.air_density = rho, fs.fluid.air_viscosity = mu;
  fs.gravity = Vec3(G, 0, 0);
  for (auto& side : fs.boundary.sides) side.kind = fluid::SideKind::periodic;
  fluid::FlowCoupling flow(sub, fs);
  flow.set_void_fraction(eps);
  const fluid::GidaspowDrag drag;
  const std::vector<double> no_melt(sub.cells(), 0.0);
  const double area = sub.ny * sub.nz * h * h;
  double U = 0, U_last = -1;
  for (int n = 0; n < 400 && std::abs(U - U_last) > 1e-9 * std::abs(U); ++n) {
    flow.particle_drag(inside, eps, drag);  // K from the slip against the present flow (Picard)
    flow.drag_inputs(inside, 0.0);          // the particles stay at rest
    flow.advance(eps, no_melt, 2e-3, nullptr);
    U_last = U;
    double flux = 0;
    const auto& u = flow.solver().state.u[0];
    for (int k = 0; k < sub.nz; ++k)
      for (int j = 0; j < sub.ny; ++j)
        for (int i = 0; i < sub.nx; ++i) {
          const long lo = long(sub.index(i == 0 ? sub.nx - 1 : i - 1, j, k)), hi = long(sub.index(i, j, k));
          flux += 0.5 * (eps[lo] + eps[hi]) * h * h * u[sub.face_index(0, i, j, k)];
        }
    U = flux / (sub.nx * area);
  }
  const double e = eps_mean;
  const double ergun = 150 * mu * (1 - e) * (1 - e) * U / (e * e * e * d * d) + 1.75 * rho * (1 - e) * U * U / (e * e * e * d);
  return {U, e, rho * U * d / mu, rho * G, ergun};
}
}  // namespace

// (c) Ergun's pressure drop through a fixed DEM bed, at a particle Reynolds number where the
// viscous and the inertial terms are about equal (Re_p = rho U d / mu ~ 50, 1.75 Re / (150 (1 -
// eps)) ~ 1) and in the viscous limit (Re_p ~ 0.5). The drag law is Ergun's for eps <= 0.8, so
// this checks the void fraction, the drag's coupling to the flow (K per cell from the particles'
// coefficients, Picard on the slip) and the flow solve together: within 5 % of Ergun at the bed's
// mean eps (a heterogeneous bed lets more through at the same gradient than a uniform one).
TEST(FlowCoupling, ErgunPressureDropThroughASettledBed) {
  const auto scene = scene_file("bed.json", R"({
    "geometry": {"kind": "box", "size": ["40 mm", "40 mm", "100 mm"]},
    "particles": {"fill": {"count": 2500}, "diameter": "3.5 mm", "temperature": "20 degC", "seed": 5},
    "physics": {"contact": {"youngs_modulus": "1e7 Pa"}, "heat": false, "melting": {"enabled": false},
                "fluid": {"enabled": false}},
    "numerics": {"settle_time": "0.3 s", "end_time": "1e-4 s"},
    "output": {"interval": "1 s", "vtk": false}
  })");
  run_scene(scene, "meltsim_ergun_bed");
  const auto bed = read_csv(fs::temp_directory_path() / "meltsim_ergun_bed" / "particles_final.csv");
  ASSERT_EQ(bed.size(), 2500u);
  double top = 0;
  for (const auto& r : bed) top = std::max(top, r[3]);
  ASSERT_GT(top, 0.056);  // the sub-grid (z 8..48 mm) lies inside the bed, away from its surface
  for (const double G : {560.0, 4.0}) {
    const BedFlow b = ergun_flow(bed, G);
    std::printf("Ergun: eps %.4f, U %.5g m/s, Re_p %.3g: dp/dx imposed %.5g Pa/m, Ergun %.5g Pa/m (%+.2f %%)\n", b.eps, b.U,
                b.re, b.dpdx, b.ergun, 100 * (b.ergun / b.dpdx - 1));
    EXPECT_GT(b.eps, 0.3);
    EXPECT_LT(b.eps, 0.5);
    EXPECT_NEAR(b.ergun / b.dpdx, 1.0, 0.05);
  }
}

// Solid cells can cut the fluid into pockets (the apparatus' ring turning past its grooves): each
// pocket must balance its own volume sources. Two pockets, melt forming in one: the pressure
// solve converges, continuity holds, the air of that pocket makes room for the melt, and the melt
// volume is what formed.
TEST(FlowCoupling, PocketsCutOffBySolidsBalanceTheirOwnSources) {
  fluid::Grid g;
  g.h = 4e-3, g.nx = 7, g.ny = 3, g.nz = 3;
  fluid::FlowSettings fs;
  fs.air_takes_net_source = true;
  fluid::FlowCoupling flow(g, fs);
  std::vector<std::uint8_t> solid(g.cells(), 0);
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j) solid[g.index(3, j, k)] = 1;  // a wall across x = 3
  flow.set_solids(solid, std::vector<Vec3>(g.cells(), Vec3::Zero()), std::vector<double>(g.cells(), 1.0));
  std::vector<double> melt(g.cells(), 0.0), eps(g.cells(), 1.0);
  const double kg = 1e-3 * 900 * g.cell_volume();  // 0.1 % of a cell per step
  melt[g.index(1, 1, 0)] = kg;
  const double dt = 1e-3;
  for (int n = 0; n < 20; ++n) flow.advance(eps, melt, dt, nullptr);
  std::vector<double> volume;
  flow.melt_volume(volume);
  double total = 0;
  for (double v : volume) total += v;
  const auto& r = flow.solver().last_step();
  std::printf("two pockets: %d regions, pressure %d iterations (residual %.1e), continuity %.1e, melt %.12g of %.12g m3\n",
              flow.solver().topology().components(), r.pressure.iterations, r.pressure.residual, flow.stats().max_continuity_error,
              total, 20 * kg / 900);
  EXPECT_EQ(flow.solver().topology().components(), 2);
  EXPECT_TRUE(r.pressure.converged);
  EXPECT_LT(flow.stats().max_continuity_error, 1e-10);
  EXPECT_NEAR(total / (20 * kg / 900), 1.0, 1e-12);
  for (int c = 0; c < int(g.cells()); ++c) {
    EXPECT_GE(flow.alpha(std::size_t(c)), -1e-12);
    EXPECT_LE(flow.alpha(std::size_t(c)), 1 + 1e-12);
  }
}
