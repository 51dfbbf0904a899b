// Whole DEM scenes against physical expectations: a settled bed's solid fraction, a particle
// carried by the rotating ring, the servo stamp holding its force.
#include <meltsim/solver/scene.hpp>
#include <meltsim/solver/simulation.hpp>

#include <gtest/gtest.h>

#include <array>
#include <map>
#include <cstdlib>
#include <cmath>
#include <numbers>

using meltsim::solver::Scene;
using meltsim::solver::Simulation;
using nlohmann::json;
namespace solver = meltsim::solver;

namespace {
struct Recorder : solver::RunObserver {
  std::vector<solver::TimeseriesRow> rows;
  void row(const solver::TimeseriesRow& r) override { rows.push_back(r); }
};
}  // namespace

TEST(DemScenes, SettledMonodisperseBedSolidFraction) {
  const Scene scene = solver::resolve_scene(json::parse(R"({
    "geometry": {"kind": "box", "size": ["35 mm", "35 mm", "120 mm"], "walls": {"open": ["zmax"]}},
    "material": {"base": "pp-moplen-rp210g", "youngs_modulus": "1e7 Pa"},
    "particles": {"fill": {"count": 1200}, "diameter": "3.5 mm"},
    "physics": {"fluid": {"enabled": false}},
    "numerics": {"settle_time": "0.6 s", "end_time": "0.01 s"},
    "output": {"interval": "0.01 s", "vtk": false}
  })"));
  Simulation sim(scene, 2);
  Recorder rec;
  const auto summary = sim.run(rec);
  ASSERT_EQ(summary.status, "ok") << summary.reason;
  EXPECT_EQ(summary.particles_lost, 0u);
  // Solid fraction in the core: two diameters from the side walls and the floor, and below the
  // bed's top minus two diameters (particle volumes cut exactly by the probe box would be better;
  // counting centres in a large probe is accurate to ~1 % here).
  const auto& p = sim.dem().particles();
  double top = 0;
  for (double z : p.z) top = std::max(top, z);
  const double d = 3.5e-3, lo = 2 * d, hi = 35e-3 - 2 * d, z_lo = 2 * d, z_hi = top - 2 * d;
  double volume = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.x[i] > lo && p.x[i] < hi && p.y[i] > lo && p.y[i] < hi && p.z[i] > z_lo && p.z[i] < z_hi)
      volume += 4.0 / 3.0 * std::numbers::pi * std::pow(p.radius[i], 3);
  const double fraction = volume / ((hi - lo) * (hi - lo) * (z_hi - z_lo));
  EXPECT_GE(fraction, 0.57);
  EXPECT_LE(fraction, 0.64);
  std::printf("settled bed solid fraction: %.4f (bed height %.1f mm)\n", fraction, top * 1e3);
  // The bed is at rest: kinetic energy per particle far below m g d.
  EXPECT_LT(rec.rows.back().kinetic_energy_J / p.size(), 1e-3 * p.mass[0] * 9.81 * d);
}

TEST(DemScenes, ParticleRestingOnTheRingIsCarriedAtItsSurfaceSpeed) {
  // One particle resting on top of the smooth ring turning at 10 rpm. Rolling resistance (EPSD,
  // mu_r = 0.5 > tan of the angle it is carried to) keeps it from rolling and friction keeps it
  // from sliding, so it turns with the ring: its angular speed about the ring's axis is the ring's
  // and its centre moves at omega (R + r).
  const Scene scene = solver::resolve_scene(json::parse(R"({
    "geometry": {"kind": "melting_apparatus",
                 "ring": {"rpm": 10, "grooves": {"count": 0}},
                 "stamp": {"force": "0 N"}, "mesh": {"size": "2 mm"}},
    "material": {"base": "pp-moplen-rp210g", "rolling_friction": 0.5},
    "particles": {"list": [{"position": [0, 0, "1.7499 mm"]}], "diameter": "3.5 mm"},
    "physics": {"contact": {"youngs_modulus": "1e8 Pa", "rolling": "epsd"}, "fluid": {"enabled": false}},
    "numerics": {"end_time": "0.12 s"},
    "output": {"interval": "0.01 s", "vtk": false}
  })"));
  struct Track : solver::RunObserver {
    std::vector<std::array<double, 3>> at;  // t, angle about the ring axis, radius
    void snapshot(const solver::Snapshot& s) override {
      const auto& p = *s.particles;
      const double R = 0.15;
      at.push_back({s.time_s, std::atan2(p.y[0], p.z[0] + R), std::hypot(p.y[0], p.z[0] + R)});
    }
  } track;
  Simulation sim(scene, 1);
  const auto summary = sim.run(track);
  ASSERT_EQ(summary.status, "ok") << summary.reason;
  ASSERT_EQ(sim.dem().particles().size(), 1u);
  const double omega = 10 * 2 * std::numbers::pi / 60;
  if (std::getenv("MELTSIM_TRACE"))
    for (const auto& s : track.at) std::printf("t %.3f phi %.6f r %.6f\n", s[0], s[1], s[2]);
  // angular speed over the second half of the run (the ring turns towards -y at the top)
  const auto& a = track.at[track.at.size() / 2];
  const auto& b = track.at.back();
  const double measured = -(b[1] - a[1]) / (b[0] - a[0]);
  EXPECT_NEAR(measured, omega, 0.01 * omega);
  const double surface_speed = omega * b[2];
  std::printf("particle on the ring: %.5f rad/s (ring %.5f rad/s), i.e. %.5f m/s at r = %.3f mm (ring %.5f m/s there)\n",
              measured, omega, measured * b[2], b[2] * 1e3, surface_speed);
  EXPECT_NEAR(b[2], 0.15 + 0.00175, 0.0001);  // it stays on the surface
}

class ServoStamp : public ::testing::TestWithParam<double> {};

TEST_P(ServoStamp, HoldsTheTargetForce) {
  const double force = GetParam();
  json doc = json::parse(R"({
    "geometry": {"kind": "melting_apparatus",
                 "ring": {"rpm": 0, "grooves": {"count": 0}},
                 "stamp": {"max_speed": "0.1 m/s", "position": "40 mm"}, "mesh": {"size": "3 mm"}},
    "particles": {"fill": {"mass": "3 g"}, "diameter": "3.5 mm"},
    "physics": {"contact": {"youngs_modulus": "1e8 Pa"}, "fluid": {"enabled": false}},
    "numerics": {"settle_time": "0.15 s", "end_time": "0.5 s"},
    "output": {"interval": "0.005 s", "vtk": false}
  })");
  doc["geometry"]["stamp"]["force"] = force;
  const Scene scene = solver::resolve_scene(doc);
  Simulation sim(scene, 2);
  Recorder rec;
  const auto summary = sim.run(rec);
  ASSERT_EQ(summary.status, "ok") << summary.reason;
  // Settled: the mean over the last 0.1 s.
  double sum = 0;
  int n = 0;
  for (const auto& r : rec.rows)
    if (r.time_s > 0.4) sum += r.stamp_force_N, ++n;
  ASSERT_GT(n, 5);
  EXPECT_NEAR(sum / n, force, 0.02 * force);
  std::printf("servo stamp: target %.0f N, held %.2f N over the last 0.1 s\n", force, sum / n);
}

INSTANTIATE_TEST_SUITE_P(DemScenes, ServoStamp, ::testing::Values(100.0, 1000.0));

namespace {
// A small bed settling in a box for 0.1 s, one thread; `set` on top. Returns the final state by id
// (x, y, z, surface temperature) and the modules that ran.
std::pair<std::map<std::uint32_t, std::array<double, 4>>, std::vector<std::string>> bed_after(
    const std::vector<std::string>& set) {
  const Scene scene = solver::resolve_scene(json::parse(R"({
    "geometry": {"kind": "box", "size": ["20 mm", "20 mm", "40 mm"], "walls": {"temperature": "20 degC"}},
    "material": "pp-moplen-rp210g",
    "particles": {"fill": {"count": 120}, "diameter": "3.5 mm", "temperature": "20 degC"},
    "physics": {"contact": {"youngs_modulus": "1e8 Pa"}, "melting": {"enabled": false, "r_min": 0.3},
                "fluid": {"enabled": false}},
    "numerics": {"settle_time": "0.05 s", "end_time": "0.05 s", "dt": "1.5e-6 s"},
    "output": {"interval": "0.01 s", "vtk": false, "hdf5": false}
  })"), {}, set);
  Simulation sim(scene, 1);
  solver::RunObserver quiet;
  const auto summary = sim.run(quiet);
  EXPECT_EQ(summary.status, "ok") << summary.reason;
  std::map<std::uint32_t, std::array<double, 4>> state;
  const auto& p = sim.dem().particles();
  for (std::size_t i = 0; i < p.size(); ++i) state[p.id[i]] = {p.x[i], p.y[i], p.z[i], p.temperature[i]};
  return {state, summary.modules};
}
}  // namespace

// Skipping: a module that contributes nothing changes nothing when it runs, and nothing when it
// is left out. Heat with every temperature equal and no source (the thermal updates split the
// DEM into more chunks: the result must not depend on that), and melting far below Tm.
TEST(DemScenes, LeavingOutAModuleThatContributesNothingChangesNoBit) {
  const auto [off, off_modules] = bed_after({"physics.heat=false"});
  const auto [idle, idle_modules] =
      bed_after({"physics.heat={\"friction_heating\": false, \"convection\": {\"model\": \"none\"}}",
                 "numerics.thermal_interval=7"});
  EXPECT_EQ(off_modules, (std::vector<std::string>{"dem", "walls"}));
  EXPECT_EQ(idle_modules, (std::vector<std::string>{"dem", "walls", "heat"}));
  EXPECT_EQ(off, idle);  // positions and temperatures bit for bit

  // A floor at 200 degC heats the bed, which stays far below Tm (145 degC) in 0.05 s: melting on
  // or off, the same.
  const std::vector<std::string> warm = {"geometry.walls.temperature={\"zmin\": \"200 degC\"}", "numerics.thermal_interval=5"};
  auto with = warm, without = warm;
  with.push_back("physics.melting.enabled=true"), with.push_back("physics.melting.shells=3");
  without.push_back("physics.melting.shells=3");
  const auto [melting, melting_modules] = bed_after(with);
  const auto [no_melting, no_melting_modules] = bed_after(without);
  EXPECT_EQ(melting_modules, (std::vector<std::string>{"dem", "walls", "heat", "melting"}));
  EXPECT_EQ(melting, no_melting);
  double warmest = 0;
  for (const auto& [id, s] : melting) warmest = std::max(warmest, s[3]);
  EXPECT_GT(warmest, 293.15 + 0.05);  // the floor did heat the bed
  EXPECT_LT(warmest, 350.0);
}
