// The melt/air flow numerics against analytic solutions (shared/reference/benchmarks.md, "Flow"):
// plane Couette and Poiseuille flow of the melt, rigid-body rotation of Zalesak's slotted disk and
// LeVeque's single vortex (shape error, boundedness, conservation), a melt pool at rest, drag
// relaxation and a melt source in a cell whose particles melt.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <meltsim/solver/fluid/flow_solver.hpp>
#include <meltsim/solver/fluid/vof_transport.hpp>
#include <numbers>
#include <stdexcept>

using namespace meltsim::solver::fluid;
using meltsim::geometry::Vec3;

namespace {
constexpr double kPi = std::numbers::pi;

Grid make_grid(int nx, int ny, int nz, double h) {
  Grid g;
  g.h = h;
  g.nx = nx, g.ny = ny, g.nz = nz;
  return g;
}

// A channel between plates y = 0 and y = H: periodic along x, one slip cell thick in z.
FlowSettings channel_settings() {
  FlowSettings s;
  s.fluid.melt_density = 900;
  s.fluid.melt_viscosity = 1e3;
  s.gravity = Vec3::Zero();
  auto& b = s.boundary.sides;
  b[0].kind = b[1].kind = SideKind::periodic;
  b[4].kind = b[5].kind = SideKind::slip;
  return s;
}

double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

// Largest relative deviation of the x-velocity in column i = 1 from `exact(y)`, scaled by `scale`.
double profile_error(const FlowSolver& f, double y0, int j0, int j1,
                     const std::function<double(double)>& exact, double scale) {
  const Grid& g = f.topology().grid();
  double worst = 0;
  for (int j = j0; j < j1; ++j) {
    const double y = (j + 0.5) * g.h - y0;
    worst = std::max(worst, std::abs(f.state.u[0][g.face_index(0, 1, j, 0)] - exact(y)) / scale);
  }
  return worst;
}
}  // namespace

// Plane Couette: u(y) = U y / H for a top wall moving at U (benchmarks.md). The profile is linear,
// which the discretisation (wall half a cell from the first face) represents exactly.
TEST(FluidFlow, CouetteMatchesLinearProfile) {
  const double H = 0.01, U = 0.02;
  const int ny = 20;
  FlowSettings s = channel_settings();
  s.boundary.sides[3].velocity = Vec3(U, 0, 0);
  FlowSolver f(make_grid(4, ny, 1, H / ny), s);
  std::fill(f.state.alpha.begin(), f.state.alpha.end(), 1.0);
  // start-up time scale H^2 / nu ~ 1e-4 s: 20 steps of 1 ms reach the steady profile
  for (int n = 0; n < 20; ++n) f.step(1e-3);
  const double err = profile_error(
      f, 0, 0, ny, [&](double y) { return U * y / H; }, U);
  std::printf("Couette (domain wall): max |u - U y/H| / U = %.3e\n", err);
  EXPECT_LT(err, 1e-2);
  EXPECT_LT(max_abs(f.state.u[1]), 1e-9 * U);
}

// The same flow between two solid layers of masked cells, the upper one moving (a rotating ring's
// wall velocity): the plates are the faces between the solid and the fluid rows.
TEST(FluidFlow, CouetteBetweenMovingSolidCells) {
  const double H = 0.01, U = 0.02;
  const int nf = 20;
  const double h = H / nf;
  FlowSettings s = channel_settings();
  FlowSolver f(make_grid(4, nf + 4, 1, h), s);
  std::fill(f.state.alpha.begin(), f.state.alpha.end(), 1.0);
  const Grid& g = f.topology().grid();
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      const std::size_t c = g.index(i, j, 0);
      if (j < 2 || j >= nf + 2) f.inputs.solid[c] = 1, f.inputs.eps[c] = 0;
      if (j >= nf + 2) f.inputs.wall_velocity[c] = Vec3(U, 0, 0);
    }
  for (int n = 0; n < 20; ++n) f.step(1e-3);
  const double err = profile_error(
      f, 2 * h, 2, nf + 2, [&](double y) { return U * y / H; }, U);
  std::printf("Couette (solid cells): max |u - U y/H| / U = %.3e\n", err);
  EXPECT_LT(err, 1e-2);
}

// Plane Poiseuille driven by a body force G (the pressure gradient -dp/dx of a periodic channel):
// u(y) = G y (H - y) / (2 mu). Errors are scaled by the centre-line velocity G H^2 / (8 mu); the
// wall treatment is second order, so doubling the cells divides the error by about four.
TEST(FluidFlow, PoiseuilleMatchesParabolicProfile) {
  const double H = 0.01, G = 2e4, mu = 1e3, rho = 900;
  const double umax = G * H * H / (8 * mu);
  double previous = 0;
  for (int ny : {20, 40}) {
    FlowSettings s = channel_settings();
    s.gravity = Vec3(G / rho, 0, 0);
    FlowSolver f(make_grid(4, ny, 1, H / ny), s);
    std::fill(f.state.alpha.begin(), f.state.alpha.end(), 1.0);
    for (int n = 0; n < 20; ++n) f.step(1e-3);
    const double err =
        profile_error(f, 0, 0, ny, [&](double y) { return G * y * (H - y) / (2 * mu); }, umax);
    std::printf("Poiseuille, %d cells across: max |u - u_exact| / u_max = %.3e\n", ny, err);
    EXPECT_LT(err, 1e-2);
    if (previous > 0) EXPECT_LT(err, 0.3 * previous);
    previous = err;
  }
}
