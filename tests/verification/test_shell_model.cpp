// The multi-shell particle model (solver/heat/shell_model.hpp) against: the Crank series for a
// sphere with surface exchange (eq. 6.40) and with a fixed surface temperature; an independent fine
// enthalpy-method solver for a melting sphere (reference/enthalpy_sphere.hpp); the linear melting
// law for T0 = Tm; its own energy books; the shell-number ordering of the paper's Fig. 5.
// Figures are printed (and recorded as test properties) so that docs/heat.md can quote them.
#include <meltsim/solver/heat/shell_model.hpp>

#include "reference/crank_sphere.hpp"
#include "reference/enthalpy_sphere.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

using meltsim::solver::heat::ShellMaterial;
using meltsim::solver::heat::ShellModel;
using meltsim::solver::heat::ShellStep;
using meltsim::test::CrankSphere;
using meltsim::test::EnthalpySphere;

namespace {
// Polypropylene (examples/materials/pp-moplen-rp210g.json), R0 = 1.75 mm.
constexpr double kRho = 900, kK = 0.2, kC = 2000, kTm = 418.15, kL = 80e3, kR0 = 1.75e-3;
constexpr double kAlpha = kK / (kRho * kC);
constexpr double kTau = kR0 * kR0 / kAlpha;  // s, R0^2 / alpha = 27.6 s
// The melting environment: initial 403.15 K, air at 473.15 K, h = 100 W/(m^2 K) (Bi = 0.875):
// melting takes ~24 s.
constexpr double kT0 = 403.15, kTinf = 473.15, kH = 100;

ShellMaterial pp(double tm = kTm) { return {kRho, kK, kC, tm, kL, 0.1}; }

void record(const std::string& key, double value) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", value);
  ::testing::Test::RecordProperty(key, buf);
}

// ---------------------------------------------------------------------------------------------
// 1. Crank eq. 6.40. theta = (T - T_inf) / (T0 - T_inf): errors are in theta, i.e. fractions of the
// initial temperature difference. Relative errors |theta - exact| / exact are taken at the check
// Fourier numbers 0.05, 0.1, 0.2, 0.5, 1, all of them, even where theta is already small (3e-5 at
// Fo = 1 for a fixed surface temperature); the absolute error is the largest over every step with
// Fo >= 0.01.
struct CrankErrors {
  double mean_rel = 0, centre_rel = 0, mean_abs = 0, centre_abs = 0;
};

constexpr int kCrankShells = 20;
constexpr double kCrankDfo = 1e-4;  // dt = 1e-4 R^2/alpha = 2.8 ms here; 3e-4 is not enough (see docs/heat.md)

// Bi <= 0: fixed surface temperature, approached with h = 1e12 W/(m^2 K) (Bi ~ 1e10).
CrankErrors crank_run(double bi, int shells, double dfo) {
  const double t0 = 300, tinf = 400;
  ShellModel model(pp(1e6), shells);  // Tm far above: no melting
  model.add(kR0, t0);
  const CrankSphere exact(bi);
  const double h = bi > 0 ? bi * kK / kR0 : 1e12;
  const std::vector<double> check = {0.05, 0.1, 0.2, 0.5, 1.0};
  CrankErrors e;
  const long steps = std::lround(check.back() / dfo);
  std::size_t next = 0;
  for (long s = 1; s <= steps; ++s) {
    model.advance(0, dfo * kTau, 0.0, h, tinf);
    const double fo = s * dfo;
    const double mean = (model.mean_temperature(0) - tinf) / (t0 - tinf);
    const double centre = (model.centre_temperature(0) - tinf) / (t0 - tinf);
    const double em = exact.mean(fo), ec = exact.centre(fo);
    if (fo >= 0.01) {
      e.mean_abs = std::max(e.mean_abs, std::abs(mean - em));
      e.centre_abs = std::max(e.centre_abs, std::abs(centre - ec));
    }
    if (next < check.size() && std::abs(fo - check[next]) < 0.5 * dfo) {
      std::printf("  Bi %-5s Fo %-4g theta_mean %.6f (series %.6f, rel %+.2e)  theta_centre %.6f (series %.6f, rel %+.2e)\n",
                  bi > 0 ? std::to_string(bi).substr(0, 4).c_str() : "inf", fo, mean, em, (mean - em) / em, centre, ec,
                  (centre - ec) / ec);
      e.mean_rel = std::max(e.mean_rel, std::abs(mean - em) / em);
      e.centre_rel = std::max(e.centre_rel, std::abs(centre - ec) / ec);
      ++next;
    }
  }
  return e;
}

void expect_crank(double bi, const std::string& name) {
  const CrankErrors e = crank_run(bi, kCrankShells, kCrankDfo);
  std::printf("Crank %s, %d shells, dFo %g: max rel error mean %.2e centre %.2e; max abs error mean %.2e centre %.2e\n",
              name.c_str(), kCrankShells, kCrankDfo, e.mean_rel, e.centre_rel, e.mean_abs, e.centre_abs);
  record("mean_rel_" + name, e.mean_rel), record("centre_rel_" + name, e.centre_rel);
  record("mean_abs_" + name, e.mean_abs), record("centre_abs_" + name, e.centre_abs);
  EXPECT_LT(e.mean_rel, 0.005);
  EXPECT_LT(e.centre_rel, 0.005);
  EXPECT_LT(e.mean_abs, 0.005);
  EXPECT_LT(e.centre_abs, 0.005);
}
}  // namespace

TEST(ShellModelCrank, EigenvaluesSolveTheirEquation) {
  // The reference itself: 1 - z cot z = Bi, one root per ((n-1) pi, n pi); Bi = 1 gives z_1 = pi/2.
  for (double bi : {0.1, 1.0, 10.0}) {
    const CrankSphere s(bi);
    for (int n = 1; n <= 50; ++n) {
      const double z = s.eigenvalue(n);
      EXPECT_GT(z, (n - 1) * std::numbers::pi);
      EXPECT_LT(z, n * std::numbers::pi);
      EXPECT_NEAR(1 - z / std::tan(z), bi, 1e-9 * std::max(1.0, z * z)) << "Bi " << bi << " n " << n;
    }
  }
  EXPECT_NEAR(CrankSphere(1.0).eigenvalue(1), std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(CrankSphere(1.0).mean(0.0), 1.0, 1e-8);  // weights sum to 1 (tail beyond 200 terms ~3e-9)
}

TEST(ShellModelCrank, BiotPointOne) { expect_crank(0.1, "bi0.1"); }
TEST(ShellModelCrank, BiotOne) { expect_crank(1.0, "bi1"); }
TEST(ShellModelCrank, BiotTen) { expect_crank(10.0, "bi10"); }
TEST(ShellModelCrank, FixedSurfaceTemperature) { expect_crank(0.0, "dirichlet"); }

TEST(ShellModelCrank, ErrorShrinksWithShellsAndStep) {
  // Second order in dr, first in dt: 40 shells at a 10x smaller step are clearly better at Bi = 10.
  const CrankErrors coarse = crank_run(10.0, 20, 1e-4), fine = crank_run(10.0, 40, 1e-5);
  std::printf("Bi 10: 20 shells dFo 1e-4: mean %.2e centre %.2e; 40 shells dFo 1e-5: mean %.2e centre %.2e\n",
              coarse.mean_rel, coarse.centre_rel, fine.mean_rel, fine.centre_rel);
  EXPECT_LT(fine.mean_rel, 0.6 * coarse.mean_rel);
  EXPECT_LT(fine.centre_rel, 0.6 * coarse.centre_rel);
}

// ---------------------------------------------------------------------------------------------
namespace {
struct MeltRun {
  std::vector<double> time, radius;  // after every step, while the particle exists
  double onset = -1, melt_time = -1;  // s: first melting step; radius below r_min R0 (interpolated)
  double heat_in = 0, removal_heat = 0, sensible = 0, latent = 0, melted = 0;
  double enthalpy_start = 0, enthalpy_end = 0, mass0 = 0;
};

constexpr double kTref = 273.15;  // for the enthalpy books

MeltRun melt_run(int shells, double dt, double t0, double q_in = 0.0, double t_max = 200) {
  const double h = kH, tinf = kTinf;
  ShellModel model(pp(), shells);
  model.add(kR0, t0);
  MeltRun run;
  run.mass0 = model.mass(0);
  run.enthalpy_start = model.enthalpy(0, kTref);
  double time = 0, r_prev = kR0;  // time: at the start of the step
  const double r_stop = model.material().r_min * kR0;
  while (time < t_max) {
    const ShellStep s = model.advance(0, dt, q_in, h, tinf);
    run.heat_in += s.heat_in, run.removal_heat += s.removal_heat;
    run.sensible += s.sensible, run.latent += s.latent, run.melted += s.melted_mass;
    if (s.melting && run.onset < 0) run.onset = time;
    if (s.removed) {  // s.radius: where this step's melting took it, below r_min R0
      run.melt_time = time + dt * (r_prev - r_stop) / (r_prev - s.radius);
      break;
    }
    time += dt;
    run.time.push_back(time), run.radius.push_back(s.radius);
    r_prev = s.radius;
  }
  run.enthalpy_end = model.enthalpy(0, kTref);
  return run;
}
}  // namespace

// 2. Against the fine enthalpy-method reference (independent code), 10 shells.
TEST(ShellModelMelting, TenShellsFollowTheFineEnthalpyReference) {
  EnthalpySphere ref;
  ref.radius = kR0, ref.density = kRho, ref.conductivity = kK, ref.heat_capacity = kC;
  ref.melting_temperature = kTm, ref.latent_heat = kL, ref.initial_temperature = kT0;
  ref.h = kH, ref.fluid_temperature = kTinf, ref.r_min = 0.1, ref.sample_interval = 0.01;
  ref.cells = 1000;
  const EnthalpySphere::Result fine = ref.run();
  ref.cells = 500;
  const EnthalpySphere::Result half = ref.run();
  ASSERT_GT(fine.melt_time, 0);
  ASSERT_GT(half.melt_time, 0);

  // The reference is converged: 500 and 1000 cells agree far better than the 1 % asked of the model.
  double ref_dr = 0;
  for (std::size_t k = 0; k < std::min(fine.time.size(), half.time.size()); ++k)
    ref_dr = std::max(ref_dr, std::abs(fine.radius[k] - half.radius[k]) / kR0);
  const double ref_dt = std::abs(fine.melt_time - half.melt_time) / fine.melt_time;
  std::printf("reference 1000 cells: dt %.3g s, onset %.4f s, melting time %.4f s; 500 cells: onset %.4f s, "
              "melting time %.4f s\n", fine.dt, fine.onset_time, fine.melt_time, half.onset_time, half.melt_time);
  std::printf("reference 500 vs 1000 cells: max radius difference %.2e R0, melting time %.2e; energy residual %.1e J of %.4f J\n",
              ref_dr, ref_dt, fine.energy_residual, fine.heat_in);
  EXPECT_LT(ref_dr, 1e-3);
  EXPECT_LT(ref_dt, 1e-3);
  EXPECT_LT(std::abs(fine.energy_residual), 1e-9 * fine.heat_in);

  for (double dt : {1e-3, 1e-2}) {
    const MeltRun m = melt_run(10, dt, kT0);
    ASSERT_GT(m.melt_time, 0);
    // Radius at the reference's sample times (linear in the model's steps), until either is below r_min.
    double max_dr = 0;
    for (std::size_t k = 1; k < fine.time.size(); ++k) {
      const double t = fine.time[k];
      if (t > m.time.back()) break;
      const auto it = std::lower_bound(m.time.begin(), m.time.end(), t);
      const std::size_t j = it - m.time.begin();
      const double r_model = j == 0 ? kR0 + (m.radius[0] - kR0) * t / m.time[0]
                                    : m.radius[j - 1] + (m.radius[j] - m.radius[j - 1]) * (t - m.time[j - 1]) /
                                                            (m.time[j] - m.time[j - 1]);
      max_dr = std::max(max_dr, std::abs(r_model - fine.radius[k]) / kR0);
    }
    const double melt_err = (m.melt_time - fine.melt_time) / fine.melt_time;
    std::printf("10 shells, dt %g s: onset %.4f s (reference %.4f), melting time %.4f s (reference %.4f, %+.2e); "
                "max radius error %.2e R0\n", dt, m.onset, fine.onset_time, m.melt_time, fine.melt_time, melt_err, max_dr);
    const std::string tag = dt < 5e-3 ? "dt1ms" : "dt10ms";
    record("radius_error_R0_" + tag, max_dr), record("melt_time_error_" + tag, melt_err);
    EXPECT_LT(max_dr, 0.01) << "dt " << dt;
    EXPECT_LT(std::abs(melt_err), 0.01) << "dt " << dt;
  }
  for (int n : {1, 3, 20}) {  // for the docs: how the shell count matters
    const MeltRun m = melt_run(n, 1e-3, kT0);
    std::printf("%2d shells, dt 1 ms: onset %.4f s, melting time %.4f s (%+.2e against the reference)\n", n, m.onset,
                m.melt_time, (m.melt_time - fine.melt_time) / fine.melt_time);
  }
}

// 3. No subcooling: all heat melts, R = R0 - h (T_inf - Tm) t / (rho L).
TEST(ShellModelMelting, AtTheMeltingTemperatureTheRadiusFallsLinearly) {
  const double rate = kH * (kTinf - kTm) / (kRho * kL);  // m/s
  for (int n : {1, 3, 10}) {
    const MeltRun m = melt_run(n, 1e-3, kTm);
    ASSERT_GT(m.melt_time, 0);
    double max_dr = 0;
    for (std::size_t k = 0; k < m.time.size(); ++k)
      max_dr = std::max(max_dr, std::abs(m.radius[k] - (kR0 - rate * m.time[k])) / kR0);
    const double t_exact = 0.9 * kR0 / rate;
    std::printf("T0 = Tm, %2d shells, dt 1 ms: max |R - linear law| %.2e R0; time to 0.1 R0 %.4f s (law %.4f s, %+.2e)\n",
                n, max_dr, m.melt_time, t_exact, (m.melt_time - t_exact) / t_exact);
    record("linear_law_error_R0_n" + std::to_string(n), max_dr);
    EXPECT_LT(max_dr, 1e-3) << n << " shells";
    EXPECT_NEAR(m.melt_time, t_exact, 1e-3 * t_exact) << n << " shells";
  }
}

// 4. The books: heat in == sensible + latent, over a whole run (contact heat and convection).
TEST(ShellModelMelting, EnergyBooksCloseOverAWholeMeltingRun) {
  for (int n : {1, 3, 10}) {
    const MeltRun m = melt_run(n, 1e-3, kT0, 0.02);  // plus 20 mW of contact heat
    ASSERT_GT(m.melt_time, 0);
    const double in = m.heat_in + m.removal_heat;
    // From the step results, and independently from the particle's enthalpy: the melt leaves with
    // c (Tm - T_ref) + L per kg, the particle ends with nothing.
    const double books = std::abs(in - (m.sensible + m.latent)) / m.heat_in;
    const double enthalpy = m.enthalpy_end - m.enthalpy_start + m.melted * (kC * (kTm - kTref) + kL);
    const double via_enthalpy = std::abs(in - enthalpy) / m.heat_in;
    const double mass = std::abs(m.melted - m.mass0) / m.mass0;
    std::printf("%2d shells: heat in %.6f J, removal heat %.3e J (%.2e of it); |in - (sensible + latent)| %.1e, "
                "via enthalpy %.1e (relative); melted mass - initial %.1e\n",
                n, m.heat_in, m.removal_heat, m.removal_heat / m.heat_in, books, via_enthalpy, mass);
    record("books_n" + std::to_string(n), books), record("books_enthalpy_n" + std::to_string(n), via_enthalpy);
    EXPECT_LT(books, 1e-9) << n;
    EXPECT_LT(via_enthalpy, 1e-9) << n;
    EXPECT_LT(mass, 1e-11) << n;  // the mass follows the radius, rounded at each step
    EXPECT_EQ(m.enthalpy_end, 0.0);
    EXPECT_GT(m.removal_heat, 0.0);  // the subcooled rest below r_min needed heat to become melt
  }
}

// 5. The paper's Fig. 5: one shell (lumped: melts only once all of it is at Tm) starts melting
// later than three. Three shells start too early (their thick outer half shell over-insulates the
// surface) but melt in about the same time as ten.
TEST(ShellModelMelting, OneShellStartsMeltingLaterThanThree) {
  const MeltRun one = melt_run(1, 1e-3, kT0), three = melt_run(3, 1e-3, kT0), ten = melt_run(10, 1e-3, kT0);
  std::printf("melting starts at %.3f s (1 shell), %.3f s (3 shells), %.3f s (10 shells); completes (0.1 R0) at "
              "%.3f, %.3f, %.3f s\n", one.onset, three.onset, ten.onset, one.melt_time, three.melt_time, ten.melt_time);
  record("onset_n1", one.onset), record("onset_n3", three.onset), record("onset_n10", ten.onset);
  EXPECT_GT(one.onset, 2 * three.onset);
  EXPECT_LT(std::abs(three.melt_time - ten.melt_time), 0.01 * ten.melt_time);
}

// Bookkeeping of the arrays: permute and remove keep each particle's own state; advancing one
// particle leaves the others alone.
TEST(ShellModelArrays, PermuteRemoveAndAdvanceKeepEachParticlesState) {
  ShellModel model(pp(), 4);
  for (int i = 0; i < 5; ++i) model.add(1e-3 * (1 + i), 300 + i);
  for (int s = 0; s < 100; ++s) model.advance(2, 0.01, 0.0, 500, kTinf);
  const double t2 = model.surface_temperature(2), c2 = model.centre_temperature(2);
  EXPECT_GT(t2, c2);
  for (std::size_t i : {0, 1, 3, 4}) {
    EXPECT_DOUBLE_EQ(model.mean_temperature(i), 300.0 + i);
    EXPECT_EQ(model.radius(i), 1e-3 * (1 + i));
  }
  model.permute({4, 2, 0, 3, 1});  // new k = old order[k]
  EXPECT_EQ(model.initial_radius(1), 3e-3);
  EXPECT_EQ(model.surface_temperature(1), t2);
  EXPECT_EQ(model.centre_temperature(1), c2);
  EXPECT_DOUBLE_EQ(model.mean_temperature(0), 304.0);
  EXPECT_EQ(model.remove({1, 0, 0, 1, 0}), 2u);
  ASSERT_EQ(model.size(), 3u);
  EXPECT_EQ(model.initial_radius(0), 3e-3);
  EXPECT_EQ(model.centre_temperature(0), c2);
  EXPECT_DOUBLE_EQ(model.mean_temperature(1), 300.0);
  EXPECT_DOUBLE_EQ(model.mean_temperature(2), 301.0);
  EXPECT_THROW(ShellModel(pp(), 0), std::invalid_argument);
  EXPECT_THROW(ShellModel(pp(), 201), std::invalid_argument);
  EXPECT_THROW(model.add(1e-3, kTm + 1), std::invalid_argument);
}

// advance(i) touches only particle i and the stack: an OpenMP loop over particles gives bit-for-bit
// the serial result.
TEST(ShellModelArrays, ParallelAdvanceEqualsSerial) {
  auto run = [](bool parallel) {
    ShellModel model(pp(), 10);
    const int count = 2000;
    for (int i = 0; i < count; ++i) model.add(kR0 * (0.5 + 0.5 * (i % 7) / 6.0), kT0 + (i % 5));
    int melting = 0;
    for (int step = 0; step < 40; ++step) {  // 2 s: heating, then melting
#pragma omp parallel for schedule(static) reduction(+ : melting) if (parallel)
      for (int i = 0; i < count; ++i) melting += model.advance(i, 0.05, 1e-3 * (i % 3), kH, kTinf + 20).melting;
    }
    EXPECT_GT(melting, 0);
    std::vector<double> state;
    for (int i = 0; i < count; ++i) state.push_back(model.radius(i)), state.push_back(model.mean_temperature(i));
    return state;
  };
  EXPECT_EQ(run(false), run(true));
}

// The batch path for lumped particles (ThermalSystem's common case) gives what advance() gives,
// bit for bit, for the particles that stay solid, and leaves the others (reaching Tm, molten) to
// advance(): the same state either way, step after step, through heating and melting.
TEST(ShellModelArrays, LumpedBatchEqualsAdvance) {
  const int count = 500;
  ShellModel one(pp(), 1), batch(pp(), 1);
  for (int i = 0; i < count; ++i) {
    const double r = kR0 * (0.5 + 0.5 * (i % 7) / 6.0), t = kT0 + (i % 5);
    one.add(r, t), batch.add(r, t);
  }
  std::vector<double> heat(count), h(count), tf(count), temperature(count), convective(count);
  std::vector<std::uint8_t> rest(count);
  int left_to_advance = 0, melting = 0;
  for (int step = 0; step < 60; ++step) {  // 3 s: heating, then melting
    const double dt = 0.05;
    for (int i = 0; i < count; ++i) heat[i] = 1e-3 * (i % 3) * dt, h[i] = kH * (i % 2), tf[i] = kTinf + 20 + (i % 4);
    const auto sums = batch.advance_lumped(0, count, dt, heat.data(), h.data(), tf.data(), 0.0, temperature.data(),
                                           convective.data(), rest.data());
    double convective_one = 0, sensible_one = 0;
    for (int i = 0; i < count; ++i) {
      const auto s = one.advance(i, dt, heat[i] / dt, h[i], tf[i]);
      melting += s.melting;
      if (rest[i]) {
        ++left_to_advance;
        batch.advance(i, dt, heat[i] / dt, h[i], tf[i]);
        continue;
      }
      ASSERT_FALSE(s.melting) << "particle " << i << " step " << step;
      EXPECT_EQ(temperature[i], one.surface_temperature(i));
      EXPECT_EQ(convective[i], s.convective);
      convective_one += s.convective, sensible_one += s.sensible;
    }
    EXPECT_NEAR(sums.convective, convective_one, 1e-12 * (1 + std::abs(convective_one)));
    EXPECT_NEAR(sums.sensible, sensible_one, 1e-12 * (1 + std::abs(sensible_one)));
    for (int i = 0; i < count; ++i) {
      ASSERT_EQ(batch.mean_temperature(i), one.mean_temperature(i)) << "particle " << i << " step " << step;
      ASSERT_EQ(batch.radius(i), one.radius(i)) << "particle " << i << " step " << step;
    }
  }
  EXPECT_GT(melting, 0);          // the run reaches melting
  EXPECT_GT(left_to_advance, 0);  // and the batch hands those particles on
}
