// Dam break of Martin & Moyce (1952) in meltsim's flow solver and in OpenFOAM's interFoam, same
// case, same run: a = 57.15 mm water column, 2a high, in a closed 0.4 m x 0.2 m tank, 2.5 mm cells.
// Prints the surge front Z = x / a at the measured times up to tau = 2.5 for the experiment and
// both codes, PASS/FAIL for |meltsim - interFoam| <= 5 % of interFoam, and cells x steps per
// second of both on one thread / process (medians of the runs). Exit code 2 when a time fails.
//   bench_dam_break [meltsim runs] [interFoam runs]   (defaults 3 and 3)
#include "interfoam_reference.hpp"

#include <meltsim/solver/fluid/dam_break.hpp>

#include "process.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <utility>

using namespace meltsim;
using solver::fluid::FrontSample;

using meltsim::bench::median;

namespace {

// (tau, Z) of Martin & Moyce from shared/reference/benchmarks.md, up to tau = 2.5.
constexpr std::array<std::pair<double, double>, 11> measured{
    {{0, 1.00}, {0.41, 1.11}, {0.84, 1.23}, {1.19, 1.44}, {1.43, 1.67}, {1.63, 1.89},
     {1.82, 2.11}, {1.97, 2.33}, {2.20, 2.56}, {2.32, 2.78}, {2.50, 3.00}}};
constexpr double tolerance = 0.05;  // of interFoam's front

// Z at tau, linear between the samples around it.
double z_at(const std::vector<FrontSample>& f, double tau) {
  const auto hi = std::lower_bound(f.begin(), f.end(), tau, [](const FrontSample& s, double t) { return s.tau < t; });
  if (hi == f.end()) return f.back().z;
  if (hi == f.begin() || hi->tau - tau < 1e-9) return hi->z;
  const auto lo = hi - 1;
  return lo->z + (hi->z - lo->z) * (tau - lo->tau) / (hi->tau - lo->tau);
}

struct Timed {
  std::vector<FrontSample> front;
  double wall = 0, cpu = 0;  // s
};

double cpu_now() {
  timespec t{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

Timed run_meltsim(const solver::fluid::DamBreakSettings& s) {
  Timed r;
  const double c0 = cpu_now();
  const auto t0 = std::chrono::steady_clock::now();
  r.front = solver::fluid::dam_break_front(s);
  r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.cpu = cpu_now() - c0;
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 3;
  const int foam_runs = argc > 2 ? std::max(1, std::atoi(argv[2])) : 3;
  bench::InterFoamCase c;
  c.dam.end_tau = measured.back().first;
  // Both sampled after each of their own steps, Z at the measured times interpolated in between:
  // landing on sampling times would shorten the steps (and a shorter step changes meltsim's front).
  c.dam.sample_tau = 0;
  const auto& d = c.dam;
  const int nx = int(std::lround(d.tank_width / d.cell)), ny = int(std::lround(d.tank_height / d.cell));
  std::printf("Dam break (Martin & Moyce): a = %.2f mm, 2a high, closed %.2f x %.2f m tank, %.1f mm cells (%d x %d),\n"
              "water/air, sigma %.2f N/m, to tau = %.2f (t = %.4f s); meltsim %d runs, interFoam %d, 1 thread each\n",
              d.column_width * 1e3, d.tank_width, d.tank_height, d.cell * 1e3, nx, ny, d.fluid.surface_tension,
              d.end_tau, d.end_tau * std::sqrt(d.column_width / (2 * d.gravity)), runs, foam_runs);
  if (!bench::openfoam_environment()) {
    std::printf("OpenFOAM not found: install it (apt-get install openfoam, or scripts/setup --bench)\n");
    return 1;
  }

  // interFoam first: it is the reference, and a failed run should not cost meltsim's runs first.
  const auto work = std::filesystem::temp_directory_path() / "meltsim_bench_interfoam";
  std::vector<bench::InterFoamResult> foam;
  for (int k = 0; k < foam_runs; ++k) {
    foam.push_back(bench::run_interfoam(c, work));
    const auto& r = foam.back();
    if (!r.ok) {
      std::printf("interFoam failed: %s\n", r.error.c_str());
      return 1;
    }
    std::printf("interFoam run %d: %.2f s wall (%.2f s CPU, its ClockTime %.0f s), %ld steps\n", k + 1, r.wall_seconds,
                r.cpu_seconds, r.clock_seconds, r.steps);
  }
  const auto& ref = foam.front();
  const bool agree = std::abs(ref.front.back().front - ref.final_field_front) < 1e-6;
  std::printf("interFoam front at the end: sampled row %.2f mm, the written alpha.water field %.2f mm (%s; case in %s)\n",
              ref.front.back().front * 1e3, ref.final_field_front * 1e3, agree ? "agree" : "DIFFER", work.c_str());

  omp_set_num_threads(1);
  // meltsim as the case runs it, and with FlowSettings' strict defaults (static pressure split,
  // tolerance 1e-12) for the cost of those
  auto strict_case = c.dam;
  strict_case.static_pressure = true;
  strict_case.tolerance = 1e-12;
  std::vector<Timed> ours, strict;
  for (int k = 0; k < runs; ++k) {
    ours.push_back(run_meltsim(c.dam));
    strict.push_back(run_meltsim(strict_case));
    std::printf("meltsim run %d: %.2f s wall (%.2f s CPU), %ld steps; strict settings %.2f s wall (%.2f s CPU)\n", k + 1,
                ours.back().wall, ours.back().cpu, ours.back().front.back().steps, strict.back().wall, strict.back().cpu);
  }
  const auto& mine = ours.front().front;

  std::printf("\n%5s %7s %11s %9s %14s %9s %9s\n", "tau", "M&M Z", "interFoam Z", "meltsim Z", "meltsim-iF [%]",
              "iF-M&M[%]", "");
  bool all = true;
  for (const auto& [tau, z] : measured) {
    const double zf = z_at(ref.front, tau), zm = z_at(mine, tau), diff = (zm - zf) / zf;
    const bool pass = std::abs(diff) <= tolerance;
    all = all && pass;
    std::printf("%5.2f %7.2f %11.3f %9.3f %+14.1f %+9.1f %9s\n", tau, z, zf, zm, 100 * diff, 100 * (zf - z) / z,
                pass ? "PASS" : "FAIL");
  }
  std::printf("front, |meltsim - interFoam| <= %.0f %% of interFoam at every time: %s\n", 100 * tolerance,
              all ? "PASS" : "FAIL");
  const double strict_z = z_at(strict.front().front, measured.back().first);
  std::printf("meltsim with the strict settings at tau = %.2f: Z = %.3f (%+.2f %% of the case's)\n",
              measured.back().first, strict_z, 100 * (strict_z / z_at(mine, measured.back().first) - 1));

  // cells x steps per second from the median wall (and CPU) time of each
  const double cells = double(nx) * ny;
  auto rates = [&](const std::vector<Timed>& t) {
    std::vector<double> w, u;
    for (const auto& x : t) w.push_back(x.wall), u.push_back(x.cpu);
    return std::array<double, 3>{median(w), median(u), double(t.front().front.back().steps)};
  };
  std::vector<double> fw, fu;
  for (const auto& r : foam) fw.push_back(r.wall_seconds), fu.push_back(r.cpu_seconds);
  const std::array<double, 3> of{median(fw), median(fu), double(ref.steps)}, om = rates(ours), os = rates(strict);
  std::printf("\n%-30s %9s %9s %7s %16s %16s\n", "", "wall [s]", "CPU [s]", "steps", "cells x steps/s", "(from CPU)");
  auto row = [&](const char* name, const std::array<double, 3>& x) {
    std::printf("%-30s %9.2f %9.2f %7.0f %16.4g %16.4g\n", name, x[0], x[1], x[2], cells * x[2] / x[0],
                cells * x[2] / x[1]);
  };
  row("meltsim, 1 thread", om);
  row("meltsim, strict settings", os);
  row("interFoam, 1 process", of);
  auto ratio = [&](const std::array<double, 3>& x, int k) { return (x[2] / x[k]) / (of[2] / of[k]); };
  std::printf("meltsim / interFoam, cells x steps/s: %.2f (CPU: %.2f; target >= 3); strict settings %.2f (CPU: %.2f)\n",
              ratio(om, 0), ratio(om, 1), ratio(os, 0), ratio(os, 1));
  std::printf("time to tau = %.1f, interFoam / meltsim: %.2f (CPU: %.2f)\n", d.end_tau, of[0] / om[0], of[1] / om[1]);
  return all ? 0 : 2;
}
