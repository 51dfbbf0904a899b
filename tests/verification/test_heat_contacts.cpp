// Heat at contacts against analytic results (shared/reference/benchmarks.md, "Heat"): two touching
// spheres relax as Eqs. 5-6 say; frictional heat equals the mechanical energy a collision and a
// sliding sphere lose.
#include <meltsim/solver/dem/dem_system.hpp>
#include <meltsim/solver/heat/thermal_system.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

using namespace meltsim::solver;
using namespace meltsim::solver::dem;
using meltsim::geometry::Aabb;
using meltsim::geometry::Vec3;

namespace {
constexpr double kE = 1e8, kNu = 0.4, kRho = 900, kK = 0.2, kC = 2000;

Aabb big_box() {
  Aabb b;
  b.expand(Vec3(-1, -1, -1));
  b.expand(Vec3(1, 1, 1));
  return b;
}

heat::ThermalSettings lumped() {
  heat::ThermalSettings s;
  s.material = {kRho, kK, kC, 1e4, 80e3, 0.1};
  s.shells = 1;
  s.melting = false;
  return s;
}
}  // namespace

// Eqs. 5-6: q = h (T2 - T1), h = 4 k1 k2 / (k1 + k2) sqrt(A), A the circle where the two spheres
// intersect (as LIGGGHTS). For a fixed contact the difference decays as
// exp(-h (1/(m1 c1) + 1/(m2 c2)) t) towards the weighted mean.
TEST(HeatContacts, TwoTouchingSpheresRelaxExponentially) {
  const double r1 = 1.75e-3, r2 = 1.2e-3, overlap = 2e-5;
  Particles p;
  p.density = kRho;
  p.add(0, 0, 0, r1);
  p.add(r1 + r2 - overlap, 0, 0, r2);
  p.temperature = {300.0, 400.0};
  const double m1 = p.mass[0], m2 = p.mass[1];
  // the intersection circle of spheres r1, r2 at centre distance d: a^2 = r1^2 - x^2, x = (d^2 + r1^2 - r2^2) / 2d
  const double d = r1 + r2 - overlap, x = (d * d + r1 * r1 - r2 * r2) / (2 * d);
  const double h = 4 * kK * kK / (kK + kK) * std::sqrt(std::numbers::pi * (r1 * r1 - x * x));
  const double rate = h * (1 / (m1 * kC) + 1 / (m2 * kC));
  const double mean = (m1 * 300 + m2 * 400) / (m1 + m2);

  auto kernel = make_force_kernel("hertz", "history", "none", true);
  NeighborList list(big_box(), 0.5e-3, kernel->history());
  list.update(p, true);
  ContactHeat ch;
  ch.conduction = true;
  ch.pp_conductivity = 4 * kK * kK / (kK + kK);
  const auto m = MaterialPair::between(kE, kNu, kE, kNu, 0.5, 0.3, 0, 1, false);
  heat::ThermalSystem thermal(p, lumped());
  std::vector<std::uint8_t> molten;
  // The particles stay put (forces are computed, never integrated): a fixed contact.
  const double tau = 1 / rate, dt = 1e-4 * tau;
  double worst = 0;
  for (int k = 1; k <= 30000; ++k) {
    kernel->pairs(p, list, m, ch, dt, 0, 2, nullptr);
    thermal.update(p, dt, molten);
    if (k % 5000 == 0) {
      const double t = k * dt;
      const double expected = -100 * std::exp(-rate * t);  // T1 - T2
      const double got = thermal.shells().mean_temperature(0) - thermal.shells().mean_temperature(1);
      worst = std::max(worst, std::abs(got - expected) / 100);
      const double weighted = (m1 * thermal.shells().mean_temperature(0) + m2 * thermal.shells().mean_temperature(1)) / (m1 + m2);
      EXPECT_NEAR(weighted, mean, 1e-9 * mean) << "t = " << t;
    }
  }
  std::printf("two spheres: worst |dT - dT_exact| / dT0 over 3 time constants = %.2e\n", worst);
  EXPECT_LT(worst, 1e-3);
}

namespace {
struct Books {
  double mechanical_loss;  // J, from the kinetic, gravitational and elastic energy
  double heat;             // J, frictional heat into particles and walls
};

double hertz_elastic_energy(double y_eff, double r_eff, double overlap) {
  return overlap > 0 ? 8.0 / 15.0 * y_eff * std::sqrt(r_eff) * std::pow(overlap, 2.5) : 0.0;
}
}  // namespace

// Eq. 25: the dissipated power heats the bodies; over a damped oblique collision the heat equals
// the kinetic energy lost (normal and tangential damping, Coulomb sliding).
TEST(HeatContacts, FrictionHeatEqualsTheEnergyADampedCollisionLoses) {
  const double r = 1.75e-3;
  for (double e : {0.3, 0.8}) {
    Particles p;
    p.density = kRho;
    p.add(-r - 1e-5, 0, 0, r, 0.5, 0.2, 0);
    p.add(r + 1e-5, 0.8 * r, 0, r, -0.5, -0.1, 0);
    DemSettings s;
    s.particle_particle = s.particle_wall = MaterialPair::between(kE, kNu, kE, kNu, e, 0.3, 0, 1, false);
    s.gravity = Vec3::Zero();
    s.domain = big_box();
    s.dt = 0.01 * rayleigh_time(r, kRho, kE, kNu);
    s.heat.friction = true;
    DemSystem dem(std::move(p), Walls{}, s);
    const double ke0 = dem.kinetic_energy();
    for (int k = 0; k < 200000; ++k) dem.step();
    const auto& q = dem.particles();
    const double d = std::hypot(q.x[1] - q.x[0], q.y[1] - q.y[0], q.z[1] - q.z[0]);
    ASSERT_GT(d, 2 * r) << "still in contact";
    const double lost = ke0 - dem.kinetic_energy();
    const double heat = q.heat[0] + q.heat[1];
    std::printf("collision e = %.1f: KE lost %.6e J, frictional heat %.6e J (%.3e relative), books %.6e J\n", e, lost,
                heat, heat / lost - 1, dem.friction_heat_particles());
    EXPECT_GT(lost, 0.05 * ke0);
    EXPECT_NEAR(heat, lost, 0.01 * lost);
    EXPECT_NEAR(dem.friction_heat_particles(), heat, 1e-9 * heat);
  }
}

// A sphere put down sliding on a plane (no spin) slides until it rolls at 5/7 of its speed: it
// loses 1/7 m v0^2, all of it to frictional heat, shared between the particle and the wall.
TEST(HeatContacts, FrictionHeatEqualsTheEnergyASlidingSphereLoses) {
  const double r = 1.75e-3, v0 = 0.5, E_wall = 2e11, nu_wall = 0.3, k_wall = 50;
  const auto pw = MaterialPair::between(kE, kNu, E_wall, nu_wall, 0.6, 0.3, 0, 1, false);
  Particles p;
  p.density = kRho;
  const double mass = kRho * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  // Resting at its equilibrium overlap under gravity, so it does not bounce.
  const double overlap = std::pow(3 * mass * 9.81 / (4 * pw.youngs * std::sqrt(r)), 2.0 / 3.0);
  p.add(0, 0, r - overlap, r, v0, 0, 0);
  Walls walls;
  walls.add_plane("floor", 2, 0.0, +1, 293.15);
  DemSettings s;
  s.particle_particle = s.particle_wall = pw;
  s.domain = big_box();
  s.dt = 0.01 * rayleigh_time(r, kRho, kE, kNu);
  s.heat.friction = true;
  s.heat.pw_particle_share = kK / (kK + k_wall);
  DemSystem dem(std::move(p), std::move(walls), s);
  const double e0 = dem.kinetic_energy() + hertz_elastic_energy(pw.youngs, r, overlap);
  for (int k = 0; k < 400000; ++k) dem.step();
  const auto& q = dem.particles();
  const double ov = r - q.z[0];
  const double e1 = dem.kinetic_energy() + hertz_elastic_energy(pw.youngs, r, ov);
  const double lost = e0 - e1 + dem.gravity_work();
  const double heat = dem.friction_heat_particles() + dem.friction_heat_walls();
  std::printf("sliding sphere: v_end / v0 = %.5f (5/7 = %.5f), energy lost %.6e J, 1/7 m v0^2 = %.6e J, heat %.6e J "
              "(particle %.3e, wall %.3e)\n",
              q.vx[0] / v0, 5.0 / 7.0, lost, mass * v0 * v0 / 7, heat, dem.friction_heat_particles(),
              dem.friction_heat_walls());
  EXPECT_NEAR(q.vx[0] / v0, 5.0 / 7.0, 1e-3);
  EXPECT_NEAR(heat, lost, 0.01 * lost);
  EXPECT_NEAR(heat, mass * v0 * v0 / 7, 0.01 * mass * v0 * v0 / 7);
  EXPECT_NEAR(q.heat[0], dem.friction_heat_particles(), 1e-9 * q.heat[0]);
  EXPECT_NEAR(dem.friction_heat_particles() / heat, kK / (kK + k_wall), 1e-9);
}
