#pragma once
// Reference run of the DEM throughput benchmark in LIGGGHTS 3.8.0 (Debian package `liggghts`, binary
// `liggghts`), driven through its command line: a bed of equal spheres settling under gravity in a
// closed box of six plane walls, Hertz normal + tangential history, no heat, no rolling friction.
// LIGGGHTS derives its contact coefficients from the material (Y*, G*, beta from e); our solver must
// use the same formulas for a like-for-like comparison.
#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace meltsim::bench {

struct DemBenchCase {
  int particles = 2000;
  double diameter = 3.5e-3, density = 900, youngs_modulus = 1e8, poisson = 0.4,  // m, kg/m^3, Pa, -
      restitution = 0.6, friction = 0.3, dt = 5e-6;                             // -, -, s
  double box[3] = {0.04, 0.04, 0.12};  // m, walls at 0 and box[i] on each axis
  int steps = 20000;
  unsigned seed = 1;
  // The heat case: the settled bed heated from its floor, the other walls adiabatic.
  int heat_steps = 20000;
  double initial_temperature = 293.15, floor_temperature = 473.15;  // K
  double conductivity = 0.2, heat_capacity = 2000;                 // W/(m K), J/(kg K); walls alike
};

// A particle state handed from one code to the other.
struct BedState {
  std::vector<std::array<double, 3>> x, v, w;  // m, m/s, rad/s
};

// Jittered cubic lattice (cell 1.1 d, jitter below 0.045 d per axis), filled bottom layer first,
// x fastest. Deterministic for a given seed on every platform; no two spheres overlap and every
// sphere is clear of the walls. Throws std::invalid_argument when the box cannot hold the particles.
std::vector<std::array<double, 3>> initial_positions(const DemBenchCase&);

struct LiggghtsResult {
  bool ok = false;
  std::string error;
  double loop_seconds = 0;  // LIGGGHTS "Loop time" of the timed run
  long steps = 0;
  long atoms = 0;  // atoms at the end of the run
  double particle_steps_per_second = 0;
  double mean_z_final = 0;          // m
  double kinetic_energy_final = 0;  // J, translational, sum over particles
  double mean_temperature_final = 0;  // K (heat case)
};

// True when `liggghts` (Debian's name), `lmp_serial` or `lmp` is an executable on PATH.
bool liggghts_available();

// Writes work_dir/in.bench and work_dir/data.bench (the positions of initial_positions), runs
// LIGGGHTS there (threads > 1: `mpirun -np threads`; the Debian build has no OpenMP styles), and
// reads work_dir/log.bench and the final dump work_dir/final.dump. Never throws for a failed run:
// ok is false and error says why.
LiggghtsResult run_liggghts(const DemBenchCase&, const std::filesystem::path& work_dir, int threads = 1);

// The heat case from `bed` (e.g. our settled bed): heat/gran/conduction, the floor (z = 0) at
// floor_temperature, c.heat_steps steps, on one process.
LiggghtsResult run_liggghts_heat(const DemBenchCase&, const BedState& bed, const std::filesystem::path& work_dir);

}  // namespace meltsim::bench
