#include "liggghts_reference.hpp"

#include "process.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace meltsim::bench {

namespace fs = std::filesystem;

namespace {

std::optional<fs::path> liggghts_binary() { return find_on_path({"liggghts", "lmp_serial", "lmp"}); }

// First LIGGGHTS "ERROR..." line in the text, or the empty string.
std::string first_error_line(const std::string& text) {
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (line.rfind("ERROR", 0) == 0) return line;
  return {};
}

void write_data(const DemBenchCase& c, const std::vector<std::array<double, 3>>& pos, const fs::path& file,
                const BedState* bed = nullptr) {
  std::ofstream f(file);
  f << "LIGGGHTS data file: meltsim DEM throughput benchmark, seed " << c.seed << "\n\n"
    << pos.size() << " atoms\n1 atom types\n\n";
  // The simulation box is one diameter larger than the walls on every side, so that a sphere pressed
  // against a wall is never outside the box (boundary f f f would drop it as lost).
  const char* axis[] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k)
    f << num(-c.diameter) << ' ' << num(c.box[k] + c.diameter) << ' ' << axis[k] << "lo " << axis[k] << "hi\n";
  f << "\nAtoms\n\n";  // atom_style granular: id type diameter density x y z
  for (std::size_t i = 0; i < pos.size(); ++i)
    f << i + 1 << " 1 " << num(c.diameter) << ' ' << num(c.density) << ' ' << num(pos[i][0]) << ' '
      << num(pos[i][1]) << ' ' << num(pos[i][2]) << '\n';
  if (!bed) return;
  f << "\nVelocities\n\n";  // granular: id vx vy vz wx wy wz
  for (std::size_t i = 0; i < pos.size(); ++i)
    f << i + 1 << ' ' << num(bed->v[i][0]) << ' ' << num(bed->v[i][1]) << ' ' << num(bed->v[i][2]) << ' '
      << num(bed->w[i][0]) << ' ' << num(bed->w[i][1]) << ' ' << num(bed->w[i][2]) << '\n';
}

std::string input_script(const DemBenchCase& c, bool heat = false) {
  std::ostringstream s;
  const std::string model = "model hertz tangential history";
  s << "# meltsim DEM throughput benchmark: " << c.particles << " spheres settling in a closed box\n"
    << "atom_style granular\n"
       "atom_modify map array\n"
       "boundary f f f\n"
       "newton off\n"
       "communicate single vel yes\n"
       "processors * * 1\n"  // several procs: split across x/y, not z, where the bed is uneven
       "units si\n"
       "read_data data.bench\n"
       // skin 0.25 d: measured fastest of 0.1, 0.25 and 0.5 d here (74 list builds in 20000 steps)
    << "neighbor " << num(0.25 * c.diameter) << " bin\n"
    << "neigh_modify delay 0\n\n"
    << "fix m1 all property/global youngsModulus peratomtype " << num(c.youngs_modulus) << '\n'
    << "fix m2 all property/global poissonsRatio peratomtype " << num(c.poisson) << '\n'
    << "fix m3 all property/global coefficientRestitution peratomtypepair 1 " << num(c.restitution) << '\n'
    << "fix m4 all property/global coefficientFriction peratomtypepair 1 " << num(c.friction) << "\n";
  if (heat)
    s << "fix m5 all property/global thermalConductivity peratomtype " << num(c.conductivity) << '\n'
      << "fix m6 all property/global thermalCapacity peratomtype " << num(c.heat_capacity) << '\n'
      << "fix heat all heat/gran/conduction initial_temperature " << num(c.initial_temperature) << '\n';
  s << "\n"
    << "pair_style gran " << model << "\npair_coeff * *\n\n"
    << "timestep " << num(c.dt) << '\n'
    << "fix gravity all gravity 9.81 vector 0 0 -1\n";
  const char* plane[] = {"xplane", "yplane", "zplane"};
  for (int k = 0; k < 3; ++k)
    for (const double at : {0.0, c.box[k]})
      s << "fix wall_" << plane[k][0] << (at == 0 ? "lo" : "hi") << " all wall/gran " << model << " primitive type 1 "
        << plane[k] << ' ' << num(at)
        << (heat && k == 2 && at == 0 ? " temperature " + num(c.floor_temperature) : std::string()) << '\n';
  s << "fix integrate all nve/sphere\n\n"
    << "thermo " << std::max(1, c.steps / 4) << "\n"
    << "thermo_style custom step atoms ke\n"
       "thermo_modify norm no lost error\n"
    << "run " << (heat ? c.heat_steps : c.steps) << '\n'
    << "write_dump all custom final.dump id x y z vx vy vz" << (heat ? " f_Temp" : "") << " modify sort id\n";
  return s.str();
}

// "Loop time of X on P procs for N steps with M atoms" (the last one in the log).
bool parse_loop_time(const std::string& log, LiggghtsResult& r) {
  const std::string key = "Loop time of ";
  const auto at = log.rfind(key);
  if (at == std::string::npos) return false;
  std::istringstream in(log.substr(at + key.size()));
  std::string on, procs_word, for_word, steps_word, with_word;
  int procs = 0;
  in >> r.loop_seconds >> on >> procs >> procs_word >> for_word >> r.steps >> steps_word >> with_word >> r.atoms;
  return bool(in) && on == "on" && with_word == "with";
}

// Reads the custom dump written by write_dump: mean z and translational kinetic energy.
bool parse_final_dump(const fs::path& file, double particle_mass, LiggghtsResult& r) {
  auto fail = [&r](std::string why) {
    r.error = std::move(why);
    return false;
  };
  std::ifstream f(file);
  if (!f) return fail("no final dump " + file.string());
  long n = -1;
  for (std::string line; std::getline(f, line);) {
    if (line.rfind("ITEM: NUMBER OF ATOMS", 0) == 0) {
      f >> n;
    } else if (line.rfind("ITEM: ATOMS", 0) == 0) {
      std::istringstream head(line.substr(11));
      std::vector<std::string> cols;
      for (std::string col; head >> col;) cols.push_back(col);
      auto index = [&](const char* name) {
        for (std::size_t k = 0; k < cols.size(); ++k)
          if (cols[k] == name) return int(k);
        return -1;
      };
      const int iz = index("z"), ivx = index("vx"), ivy = index("vy"), ivz = index("vz"), it = index("f_Temp");
      if (n < 0 || iz < 0 || ivx < 0 || ivy < 0 || ivz < 0) return fail("unexpected dump header: " + line);
      std::vector<double> row(cols.size());
      double sum_z = 0, sum_v2 = 0, sum_t = 0;
      for (long i = 0; i < n; ++i) {
        for (double& v : row) f >> v;
        if (!f) return fail("final dump ends after " + std::to_string(i) + " of " + std::to_string(n) + " atoms");
        sum_z += row[iz];
        if (it >= 0) sum_t += row[it];
        sum_v2 += row[ivx] * row[ivx] + row[ivy] * row[ivy] + row[ivz] * row[ivz];
      }
      r.mean_z_final = n ? sum_z / n : 0;
      r.mean_temperature_final = n && it >= 0 ? sum_t / n : 0;
      r.kinetic_energy_final = 0.5 * particle_mass * sum_v2;
      return true;
    }
  }
  return fail("no ATOMS section in " + file.string());
}

}  // namespace

std::vector<std::array<double, 3>> initial_positions(const DemBenchCase& c) {
  const double d = c.diameter, gap = 0.1 * d, cell = d + gap, jitter = 0.45 * gap;
  int n[3];
  double offset[3];
  for (int k = 0; k < 3; ++k) {
    n[k] = int(std::floor(c.box[k] / cell));
    offset[k] = k == 2 ? 0.0 : 0.5 * (c.box[k] - n[k] * cell);  // centred in x, y; from the floor in z
  }
  if (c.particles < 0 || d <= 0 || long(n[0]) * n[1] * n[2] < c.particles)
    throw std::invalid_argument("initial_positions: the box cannot hold " + std::to_string(c.particles) +
                                " spheres of diameter " + num(d));
  // mt19937_64's output is fixed by the standard; std's distributions are not, so map bits by hand.
  std::mt19937_64 rng(c.seed);
  auto uniform = [&] { return double(rng() >> 11) * 0x1.0p-53 * 2 - 1; };  // [-1, 1)
  std::vector<std::array<double, 3>> pos;
  pos.reserve(c.particles);
  for (int i = 0; int(pos.size()) < c.particles; ++i) {
    const int idx[3] = {i % n[0], i / n[0] % n[1], i / (n[0] * n[1])};
    std::array<double, 3> p;
    for (int k = 0; k < 3; ++k) p[k] = offset[k] + (idx[k] + 0.5) * cell + jitter * uniform();
    pos.push_back(p);
  }
  // Centres at least cell - 2 jitter = d + 0.1 gap apart, and at least d/2 + 0.05 gap from a wall.
  return pos;
}

bool liggghts_available() { return liggghts_binary().has_value(); }

namespace {
LiggghtsResult run(const DemBenchCase& c, const fs::path& work_dir, int threads, const BedState* bed) {
  LiggghtsResult r;
  auto fail = [&r](std::string why) {
    r.error = std::move(why);
    return r;
  };
  const auto binary = liggghts_binary();
  if (!binary) return fail("LIGGGHTS not found on PATH (apt-get install liggghts)");
  std::vector<std::string> argv;
  if (threads > 1) {
    const auto mpirun = find_on_path({"mpirun", "mpiexec"});
    if (!mpirun) return fail("threads > 1 needs mpirun on PATH");
    argv = {mpirun->string()};
    if (::geteuid() == 0) argv.push_back("--allow-run-as-root");  // Open MPI refuses root otherwise
    if (unsigned(threads) > std::thread::hardware_concurrency()) argv.push_back("--oversubscribe");
    argv.insert(argv.end(), {"-np", std::to_string(threads)});
  }
  argv.insert(argv.end(), {binary->string(), "-in", "in.bench", "-log", "log.bench", "-echo", "none", "-nocite"});

  std::vector<std::array<double, 3>> pos;
  try {
    pos = bed ? bed->x : initial_positions(c);
    fs::create_directories(work_dir);
    fs::remove(work_dir / "log.bench");
    fs::remove(work_dir / "final.dump");
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  write_data(c, pos, work_dir / "data.bench", bed);
  std::ofstream(work_dir / "in.bench") << input_script(c, bed != nullptr);

  const int code = run_process(argv, work_dir, work_dir / "screen.txt");
  const std::string log = read_text(work_dir / "log.bench");
  if (code != 0) {
    std::string why = first_error_line(log);
    if (why.empty()) why = first_error_line(read_text(work_dir / "screen.txt"));
    return fail("LIGGGHTS exited with " + std::to_string(code) + (why.empty() ? "" : ": " + why) + " (see " +
                (work_dir / "screen.txt").string() + ")");
  }
  if (!parse_loop_time(log, r)) return fail("no \"Loop time\" line in " + (work_dir / "log.bench").string());
  if (r.atoms != long(pos.size()))
    return fail("lost atoms: " + std::to_string(r.atoms) + " of " + std::to_string(pos.size()) + " left");
  if (r.loop_seconds > 0) r.particle_steps_per_second = double(r.atoms) * double(r.steps) / r.loop_seconds;
  const double mass = c.density * std::numbers::pi / 6 * c.diameter * c.diameter * c.diameter;
  if (!parse_final_dump(work_dir / "final.dump", mass, r)) return r;
  r.ok = true;
  return r;
}
}  // namespace

LiggghtsResult run_liggghts(const DemBenchCase& c, const fs::path& work_dir, int threads) {
  return run(c, work_dir, threads, nullptr);
}

LiggghtsResult run_liggghts_heat(const DemBenchCase& c, const BedState& bed, const fs::path& work_dir) {
  return run(c, work_dir, 1, &bed);
}

}  // namespace meltsim::bench
