// DEM throughput: a dense bed of ~2000 particles (3.5 mm, PP-like, Hertz + history, E = 1e8 Pa,
// dt = 5e-6 s) settling in a box, in meltsim at 1 and 2 threads and in LIGGGHTS 3.8.0 on the same
// initial positions, in the same run. Prints particle-steps per second, the ratios, and the state
// both reach (mean height, kinetic energy) as a check that they computed the same thing.
//   bench_dem [steps] [runs] [threads [heat]]   (with threads: only that meltsim run, and the heat
//   case after it with `heat`, for profiling)
//   bench_dem handover                           (only the machine's cache line hand-over time, ns)
//   bench_dem scaling                            (only what 2 threads of private arithmetic give
//                                                 over 1 on this machine: the ceiling of any code's
//                                                 1 -> 2 threads here)
#include "liggghts_reference.hpp"

#include <meltsim/solver/dem/dem_system.hpp>
#include <meltsim/solver/dem/force_kernel.hpp>
#include <meltsim/solver/heat/thermal_system.hpp>

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <string>
#include <thread>
#include <vector>

using namespace meltsim;
using solver::dem::DemSettings;
using solver::dem::DemSystem;

namespace {
struct Ours {
  double rate = 0, mean_z = 0, kinetic = 0, mean_temperature = 0;
  bench::BedState bed;  // the final state
};

// The closed box of plane walls: the floor at `floor`, the other five at `others` (K; NaN: adiabatic).
solver::dem::Walls box_walls(const bench::DemBenchCase& c, double floor, double others) {
  solver::dem::Walls walls;
  const char* names[6] = {"xmin", "xmax", "ymin", "ymax", "zmin", "zmax"};
  for (int f = 0; f < 6; ++f)
    walls.add_plane(names[f], f / 2, (f % 2) * c.box[f / 2], f % 2 ? -1 : 1, f == 4 ? floor : others);
  return walls;
}

DemSettings settings(const bench::DemBenchCase& c) {
  DemSettings s;
  // Walls of the same material as the particles, as in the LIGGGHTS input (one atom type).
  s.particle_particle = s.particle_wall = solver::dem::MaterialPair::between(
      c.youngs_modulus, c.poisson, c.youngs_modulus, c.poisson, c.restitution, c.friction, 0.0, 1.0, false);
  s.dt = c.dt;
  s.skin = 0.5 * c.diameter / 2;
  s.domain.expand(geometry::Vec3(-0.01, -0.01, -0.01));
  s.domain.expand(geometry::Vec3(c.box[0] + 0.01, c.box[1] + 0.01, c.box[2] + 0.01));
  return s;
}

Ours run_ours(const bench::DemBenchCase& c, int threads) {
  omp_set_num_threads(threads);
  solver::dem::Particles p;
  p.density = c.density;
  for (const auto& x : bench::initial_positions(c)) p.add(x[0], x[1], x[2], c.diameter / 2);
  DemSystem dem(std::move(p), box_walls(c, 293.15, 293.15), settings(c));
  const auto t0 = std::chrono::steady_clock::now();
  dem.run(std::size_t(c.steps));
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  Ours o;
  o.rate = double(c.particles) * c.steps / secs;
  const auto& q = dem.particles();
  for (std::size_t i = 0; i < q.size(); ++i) {
    o.bed.x.push_back({q.x[i], q.y[i], q.z[i]});
    o.bed.v.push_back({q.vx[i], q.vy[i], q.vz[i]});
    o.bed.w.push_back({q.wx[i], q.wy[i], q.wz[i]});
  }
  if (std::getenv("BENCH_STATS")) {
    const auto& L = dem.neighbors();
    std::size_t contacts = 0;
    for (std::size_t i = 0; i < q.size(); ++i)
      for (auto k = L.start[i]; k < L.start[i + 1]; ++k) {
        const auto j = L.j[k];
        const double dx = q.x[i] - q.x[j], dy = q.y[i] - q.y[j], dz = q.z[i] - q.z[j];
        if (dx * dx + dy * dy + dz * dz < (q.radius[i] + q.radius[j]) * (q.radius[i] + q.radius[j])) ++contacts;
      }
    std::printf("pairs %zu contacts %zu rebuilds %zu\n", L.pairs(), contacts, L.rebuilds());
    const auto phases = dem.phase_times();
    for (std::size_t t = 0; t < phases.size(); ++t) {
      const auto& f = phases[t];
      std::printf("thread %zu of %.3f s: kick %.3f, serial %.3f, forces %.3f, wait %.3f, finish %.3f\n", t, secs,
                  f.kick, f.serial, f.forces, f.wait, f.finish);
    }
  }
  for (std::size_t i = 0; i < q.size(); ++i) {
    o.mean_z += q.z[i] / q.size();
    o.kinetic += 0.5 * q.mass[i] * (q.vx[i] * q.vx[i] + q.vy[i] * q.vy[i] + q.vz[i] * q.vz[i]);
  }
  return o;
}

// The heat case: the bed `from` heated from the floor (the other walls adiabatic), contact
// conduction as LIGGGHTS' heat/gran/conduction (walls of the particles' conductivity), lumped particles.
Ours run_ours_heat(const bench::DemBenchCase& c, const bench::BedState& from, int threads) {
  omp_set_num_threads(threads);
  solver::dem::Particles p;
  p.density = c.density;
  for (std::size_t i = 0; i < from.x.size(); ++i) {
    p.add(from.x[i][0], from.x[i][1], from.x[i][2], c.diameter / 2, from.v[i][0], from.v[i][1], from.v[i][2]);
    p.wx.back() = from.w[i][0], p.wy.back() = from.w[i][1], p.wz.back() = from.w[i][2];
    p.temperature.back() = c.initial_temperature;
  }
  DemSettings s = settings(c);
  s.heat.conduction = true;
  s.heat.pp_conductivity = s.heat.pw_conductivity = 2 * c.conductivity;  // 4 k k / (k + k)
  const double adiabatic = std::numeric_limits<double>::quiet_NaN();
  DemSystem dem(std::move(p), box_walls(c, c.floor_temperature, adiabatic), s);
  solver::heat::ThermalSettings ts;
  ts.material = {c.density, c.conductivity, c.heat_capacity, 1e4, 1e5, 0.1};
  ts.shells = 1;
  ts.melting = false;
  solver::heat::ThermalSystem thermal(dem.particles(), std::move(ts));
  std::vector<std::uint8_t> molten;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < c.heat_steps; ++k) {
    dem.step();
    thermal.update(dem.particles(), c.dt, molten);
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  Ours o;
  o.rate = double(from.x.size()) * c.heat_steps / secs;
  o.mean_temperature = thermal.mean_temperature();
  return o;
}

Ours median(const bench::DemBenchCase& c, int threads, int runs) {
  std::vector<Ours> r;
  for (int k = 0; k < runs; ++k) r.push_back(run_ours(c, threads));
  std::sort(r.begin(), r.end(), [](const Ours& a, const Ours& b) { return a.rate < b.rate; });
  return r[r.size() / 2];
}
}  // namespace

// How long a cache line takes from one core to the other (one way; two threads hand a counter back
// and forth): what every barrier and every particle shared across a thread boundary pays. The
// median of 5 rounds of 200 000 hand-overs.
double handover_ns() {
  std::vector<double> rounds;
  for (int round = 0; round < 5; ++round) {
    alignas(64) std::atomic<long> turn{0};
    const long n = 200000;
    const auto t0 = std::chrono::steady_clock::now();
    std::thread other([&] {
      for (long k = 1; k < n; k += 2) {
        while (turn.load(std::memory_order_acquire) != k) {}
        turn.store(k + 1, std::memory_order_release);
      }
    });
    for (long k = 0; k < n; k += 2) {
      while (turn.load(std::memory_order_acquire) != k) {}
      turn.store(k + 1, std::memory_order_release);
    }
    other.join();
    rounds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / n * 1e9);
  }
  std::sort(rounds.begin(), rounds.end());
  return rounds[rounds.size() / 2];
}

// Work that shares nothing (each thread a chain of multiply-adds on its own registers, and a pass
// over its own 256 KB array) timed on 1 and on 2 threads: the ratio of the throughputs, median of 5
// rounds, is what this machine's two cores give together when nothing is shared. A VM's vCPUs can
// be one core's two hardware threads or share their host core with other guests, whatever lscpu
// says.
double scaling_ratio() {
  const auto work = [](long n, std::vector<double>& a) {
    double x0 = 1, x1 = 1.1, x2 = 1.2, x3 = 1.3;
    for (long k = 0; k < n; ++k) {
      x0 = x0 * 0.9999999 + 1e-7, x1 = x1 * 0.9999998 + 2e-7, x2 = x2 * 0.9999997 + 3e-7, x3 = x3 * 0.9999996 + 4e-7;
      if ((k & 1023) == 0)
        for (double& v : a) v = v * 0.5 + x0;
    }
    return x0 + x1 + x2 + x3 + a[7];
  };
  const long n = 40'000'000;
  std::vector<double> rounds;
  for (int round = 0; round < 5; ++round) {
    double secs[2];
    for (int threads = 1; threads <= 2; ++threads) {
      const auto t0 = std::chrono::steady_clock::now();
      double sink = 0;
#pragma omp parallel num_threads(threads) reduction(+ : sink)
      {
        std::vector<double> a(32768, 1.0);
        sink += work(n, a);
      }
      secs[threads - 1] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (sink == 42) std::printf(" ");  // keeps the work
    }
    rounds.push_back(2 * secs[0] / secs[1]);  // twice the work in secs[1]
  }
  std::sort(rounds.begin(), rounds.end());
  return rounds[rounds.size() / 2];
}

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "scaling") {  // the machine figure alone (bench/apparatus_threads)
    std::printf("%.2f\n", scaling_ratio());
    return 0;
  }
  if (argc > 1 && std::string(argv[1]) == "handover") {  // the machine figure alone (bench/apparatus_threads)
    std::printf("%.0f\n", handover_ns());
    return 0;
  }
  bench::DemBenchCase c;
  if (argc > 1) c.steps = std::atoi(argv[1]);
  const int runs = argc > 2 ? std::atoi(argv[2]) : 3;
  std::printf("DEM bench: %d particles, d = %.1f mm, E = %.0e Pa, dt = %.0e s, %d steps, median of %d runs\n",
              c.particles, c.diameter * 1e3, c.youngs_modulus, c.dt, c.steps, runs);
  const std::string simd = meltsim::solver::dem::vectorised_pair_loop();
  std::printf("pair loop: %s\n", simd.empty() ? "scalar (no SIMD form for this CPU)" : simd.c_str());
  if (argc > 3) {
    const Ours o = median(c, std::atoi(argv[3]), runs);
    std::printf("meltsim, %s threads: %.4g particle-steps/s\n", argv[3], o.rate);
    if (argc > 4 && std::string(argv[4]) == "heat") {  // then the heat case on that bed, for profiling
      const Ours h = run_ours_heat(c, o.bed, std::atoi(argv[3]));
      std::printf("meltsim, heat, %s threads: %.4g particle-steps/s\n", argv[3], h.rate);
    }
    return 0;
  }
  const Ours one = median(c, 1, runs), two = median(c, 2, runs);
  std::printf("%-28s %14s %12s %14s\n", "", "particle-steps/s", "mean z [mm]", "KE [J]");
  std::printf("%-28s %14.4g %12.3f %14.4g\n", "meltsim, 1 thread", one.rate, one.mean_z * 1e3, one.kinetic);
  std::printf("%-28s %14.4g %12.3f %14.4g\n", "meltsim, 2 threads", two.rate, two.mean_z * 1e3, two.kinetic);
  std::printf("speed-up 1 -> 2 threads: %.2f (target >= 1.7)\n", two.rate / one.rate);
  std::printf("this machine: a cache line takes %.0f ns from one core to the other (a step of 2 threads pays it at "
              "each barrier and for each line of particles shared across the thread boundary)\n",
              handover_ns());
  if (!bench::liggghts_available()) {
    std::printf("LIGGGHTS not found on PATH (apt-get install liggghts): no comparison\n");
    return 0;
  }
  const auto work = std::filesystem::temp_directory_path() / "meltsim_bench_liggghts";
  std::filesystem::create_directories(work);
  const auto l1 = bench::run_liggghts(c, work, 1);
  if (!l1.ok) {
    std::printf("LIGGGHTS failed: %s\n", l1.error.c_str());
    return 1;
  }
  std::printf("%-28s %14.4g %12.3f %14.4g\n", "LIGGGHTS 3.8.0, 1 process", l1.particle_steps_per_second,
              l1.mean_z_final * 1e3, l1.kinetic_energy_final);
  std::printf("meltsim / LIGGGHTS, 1 thread: %.2f (target >= 3)\n", one.rate / l1.particle_steps_per_second);
  // LIGGGHTS on two MPI processes (domain decomposition): what this machine's two cores give a
  // code that keeps each process's particles in its own memory, beside meltsim's threads.
  const auto l2 = bench::run_liggghts(c, work / "np2", 2);
  if (l2.ok) {
    std::printf("%-28s %14.4g %12.3f %14.4g\n", "LIGGGHTS 3.8.0, 2 processes", l2.particle_steps_per_second,
                l2.mean_z_final * 1e3, l2.kinetic_energy_final);
    std::printf("LIGGGHTS speed-up 1 -> 2 processes: %.2f; meltsim 2 threads / LIGGGHTS 2 processes: %.2f\n",
                l2.particle_steps_per_second / l1.particle_steps_per_second,
                two.rate / l2.particle_steps_per_second);
  } else {
    std::printf("LIGGGHTS on 2 processes failed (%s): no comparison\n", l2.error.c_str());
  }

  // Heat: meltsim's settled bed (the last 1-thread run) heated from a 200 degC floor in both codes.
  std::printf("\nheat: the settled bed heated from the floor at %.2f K for %d steps (%.3g s), 1 thread\n",
              c.floor_temperature, c.heat_steps, c.heat_steps * c.dt);
  std::vector<Ours> heat;
  for (int k = 0; k < runs; ++k) heat.push_back(run_ours_heat(c, one.bed, 1));
  std::sort(heat.begin(), heat.end(), [](const Ours& a, const Ours& b) { return a.rate < b.rate; });
  const Ours h = heat[heat.size() / 2];
  const auto lh = bench::run_liggghts_heat(c, one.bed, work / "heat");
  if (!lh.ok) {
    std::printf("LIGGGHTS heat run failed: %s\n", lh.error.c_str());
    return 1;
  }
  const double rise = h.mean_temperature - c.initial_temperature, lrise = lh.mean_temperature_final - c.initial_temperature;
  std::printf("%-28s %14s %18s\n", "", "particle-steps/s", "mean T rise [K]");
  std::printf("%-28s %14.4g %18.6g\n", "meltsim, heat, 1 thread", h.rate, rise);
  std::printf("%-28s %14.4g %18.6g\n", "LIGGGHTS 3.8.0, heat", lh.particle_steps_per_second, lrise);
  std::printf("mean temperature rise, meltsim / LIGGGHTS - 1: %+.2f %% (target within 5 %%)\n", 100 * (rise / lrise - 1));
  std::printf("meltsim / LIGGGHTS with heat, 1 thread: %.2f (target >= 3)\n", h.rate / lh.particle_steps_per_second);
  return 0;
}
