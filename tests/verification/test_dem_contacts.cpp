// DEM contacts against analytic results (shared/reference/benchmarks.md): restitution, Hertz
// contact time, energy conservation, a sphere on an incline.
#include <meltsim/solver/dem/dem_system.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace meltsim::solver::dem;
using meltsim::geometry::Aabb;
using meltsim::geometry::Vec3;

namespace {
constexpr double kE = 1e8, kNu = 0.4, kRho = 900, kR = 1.75e-3;

MaterialPair pair(double e, double mu, bool limit = false) {
  return MaterialPair::between(kE, kNu, kE, kNu, e, mu, 0.0, 1.0, limit);
}

Aabb big_box() {
  Aabb b;
  b.expand(Vec3(-1, -1, -1));
  b.expand(Vec3(1, 1, 1));
  return b;
}

struct Collision {
  double restitution;  // measured
  double contact_time; // s
  double energy_ratio; // KE after / before
};

// Two equal spheres meeting head-on at relative speed v0, no gravity.
Collision head_on(const std::string& normal, double e, double v0, double mu = 0.0, bool limit = false) {
  Particles p;
  p.density = kRho;
  p.add(-kR - 1e-5, 0, 0, kR, v0 / 2, 0, 0);
  p.add(kR + 1e-5, 0, 0, kR, -v0 / 2, 0, 0);
  DemSettings s;
  s.normal = normal;
  s.tangential = "history";
  s.particle_particle = s.particle_wall = pair(e, mu, limit);
  s.gravity = Vec3::Zero();
  s.domain = big_box();
  const double dt_r = rayleigh_time(kR, kRho, kE, kNu);
  s.dt = 0.01 * dt_r;  // restitution and energy errors are O(dt^2) with the predicted damping velocity
  DemSystem dem(std::move(p), Walls{}, s);
  const double ke0 = dem.kinetic_energy();
  double t_start = -1, t_end = -1;
  for (int k = 0; k < 10'000'000 && t_end < 0; ++k) {
    dem.step();
    const auto& q = dem.particles();
    const double gap = (q.x[1] - q.x[0]) - 2 * kR;
    if (gap < 0 && t_start < 0) t_start = dem.time();
    if (gap >= 0 && t_start >= 0) t_end = dem.time();
  }
  const auto& q = dem.particles();
  return {(q.vx[1] - q.vx[0]) / v0, t_end - t_start, dem.kinetic_energy() / ke0};
}
}  // namespace

class Restitution : public ::testing::TestWithParam<std::tuple<std::string, double>> {};

TEST_P(Restitution, HeadOnCollisionGivesTheRequestedCoefficient) {
  const auto [model, e] = GetParam();
  const Collision c = head_on(model, e, 0.5);
  EXPECT_NEAR(c.restitution, e, 0.005 * e) << model << " e = " << e;
}

INSTANTIATE_TEST_SUITE_P(DemContacts, Restitution,
                         ::testing::Combine(::testing::Values("hertz", "hooke"), ::testing::Values(0.1, 0.3, 0.6, 0.9)));

TEST(DemContacts, ClampingTheNormalForceChangesRestitutionSlightly) {
  // Documented choice: the shipped default lets the force go slightly attractive near separation
  // (as LIGGGHTS), which reproduces e; clamping it at zero gives a larger e.
  const Collision free = head_on("hertz", 0.3, 0.5, 0, false), clamped = head_on("hertz", 0.3, 0.5, 0, true);
  EXPECT_GT(clamped.restitution, free.restitution);
  RecordProperty("restitution_clamped", std::to_string(clamped.restitution));
}

TEST(DemContacts, HertzContactTime) {
  const double v0 = 0.5;
  const Collision c = head_on("hertz", 1.0, v0);
  const double m = kRho * 4.0 / 3.0 * std::numbers::pi * std::pow(kR, 3);
  const double m_eff = m / 2, r_eff = kR / 2, e_eff = 1.0 / (2 * (1 - kNu * kNu) / kE);
  const double expected = 2.868 * std::pow(m_eff * m_eff / (r_eff * e_eff * e_eff * v0), 0.2);
  EXPECT_NEAR(c.contact_time, expected, 0.01 * expected);
}

TEST(DemContacts, ElasticFrictionlessCollisionConservesEnergy) {
  for (const char* model : {"hertz", "hooke"}) {
    const Collision c = head_on(model, 1.0, 0.5);
    EXPECT_NEAR(c.energy_ratio, 1.0, 1e-6) << model;
  }
}

namespace {
// A sphere on a plane inclined by theta: gravity tilted instead of the plane. Returns the
// acceleration along the slope after the contact has settled.
double incline_acceleration(double theta, double mu) {
  Particles p;
  p.density = kRho;
  p.add(0, 0, kR - 1e-7, kR);
  Walls walls;
  walls.add_plane("floor", 2, 0.0, +1, 293.15);
  DemSettings s;
  s.particle_particle = s.particle_wall = pair(0.5, mu);
  s.gravity = 9.81 * Vec3(std::sin(theta), 0, -std::cos(theta));
  s.domain = big_box();
  s.dt = 0.02 * rayleigh_time(kR, kRho, kE, kNu);
  DemSystem dem(std::move(p), std::move(walls), s);
  while (dem.time() < 0.02) dem.step();  // contact settles
  const double t0 = dem.time(), v0 = dem.particles().vx[0];
  while (dem.time() < t0 + 0.05) dem.step();
  return (dem.particles().vx[0] - v0) / (dem.time() - t0);
}
}  // namespace

TEST(DemContacts, SphereOnInclineRollsOrSlidesAsFrictionPredicts) {
  const double g = 9.81, theta = 20 * std::numbers::pi / 180;
  // tan(20 deg) = 0.364 <= 7/2 mu for mu = 0.3: rolling without slip, a = 5/7 g sin(theta)
  const double rolling = incline_acceleration(theta, 0.3);
  EXPECT_NEAR(rolling, 5.0 / 7.0 * g * std::sin(theta), 0.01 * 5.0 / 7.0 * g * std::sin(theta));
  // mu = 0.05: 7/2 mu = 0.175 < tan(theta): sliding, a = g (sin - mu cos)
  const double sliding = incline_acceleration(theta, 0.05);
  const double expected = g * (std::sin(theta) - 0.05 * std::cos(theta));
  EXPECT_NEAR(sliding, expected, 0.01 * expected);
}
