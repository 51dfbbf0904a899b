// The melt/air flow numerics against analytic solutions (shared/reference/benchmarks.md, "Flow"):
// plane Couette (domain wall, start-up, moving solid cells, 3D) and Poiseuille flow of the melt, Zalesak's
// slotted disk and LeVeque's single vortex (shape error, boundedness, conservation), a melt pool at
// rest (2D, 3D, from p = 0), the Laplace pressure of a drop, drag relaxation, and the melt books
// with a melt source and moving void fraction; the multigrid preconditioner against IC(0).
// docs/fluid.md lists the measured figures.
#include <meltsim/solver/fluid/flow_solver.hpp>
#include <meltsim/solver/fluid/vof_transport.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <stdexcept>
#include <utility>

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

// Start-up of the Couette flow from rest (the viscous term in time): the series solution
// u = U y / H - (2 U / pi) sum (-1)^(n+1) / n sin(n pi y / H) exp(-nu n^2 pi^2 t / H^2), compared at
// t = 0.05 H^2 / nu (half-developed) with backward Euler at dt = t / 200.
TEST(FluidFlow, CouetteStartUpMatchesSeries) {
  const double H = 0.01, U = 0.02, mu = 1e3, rho = 900, nu = mu / rho;
  const int ny = 40;
  FlowSettings s = channel_settings();
  s.boundary.sides[3].velocity = Vec3(U, 0, 0);
  FlowSolver f(make_grid(2, ny, 1, H / ny), s);
  std::fill(f.state.alpha.begin(), f.state.alpha.end(), 1.0);
  const double t = 0.05 * H * H / nu;
  const int steps = 200;
  for (int n = 0; n < steps; ++n) f.step(t / steps);
  auto exact = [&](double y) {
    double u = U * y / H;
    for (int n = 1; n < 200; ++n)
      u -= 2 * U / kPi * ((n % 2) ? 1.0 : -1.0) / n * std::sin(n * kPi * y / H) *
           std::exp(-nu * n * n * kPi * kPi * t / (H * H));
    return u;
  };
  const double err = profile_error(f, 0, 0, ny, exact, U);
  std::printf("Couette start-up at t = 0.05 H^2/nu: max |u - u_series| / U = %.3e\n", err);
  EXPECT_LT(err, 1e-2);
}

// The same in 3D: periodic along x and z (every face direction active), the top wall moving
// diagonally in the x-z plane; the profile is linear in both components.
TEST(FluidFlow, CouetteIn3DWithDiagonalWall) {
  const double H = 0.01, U = 0.02, W = -0.01;
  const int ny = 10;
  FlowSettings s = channel_settings();
  s.boundary.sides[4].kind = s.boundary.sides[5].kind = SideKind::periodic;
  s.boundary.sides[3].velocity = Vec3(U, 0, W);
  FlowSolver f(make_grid(3, ny, 4, H / ny), s);
  std::fill(f.state.alpha.begin(), f.state.alpha.end(), 1.0);
  for (int n = 0; n < 20; ++n) f.step(1e-3);
  const Grid& g = f.topology().grid();
  double worst = 0;
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const double y = (j + 0.5) * g.h;
        worst = std::max(worst, std::abs(f.state.u[0][g.face_index(0, i, j, k)] - U * y / H) / U);
        worst = std::max(worst, std::abs(f.state.u[2][g.face_index(2, i, j, k)] - W * y / H) / U);
      }
  std::printf("Couette 3D: max error / U = %.3e\n", worst);
  EXPECT_LT(worst, 1e-2);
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
    const double err = profile_error(
        f, 0, 0, ny, [&](double y) { return G * y * (H - y) / (2 * mu); }, umax);
    std::printf("Poiseuille, %d cells across: max |u - u_exact| / u_max = %.3e\n", ny, err);
    EXPECT_LT(err, 1e-2);
    if (previous > 0) {
      EXPECT_LT(err, 0.3 * previous);
    }
    previous = err;
  }
}

namespace {
// Cell averages of an indicator function, sampled on s x s points per cell (z ignored).
std::vector<double> cell_average(const Grid& g, const std::function<bool(double, double)>& inside,
                                 int s = 8) {
  std::vector<double> a(g.cells(), 0.0);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      int hits = 0;
      for (int q = 0; q < s; ++q)
        for (int p = 0; p < s; ++p) hits += inside((i + (p + 0.5) / s) * g.h, (j + (q + 0.5) / s) * g.h);
      a[g.index(i, j, 0)] = double(hits) / (s * s);
    }
  return a;
}

// Face volume fluxes of the 2D flow with stream function psi (u = dpsi/dy, v = -dpsi/dx), one
// cell deep: differences of psi at the face's corners, so every cell's net flux is zero exactly.
void stream_fluxes(const FlowTopology& t, const std::function<double(double, double)>& psi,
                   std::array<std::vector<double>, 3>& phi) {
  const Grid& g = t.grid();
  for (int d = 0; d < 3; ++d) phi[d].assign(t.faces(d), 0.0);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 1; i < g.nx; ++i)
      phi[0][g.face_index(0, i, j, 0)] = (psi(i * g.h, (j + 1) * g.h) - psi(i * g.h, j * g.h)) * g.h;
  for (int j = 1; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i)
      phi[1][g.face_index(1, i, j, 0)] = -(psi((i + 1) * g.h, j * g.h) - psi(i * g.h, j * g.h)) * g.h;
}

struct ShapeResult {
  double l1 = 0;          // sum |alpha - alpha_0| / sum alpha_0
  double lo = 1, hi = 0;  // extremes of alpha over the run
  double mass = 0;        // |sum alpha - sum alpha_0| / sum alpha_0 at the end
  int steps = 0;
};

// Advects `shape` on an n x n unit square through one period T of the flow with stream function
// psi(x, y) speed(t) (speed evaluated at mid-step) and compares with the start.
ShapeResult advect_and_return(int n, const std::function<bool(double, double)>& shape,
                              const std::function<double(double, double)>& psi,
                              const std::function<double(double)>& speed, double period,
                              VofSettings settings = {}) {
  DomainBoundary b;
  b.sides[4].kind = b.sides[5].kind = SideKind::slip;
  const Grid g = make_grid(n, n, 1, 1.0 / n);
  FlowTopology topo(g, b);
  VofTransport vof(topo, settings);
  std::vector<double> alpha = cell_average(g, shape), eps(g.cells(), 1.0), source;
  const std::vector<double> alpha0 = alpha;
  std::array<std::vector<double>, 3> phi, phi0;
  for (int d = 0; d < 3; ++d) phi[d].assign(topo.faces(d), 0.0);
  stream_fluxes(topo, psi, phi0);
  ShapeResult r;
  // the step at VofSettings::courant (0.1) for the fastest flow (at t = 0 for both cases here)
  r.steps = int(std::ceil(period / vof.max_time_step(phi0, eps) * std::abs(speed(0))));
  const double dt = period / r.steps;
  for (int s = 0; s < r.steps; ++s) {
    const double v = speed((s + 0.5) * dt);
    for (int d = 0; d < 3; ++d)
      for (std::size_t f = 0; f < phi[d].size(); ++f) phi[d][f] = v * phi0[d][f];
    vof.advance(alpha, phi, eps, source, dt);
    for (double a : alpha) r.lo = std::min(r.lo, a), r.hi = std::max(r.hi, a);
  }
  double m0 = 0, m = 0, diff = 0;
  for (std::size_t c = 0; c < alpha.size(); ++c)
    m0 += alpha0[c], m += alpha[c], diff += std::abs(alpha[c] - alpha0[c]);
  r.l1 = diff / m0;
  r.mass = std::abs(m - m0) / m0;
  return r;
}
}  // namespace

// Zalesak's slotted disk (benchmarks.md): radius 0.15 at (0.5, 0.75), slot 0.05 wide and 0.25 deep,
// one revolution of rigid rotation about (0.5, 0.5). The rotation is rigid out to r = 0.42 (the
// disk reaches 0.40) and fades to rest at r = 0.48, so no flow crosses the box walls.
TEST(FluidFlow, ZalesakDiskReturnsToItsShape) {
  const double omega = 2 * kPi, r1 = 0.42, r2 = 0.48;
  auto psi_r = [&](double r) {  // stream function of the speed omega r (r < r1), fading linearly to 0 at r2
    if (r < r1) return 0.5 * omega * r * r;
    const double rr = std::min(r, r2);
    return 0.5 * omega * r1 * r1 + omega * r1 * (r2 * (rr - r1) - 0.5 * (rr * rr - r1 * r1)) / (r2 - r1);
  };
  auto psi = [&](double x, double y) { return psi_r(std::hypot(x - 0.5, y - 0.5)); };
  auto disk = [](double x, double y) {
    const bool in_disk = std::hypot(x - 0.5, y - 0.75) < 0.15;
    const bool in_slot = std::abs(x - 0.5) < 0.025 && y < 0.85;
    return in_disk && !in_slot;
  };
  double previous = 1;
  // L1 bounds: measured 0.112 and 0.052 (200^2, not run here: 0.030)
  const std::pair<int, double> cases[] = {{50, 0.15}, {100, 0.07}};
  for (const auto& [n, bound] : cases) {
    const ShapeResult r = advect_and_return(
        n, disk, psi, [](double) { return 1.0; }, 1.0);
    std::printf("Zalesak %3d^2: L1 shape error %.4f, alpha in [%.2e, 1 + %.2e], mass error %.2e, %d steps\n",
                n, r.l1, r.lo, r.hi - 1, r.mass, r.steps);
    EXPECT_LT(r.l1, previous);
    EXPECT_LT(r.l1, bound);
    EXPECT_GT(r.lo, -1e-8);
    EXPECT_LT(r.hi, 1 + 1e-8);
    EXPECT_LT(r.mass, 1e-10);
    previous = r.l1;
  }
}

// LeVeque's single vortex (benchmarks.md): psi = sin^2(pi x) sin^2(pi y) cos(pi t / T) / pi
// stretches a circle of radius 0.15 at (0.5, 0.75) into a spiral and brings it back at t = T.
TEST(FluidFlow, SingleVortexReturnsToACircle) {
  const double period = 2;
  auto psi = [](double x, double y) {
    const double sx = std::sin(kPi * x), sy = std::sin(kPi * y);
    return sx * sx * sy * sy / kPi;
  };
  auto speed = [&](double t) { return std::cos(kPi * t / period); };

  auto circle = [](double x, double y) { return std::hypot(x - 0.5, y - 0.75) < 0.15; };
  double previous = 1;
  // L1 bounds: measured 0.064 and 0.031
  const std::pair<int, double> cases[] = {{32, 0.08}, {64, 0.04}};
  for (const auto& [n, bound] : cases) {
    const ShapeResult r = advect_and_return(n, circle, psi, speed, period);
    std::printf(
        "single vortex %3d^2: L1 shape error %.4f, alpha in [%.2e, 1 + %.2e], mass error %.2e, %d steps\n", n,
        r.l1, r.lo, r.hi - 1, r.mass, r.steps);
    EXPECT_LT(r.l1, previous);
    EXPECT_LT(r.l1, bound);
    EXPECT_GT(r.lo, -1e-8);
    EXPECT_LT(r.hi, 1 + 1e-8);
    EXPECT_LT(r.mass, 1e-10);
    previous = r.l1;
  }
}

// A melt pool at rest under air (interface through the middle of a cell row, surface tension on):
// the initial pressure (FlowSolver::initialize_pressure) must be the hydrostatic one, and 100 steps
// must leave the fluid at rest: gravity, pressure and CSF are balanced on the faces, so what remains
// is solver tolerance.
TEST(FluidFlow, MeltPoolAtRestStaysAtRest) {
  const int n = 20;
  const double h = 1e-3, g = 9.81;
  for (int nz : {1, 4}) {  // quasi-2D (slip front and back) and 3D (no-slip walls all round)
    FlowSettings s;
    s.gravity = Vec3(0, -g, 0);
    s.fluid.surface_tension = 0.03;
    if (nz == 1) s.boundary.sides[4].kind = s.boundary.sides[5].kind = SideKind::slip;
    FlowSolver f(make_grid(n, n, nz, h), s);
    const double level = 10.5 * h;
    const Grid& grid = f.topology().grid();
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
          f.state.alpha[grid.index(i, j, k)] = std::clamp((level - j * h) / h, 0.0, 1.0);
    const std::vector<double> alpha0 = f.state.alpha;
    const double volume0 = f.melt_volume();
    f.initialize_pressure();
    const auto& fl = s.fluid;
    // p(bottom row) - p(top row), continuous hydrostatics between the two cell centres
    const double dp_exact =
        g * (fl.melt_density * (level - 0.5 * h) + fl.air_density * ((n - 0.5) * h - level));
    auto dp_now = [&] {
      return f.state.p[grid.index(n / 2, 0, nz / 2)] - f.state.p[grid.index(n / 2, n - 1, nz / 2)];
    };
    const double dp_init = dp_now();
    double t = 0;
    for (int step = 0; step < 100; ++step) {
      const double dt = f.max_time_step();
      f.step(dt);
      t += dt;
    }
    double umax = 0, dalpha = 0;
    for (int d = 0; d < 3; ++d) umax = std::max(umax, max_abs(f.state.u[d]));
    for (std::size_t c = 0; c < alpha0.size(); ++c)
      dalpha = std::max(dalpha, std::abs(f.state.alpha[c] - alpha0[c]));
    const double dp = dp_now();
    std::printf(
        "pool at rest (nz = %d) after %.3f s: max |u| = %.2e m/s, max |d alpha| = %.2e, hydrostatic dp "
        "error %.2e (initial %.2e), volume error %.2e\n",
        nz, t, umax, dalpha, std::abs(dp - dp_exact) / dp_exact, std::abs(dp_init - dp_exact) / dp_exact,
        std::abs(f.melt_volume() - volume0) / volume0);
    EXPECT_LT(std::abs(dp_init - dp_exact) / dp_exact, 1e-3);
    EXPECT_LT(umax, 1e-8);
    EXPECT_LT(dalpha, 1e-8);
    EXPECT_LT(std::abs(dp - dp_exact) / dp_exact, 1e-3);
    EXPECT_LT(std::abs(f.melt_volume() - volume0) / volume0, 1e-10);
  }
}

// The same pool started from p = 0 (no initial pressure): the static pressure split finds the
// hydrostatic pressure in the first step, so the melt hardly moves.
TEST(FluidFlow, MeltPoolFindsItsPressure) {
  const int n = 20;
  const double h = 1e-3, g = 9.81;
  FlowSettings s;
  s.gravity = Vec3(0, -g, 0);
  s.boundary.sides[4].kind = s.boundary.sides[5].kind = SideKind::slip;
  FlowSolver f(make_grid(n, n, 1, h), s);
  const Grid& grid = f.topology().grid();
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      f.state.alpha[grid.index(i, j, 0)] = std::clamp((10.5 * h - j * h) / h, 0.0, 1.0);
  double umax = 0;
  for (int step = 0; step < 20; ++step) {
    f.step(f.max_time_step());
    for (int d = 0; d < 2; ++d) umax = std::max(umax, max_abs(f.state.u[d]));
  }
  const double dp = f.state.p[grid.index(n / 2, 0, 0)] - f.state.p[grid.index(n / 2, n - 1, 0)];
  const double dp_exact = g * (s.fluid.melt_density * 10 * h + s.fluid.air_density * 9 * h);
  std::printf("pool from p = 0: max |u| over 20 steps %.2e m/s, hydrostatic dp error %.2e\n", umax,
              std::abs(dp - dp_exact) / dp_exact);
  EXPECT_LT(umax, 1e-8);
  EXPECT_LT(std::abs(dp - dp_exact) / dp_exact, 1e-6);
}

// Laplace pressure of a cylindrical drop (CSF, Eq. 17): p_in - p_out = sigma / R in 2D. Curvature
// from a smeared alpha is the weak point of CSF, so the bound is loose (10 %; measured 6 %). The
// spurious currents it drives are the known CSF ones, ~1e-3 of the capillary speed sigma / mu
// (bound 1e-2): 0.1 m/s for water, but ~1e-7 m/s for the 1e3 Pa s melt.
TEST(FluidFlow, DropLaplacePressure) {
  const int n = 40;
  const double L = 0.02, h = L / n, R = 0.25 * L, sigma = 0.07;
  FlowSettings s;
  s.gravity = Vec3::Zero();
  s.fluid = {1000, 1e-3, 1, 1.8e-5, sigma};  // water-like, so the drop can move
  s.boundary.sides[4].kind = s.boundary.sides[5].kind = SideKind::slip;
  FlowSolver f(make_grid(n, n, 1, h), s);
  const Grid& g = f.topology().grid();
  f.state.alpha = cell_average(g, [&](double x, double y) { return std::hypot(x - L / 2, y - L / 2) < R; });
  for (int step = 0; step < 20; ++step) f.step(f.max_time_step());
  const double dp = f.state.p[g.index(n / 2, n / 2, 0)] - f.state.p[g.index(1, 1, 0)];
  double umax = 0;
  for (int d = 0; d < 2; ++d) umax = std::max(umax, max_abs(f.state.u[d]));
  std::printf("drop: dp = %.3f Pa, sigma / R = %.3f Pa (error %.2e), spurious |u| %.2e m/s = %.1e sigma/mu\n",
              dp, sigma / R, std::abs(dp - sigma / R) / (sigma / R), umax, umax / (sigma / 1e-3));
  EXPECT_NEAR(dp, sigma / R, 0.1 * sigma / R);
  EXPECT_LT(umax, 1e-2 * sigma / 1e-3);
}

// Drag relaxation in a periodic box (no walls, no gravity): eps rho du/dt = K (u_p - u), so
// u = u_p (1 - exp(-t K / (eps rho))). Implicit drag with dt = tau / 200.
TEST(FluidFlow, DragRelaxesToParticleVelocity) {
  FlowSettings s;
  s.gravity = Vec3::Zero();
  for (auto& side : s.boundary.sides) side.kind = SideKind::periodic;
  FlowSolver f(make_grid(4, 4, 4, 1e-3), s);
  const double eps = 0.5, K = 1e4, up = 0.1, rho = s.fluid.melt_density;
  std::fill(f.state.alpha.begin(), f.state.alpha.end(), 1.0);
  std::fill(f.inputs.eps.begin(), f.inputs.eps.end(), eps);
  std::fill(f.inputs.drag.begin(), f.inputs.drag.end(), K);
  std::fill(f.inputs.particle_velocity.begin(), f.inputs.particle_velocity.end(), Vec3(up, 0, 0));
  const double tau = eps * rho / K, dt = tau / 200;
  for (int n = 0; n < 200; ++n) f.step(dt);
  const double exact = up * (1 - std::exp(-1.0));
  const double u = f.cell_velocity(1, 2, 3).x();
  std::printf("drag relaxation at t = tau: u = %.6f, exact %.6f (error %.2e)\n", u, exact,
              std::abs(u - exact) / exact);
  EXPECT_LT(std::abs(u - exact) / exact, 1e-2);
}

// Melting particles in a cell (Eq. 15 source with eps): the particles shrink (eps grows by the melt
// volume) while melt appears; continuity then needs no flow, the melt volume grows by S t / rho_l
// and alpha stays within [0, 1]. Elsewhere a "particle" moves through the melt (eps dips where it
// is): the displaced melt flows (and lifts the interface ahead of it), alpha stays 1 inside the
// pool and no melt is lost.
TEST(FluidFlow, MeltSourceAndMovingVoidFractionKeepTheBooks) {
  const int n = 20;
  const double h = 1e-3;
  FlowSettings s;
  s.gravity = Vec3::Zero();
  s.boundary.sides[4].kind = s.boundary.sides[5].kind = SideKind::slip;
  FlowSolver f(make_grid(n, n, 1, h), s);
  const Grid& g = f.topology().grid();
  const double rho = s.fluid.melt_density, vol = g.cell_volume();
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) f.state.alpha[g.index(i, j, 0)] = j < 14 ? 1.0 : 0.0;
  const std::size_t melting = g.index(3, 17, 0);  // in the air
  const double source = 1e-6;                     // kg/s
  double eps_melting = 0.4;
  auto moving_eps = [&](int i, int j, double t) {  // a particle crossing the melt along x
    const double x = (i + 0.5) * h, y = (j + 0.5) * h, xp = (7 + 5 * t / 0.05) * h, yp = 7 * h;
    // 1.5 cells wide, 7 from the walls: the grid's sum of eps stays constant (to 1e-10) as it moves
    const double r2 = ((x - xp) * (x - xp) + (y - yp) * (y - yp)) / (2.25 * h * h);
    return 1 - 0.5 * std::exp(-r2);
  };
  auto set_eps = [&](double t) {
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) f.inputs.eps[g.index(i, j, 0)] = moving_eps(i, j, t);
    f.inputs.eps[melting] = eps_melting;
  };
  set_eps(0);
  f.step(1e-4);  // the first step takes eps as it is
  const double volume0 = f.melt_volume();
  const double dt = 5e-4;
  double t = 0, lo = 1, hi = 0;
  f.inputs.melt_source[melting] = source;
  for (int step = 0; step < 100; ++step) {
    t += dt;
    eps_melting += source * dt / (rho * vol);  // solid density = melt density
    set_eps(t);
    f.step(dt);
    for (double a : f.state.alpha) lo = std::min(lo, a), hi = std::max(hi, a);
  }
  double melt_alpha_min = 1;  // below the interface row (which moves with the displaced melt)
  for (int j = 0; j < 13; ++j)
    for (int i = 0; i < n; ++i) melt_alpha_min = std::min(melt_alpha_min, f.state.alpha[g.index(i, j, 0)]);
  const double expected = volume0 + source * t / rho;
  std::printf("melt books: volume error %.2e, alpha in [%.2e, 1 + %.2e], melt-region alpha >= 1 - %.2e\n",
              std::abs(f.melt_volume() - expected) / expected, lo, hi - 1, 1 - melt_alpha_min);
  EXPECT_LT(std::abs(f.melt_volume() - expected) / expected, 1e-10);
  EXPECT_GT(lo, -1e-8);
  EXPECT_LT(hi, 1 + 1e-8);
  EXPECT_GT(melt_alpha_min, 1 - 1e-6);
}

TEST(FluidFlow, BadSettingsAreRejected) {
  const Grid g = make_grid(4, 4, 1, 1e-3);
  FlowSettings s;
  s.fluid.melt_density = -1;
  EXPECT_THROW(FlowSolver(g, s), std::invalid_argument);
  s = FlowSettings();
  s.courant = 0;
  EXPECT_THROW(FlowSolver(g, s), std::invalid_argument);
  s = FlowSettings();
  s.boundary.sides[0].kind = SideKind::periodic;  // only one side
  EXPECT_THROW(FlowSolver(g, s), std::invalid_argument);
  FlowSolver f(g, FlowSettings());
  EXPECT_THROW(f.step(0), std::invalid_argument);
  f.inputs.eps[3] = 0;  // a fluid cell without fluid
  EXPECT_THROW(f.step(1e-3), std::invalid_argument);
  f.inputs.eps[3] = 1;
  f.inputs.drag.resize(2);
  EXPECT_THROW(f.step(1e-3), std::invalid_argument);
}

// The multigrid preconditioner against IC(0) on the projection's kind of system, div(grad p / rho)
// for water under air with a wavy surface (rho 1000 and 1, face coefficient 1 / mean rho): odd
// grid sizes (aggregates cut at the edges), a solid block (inactive rows), no Dirichlet row
// (singular). Same solution, and far fewer iterations.
namespace {
// A pure Neumann 7-point system on the fluid cells of an nx x ny x nz grid (solid(i, j, k) cells
// left out), face coefficient coefficient(r, s), and right-hand side rhs(i, j, k).
StencilMatrix neumann_laplacian(int nx, int ny, int nz, const std::function<bool(int, int, int)>& solid,
                                const std::function<double(int, int)>& coefficient,
                                const std::function<double(int, int, int)>& rhs, std::vector<double>& b) {
  StencilMatrix a;
  a.resize(std::size_t(nx) * ny * nz);
  a.dims = {nx, ny, nz};
  b.assign(a.diag.size(), 0.0);
  auto index = [&](int i, int j, int k) { return (k * ny + j) * nx + i; };
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        if (solid(i, j, k)) continue;
        const int r = index(i, j, k);
        a.active.push_back(r);
        a.diag[r] = 0;
        const std::array<int, 3> c{i, j, k}, n{nx, ny, nz};
        for (int m = 0; m < 6; ++m) {
          std::array<int, 3> q = c;
          q[m / 2] += m % 2 ? 1 : -1;
          if (q[m / 2] < 0 || q[m / 2] >= n[m / 2] || solid(q[0], q[1], q[2])) continue;
          const int s = index(q[0], q[1], q[2]);
          a.nbr[r][m] = s;
          a.off[r][m] = -coefficient(r, s);
          a.diag[r] += coefficient(r, s);
        }
        b[r] = rhs(i, j, k);
      }
  return a;
}
}  // namespace

TEST(FluidFlow, MultigridMatchesIncompleteCholesky) {
  const int nx = 65, ny = 33, nz = 5;
  auto solid = [](int i, int j, int) { return i >= 10 && i < 15 && j >= 5 && j < 9; };
  auto rho = [&](int r) {
    const int i = r % nx, j = (r / nx) % ny, k = r / (nx * ny);
    return j + 0.5 < 7 + 3 * std::sin(0.4 * i) * std::cos(0.9 * k) ? 1000.0 : 1.0;
  };
  auto coefficient = [&](int r, int s) { return 2 / (rho(r) + rho(s)); };
  std::vector<double> b;
  // the solver removes the mean of b
  const StencilMatrix a = neumann_laplacian(nx, ny, nz, solid, coefficient, [](int i, int j, int k) {
    return std::sin(0.3 * i) * std::cos(0.5 * j) + 0.1 * k;
  }, b);
  std::vector<double> x_ic(b.size(), 0.0), x_mg(b.size(), 0.0);
  ConjugateGradient cg(b.size());
  cg.tolerance = 1e-12;
  const SolveReport ic = cg.solve(a, b, x_ic, true);
  cg.preconditioner = Preconditioner::multigrid;
  const SolveReport mg = cg.solve(a, b, x_mg, true);
  double mean = 0, scale = 0, diff = 0;
  for (int r : a.active) mean += (x_mg[r] - x_ic[r]) / double(a.active.size());
  for (int r : a.active) {
    scale = std::max(scale, std::abs(x_ic[r]));
    diff = std::max(diff, std::abs(x_mg[r] - x_ic[r] - mean));
  }
  std::printf("multigrid: %d iterations, IC(0) %d; max difference %.2e of max |x|\n", mg.iterations, ic.iterations,
              diff / scale);
  ASSERT_TRUE(ic.converged);
  ASSERT_TRUE(mg.converged);
  EXPECT_LT(diff / scale, 1e-9);
  EXPECT_LT(mg.iterations, ic.iterations / 3);
}

// Solids that cut a closed pocket (2 x 2 x 2 cells: one whole multigrid aggregate) and a single
// cell off the main region: three null vectors, one a cell with an equation of its own (diag 1, as
// FlowSolver gives it). Both preconditioners converge, from a warm start that is off in the
// cut-off cell, and the solution satisfies every region's equations (the apparatus in flow mode
// stopped on NaN when the stamp cut off such a pocket: a zero coarse row).
TEST(FluidFlow, PressureSolveWithClosedPocketsConverges) {
  const int nx = 16, ny = 16, nz = 8;
  auto in_box = [](int i, int j, int k, int lo, int hi) {
    return i >= lo && i < hi && j >= lo && j < hi && k >= lo && k < hi;
  };
  // pocket: cells 4..5 in a solid shell 3..6; lone cell (11, 11, 5) in a shell 10..12
  auto pocket = [&](int i, int j, int k) { return in_box(i, j, k, 4, 6); };
  auto lone = [](int i, int j, int k) { return i == 11 && j == 11 && k == 5; };
  auto solid = [&](int i, int j, int k) {
    const bool shell1 = in_box(i, j, k, 3, 7) && !pocket(i, j, k);
    const bool shell2 = i >= 10 && i <= 12 && j >= 10 && j <= 12 && k >= 4 && k <= 6 && !lone(i, j, k);
    return shell1 || shell2;
  };
  std::vector<double> b;
  StencilMatrix a = neumann_laplacian(nx, ny, nz, solid, [](int r, int s) { return 1.0 + 0.5 * ((r + s) % 3); },
                                      [&](int i, int j, int k) {
                                        return lone(i, j, k) ? 0.0 : std::sin(0.7 * i + 0.3 * j) * std::cos(0.4 * k);
                                      }, b);
  const int lone_row = (5 * ny + 11) * nx + 11;
  a.diag[lone_row] = 1;  // FlowSolver's equation for a cell without open faces: dp = 0
  std::vector<int> group(a.diag.size(), -1);
  for (int r : a.active) {
    const int i = r % nx, j = (r / nx) % ny, k = r / (nx * ny);
    group[r] = lone(i, j, k) ? -1 : pocket(i, j, k) ? 1 : 0;
  }
  for (auto pre : {Preconditioner::incomplete_cholesky, Preconditioner::multigrid}) {
    std::vector<double> x(b.size(), 0.0);
    x[lone_row] = 1e3;  // the warm start of a cell that was just cut off
    ConjugateGradient cg(b.size());
    cg.tolerance = 1e-12;
    cg.preconditioner = pre;
    const SolveReport rep = cg.solve(a, b, x, NullSpace{true, &group, 2});
    ASSERT_TRUE(rep.converged) << "residual " << rep.residual << " after " << rep.iterations;
    // A x against b with each region's mean of b removed (what a closed region can take)
    std::array<double, 2> mean{0, 0}, count{0, 0};
    for (int r : a.active)
      if (group[r] >= 0) mean[group[r]] += b[r], count[group[r]] += 1;
    std::vector<double> ax(b.size(), 0.0);
    a.multiply(x, ax);
    double worst = 0, scale = 0;
    for (int r : a.active) {
      const double target = group[r] >= 0 ? b[r] - mean[group[r]] / count[group[r]] : b[r];
      worst = std::max(worst, std::abs(ax[r] - target));
      scale = std::max(scale, std::abs(target));
      ASSERT_TRUE(std::isfinite(x[r]));
    }
    EXPECT_LT(worst, 1e-9 * scale);
    EXPECT_NEAR(x[lone_row], 0.0, 1e-6);
  }
}
