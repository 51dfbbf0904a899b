// Work against precision: a reduced apparatus scene run at converged settings (the reference),
// then with one numerical knob changed at a time from the `paper` preset, and in combinations,
// among them the `accurate` and `fast` presets. Each case gives its wall time (the time loop, one
// thread unless the case is about threads) and its errors against the reference:
//   molten_l2   the L2 norm over the run of the melted mass (melted_mass_percent: % of the bed, the
//               solid lost under the walls not counted) less the reference's,
//               relative to the reference's final molten mass
//   rate        the melting rate: the least-squares slope of the molten mass over the second half
//               of the run (g/min; a fixed window, so that every case is measured the same way)
// The `paper` case runs three times, spread over the bench (first, middle, last); its median wall
// time is the baseline of every speed-up (same invocation: the machine is shared and noisy).
// A second `paper` run with another fill seed shows how far a granular arrangement alone moves
// the result: errors below that scatter are not resolved by this scene.
// Writes DIR/work_precision.csv, DIR/work_precision.png (rate error against wall time, the Pareto
// front) and prints the table and the front.
//   bench_work_precision [--out DIR] [--end-time S] [--seeds N] [--only CASE,CASE] [--reuse] [--quick]
// --seeds N: every case over N fill seeds (the mean molten curve; the scatter case takes other
// seeds), which lowers the granular scatter by about sqrt(N). --only: these cases besides the
// reference and the paper case.
// --reuse: a case whose resolved scene and thread count equal those of a result in DIR/cases/ is
// not rerun (its wall time is then from that earlier invocation: the CSV says `reused`); the
// paper case always runs. For changing a preset and measuring it against the same reference.
// --quick: 0.3 s of process time, three cases and the paper case as the reference: a smoke run of
// the driver, not a result.
#include <meltsim/postprocess/chart.hpp>
#include <meltsim/postprocess/display.hpp>
#include <meltsim/solver/scene.hpp>
#include <meltsim/solver/simulation.hpp>

#include "process.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

using namespace meltsim;

using meltsim::bench::median;

namespace {

const std::string kScene = std::string(MELTSIM_SOURCE_DIR) + "/examples/scenes/apparatus.json";

// The reduced apparatus: 4 g (two layers of granules under the stamp) fed at 140 degC, 5 K below
// the melting temperature, so that melting is under way within the first second; 3 rpm, 1000 N.
std::vector<std::string> reduced_scene(double end_time) {
  return {"particles.fill.mass=4 g",
          "particles.temperature=140 degC",
          "geometry.prechamber.height=40 mm",
          "geometry.stamp.position=16 mm",
          "numerics.settle_time=0.15 s",
          "numerics.end_time=" + std::to_string(end_time),
          "numerics.checkpoint_interval=0",
          "output.interval=0.05 s",
          "output.vtk=false",
          "output.hdf5=false",
          "output.images=false"};
}

struct Case {
  std::string name, knob;
  std::vector<std::string> set;  // on top of the reduced scene
  int threads = 1;
  int seed_offset = 0;  // the fill seeds are seed_offset + 1 .. seed_offset + seeds
};

struct Result {
  Case c;
  double wall = 0, rate = 0, molten_final = 0, err_l2 = 0, err_rate = 0;
  double steps = 0, dt = 0;
  double heat_walls = 0, heat_friction = 0, lost = 0;  // J conducted from the walls, J of frictional heat, granules lost
  std::vector<double> t, molten;  // % of the bed
  std::string status;
  bool reused = false;
};

class Rows : public solver::RunObserver {
 public:
  std::vector<double> t, molten;
  double heat_walls = 0, heat_friction = 0, particles = 0;
  void row(const solver::TimeseriesRow& r) override {
    t.push_back(r.time_s), molten.push_back(r.melted_mass_percent);  // what melted, not the solid lost
    heat_walls = r.heat_walls_J, heat_friction = r.heat_friction_J, particles = double(r.particles);
  }
};

// Least-squares slope of y over the rows with t in [t0, t1].
double slope(const std::vector<double>& t, const std::vector<double>& y, double t0, double t1) {
  double n = 0, st = 0, sy = 0, stt = 0, sty = 0;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= t0 - 1e-12 && t[i] <= t1 + 1e-12) n += 1, st += t[i], sy += y[i], stt += t[i] * t[i], sty += t[i] * y[i];
  const double d = n * stt - st * st;
  return n >= 2 && d > 0 ? (n * sty - st * sy) / d : 0.0;
}

double interpolate(const std::vector<double>& t, const std::vector<double>& y, double x) {
  if (t.empty()) return 0;
  if (x <= t.front()) return y.front();
  for (std::size_t i = 1; i < t.size(); ++i)
    if (x <= t[i]) return y[i - 1] + (y[i] - y[i - 1]) * (x - t[i - 1]) / (t[i] - t[i - 1]);
  return y.back();
}

std::string slug(const std::string& name) {
  std::string out;
  for (char ch : name) out += std::isalnum(static_cast<unsigned char>(ch)) ? ch : '-';
  return out;
}

// One seed of a case: its molten mass over time, wall time, steps; from the cache if asked and
// the resolved scene is the same.
Result run_seed(const Case& c, int seed, double end_time, const std::filesystem::path& cache, bool reuse) {
  std::vector<std::string> set = reduced_scene(end_time);
  set.insert(set.end(), c.set.begin(), c.set.end());
  set.push_back("particles.seed=" + std::to_string(seed));
  Result r;
  r.c = c;
  solver::Scene scene = solver::load_scene(kScene, set);
  nlohmann::json key = scene.resolved;
  key.erase("description");
  key["threads"] = c.threads;
  const auto file = cache / (slug(c.name) + "-seed-" + std::to_string(seed) + ".json");
  // Reuse: the file of this case's name, else (not for the baseline) any cached run of the same
  // resolved scene, e.g. a preset redefined to equal a combination that was measured.
  std::vector<std::filesystem::path> candidates;
  if (reuse && std::filesystem::exists(file)) candidates.push_back(file);
  if (reuse && c.name.rfind("paper ", 0) != 0 && std::filesystem::is_directory(cache))
    for (const auto& e : std::filesystem::directory_iterator(cache))
      if (e.path() != file && e.path().extension() == ".json") candidates.push_back(e.path());
  for (const auto& f : candidates) {
    if (r.reused) break;
    const auto saved = nlohmann::json::parse(std::ifstream(f), nullptr, false);
    if (saved.is_object() && saved.value("key", nlohmann::json()) == key) {
      r.status = saved["status"], r.wall = saved["wall"], r.steps = saved["steps"], r.dt = saved["dt"];
      r.t = saved["t"].get<std::vector<double>>(), r.molten = saved["molten"].get<std::vector<double>>();
      r.heat_walls = saved.value("heat_walls", 0.0), r.heat_friction = saved.value("heat_friction", 0.0);
      r.lost = saved.value("lost", 0.0);
      r.reused = true;
    }
  }
  if (!r.reused) {
    solver::Simulation sim(scene, c.threads);
    Rows rows;
    const solver::RunSummary s = sim.run(rows);
    r.status = s.status == "ok" ? s.status : s.status + ": " + s.reason;
    r.wall = s.wall_time_s, r.steps = double(s.steps), r.dt = s.dt_s;
    r.t = rows.t, r.molten = rows.molten;
    r.heat_walls = rows.heat_walls, r.heat_friction = rows.heat_friction, r.lost = double(s.particles_lost);
    std::filesystem::create_directories(cache);
    std::ofstream(file) << nlohmann::json{{"key", key},
                                          {"status", r.status},
                                          {"wall", r.wall},
                                          {"steps", r.steps},
                                          {"dt", r.dt},
                                          {"t", r.t},
                                          {"molten", r.molten},
                                          {"heat_walls", r.heat_walls},
                                          {"heat_friction", r.heat_friction},
                                          {"lost", r.lost}}
                                              .dump();
  }
  return r;
}

// A case over `seeds` fill seeds: the mean molten curve (on the first seed's output times), the
// mean wall time per run.
Result run(const Case& c, int seeds, double end_time, double bed_g, const std::filesystem::path& cache, bool reuse) {
  Result r;
  for (int k = 0; k < seeds; ++k) {
    const Result one = run_seed(c, c.seed_offset + 1 + k, end_time, cache, reuse);
    if (k == 0) {
      r = one;
      r.molten.assign(one.t.size(), 0.0), r.wall = 0, r.heat_walls = r.heat_friction = r.lost = 0;
    }
    r.heat_walls += one.heat_walls / seeds, r.heat_friction += one.heat_friction / seeds, r.lost += one.lost / seeds;
    if (one.status != "ok") r.status = one.status;
    r.reused = r.reused && one.reused;
    r.wall += one.wall / seeds;
    for (std::size_t i = 0; i < r.t.size(); ++i) r.molten[i] += interpolate(one.t, one.molten, r.t[i]) / seeds;
  }
  r.molten_final = r.molten.empty() ? 0 : r.molten.back();
  // % of the bed per s -> g/min
  r.rate = slope(r.t, r.molten, 0.5 * end_time, end_time) / 100 * bed_g * 60;
  std::fprintf(stderr, "  %-22s %7.1f s  molten %6.3f %%  rate %7.4f g/min  dt %.3g s  %s%s\n", c.name.c_str(), r.wall,
               r.molten_final, r.rate, r.dt, r.status == "ok" ? "" : r.status.c_str(), r.reused ? " (reused)" : "");
  return r;
}

void score(Result& r, const Result& ref) {
  double num = 0, n = 0;
  for (std::size_t i = 0; i < ref.t.size(); ++i) {
    const double d = interpolate(r.t, r.molten, ref.t[i]) - ref.molten[i];
    num += d * d, n += 1;
  }
  const double scale = std::max(std::abs(ref.molten_final), 1e-12);
  r.err_l2 = n > 0 ? std::sqrt(num / n) / scale : 0;
  r.err_rate = std::abs(r.rate - ref.rate) / std::max(std::abs(ref.rate), 1e-12);
}

}  // namespace

int main(int argc, char** argv) {
  std::filesystem::path out = "out/work_precision";
  double end_time = 1.2;
  bool quick = false, reuse = false;
  int seeds = 1;
  std::string only;  // comma-separated case names: run just these (with the reference and paper)
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) out = argv[++i];
    else if (a == "--end-time" && i + 1 < argc) end_time = std::atof(argv[++i]);
    else if (a == "--quick") quick = true, end_time = 0.3;
    else if (a == "--reuse") reuse = true;
    else if (a == "--seeds" && i + 1 < argc) seeds = std::max(1, std::atoi(argv[++i]));
    else if (a == "--only" && i + 1 < argc) only = argv[++i];
    else {
      std::fprintf(stderr, "usage: bench_work_precision [--out DIR] [--end-time S] [--seeds N] [--only CASE,CASE] [--reuse] [--quick]\n");
      return 2;
    }
  }
  std::filesystem::create_directories(out);
  const double bed_g = 4.0;

  // The reference: converged settings, each knob well past where it stops mattering.
  const Case reference{"reference", "reference",
                       {"numerics.rayleigh_fraction=0.1", "physics.contact.youngs_modulus=1 GPa",
                        "physics.heat.area_correction=false", "numerics.thermal_interval=1", "physics.melting.shells=20",
                        "numerics.coupling_interval=100", "physics.fluid.cell_size=3.5 mm"}};
  const Case paper{"paper", "preset", {"numerics.preset=paper"}};
  std::vector<Case> cases = {
      {"other seeds", "scatter", {"numerics.preset=paper"}, 1, seeds},  // seeds N+1 .. 2N
      {"dt 0.1 tR", "dt", {"numerics.preset=paper", "numerics.rayleigh_fraction=0.1"}},
      {"dt 0.35 tR", "dt", {"numerics.preset=paper", "numerics.rayleigh_fraction=0.35"}},
      {"E 1 GPa", "E", {"numerics.preset=paper", "physics.contact.youngs_modulus=1 GPa"}},
      {"E 1e7 corrected", "E", {"numerics.preset=paper", "physics.contact.youngs_modulus=1e7 Pa"}},
      {"E 1e7 uncorrected", "E", {"numerics.preset=paper", "physics.contact.youngs_modulus=1e7 Pa", "physics.heat.area_correction=false"}},
      {"thermal 1", "thermal_interval", {"numerics.preset=paper", "numerics.thermal_interval=1"}},
      {"thermal 500", "thermal_interval", {"numerics.preset=paper", "numerics.thermal_interval=500"}},
      {"shells 1", "shells", {"numerics.preset=paper", "physics.melting.shells=1"}},
      {"shells 10", "shells", {"numerics.preset=paper", "physics.melting.shells=10"}},
      {"cells 6 mm", "cell_size", {"numerics.preset=paper", "physics.fluid.cell_size=6 mm"}},
      {"ring mesh 4 mm", "mesh_size", {"numerics.preset=paper", "geometry.mesh.size=4 mm"}},
      {"coupling 20", "coupling_interval", {"numerics.preset=paper", "numerics.coupling_interval=20"}},
      {"coupling 1000", "coupling_interval", {"numerics.preset=paper", "numerics.coupling_interval=1000"}},
      // Inertia for steps (docs/dem.md): the intervals kept in time, not in steps.
      {"mass scaling dt 0.1 tR0", "mass_scaling",
       {"numerics.preset=paper", "numerics.mass_scaling=true", "numerics.rayleigh_fraction=0.1",
        "numerics.thermal_interval=30", "numerics.coupling_interval=60"}},
      {"density 16", "density_scaling",
       {"numerics.preset=paper", "numerics.density_scaling=16", "numerics.thermal_interval=12", "numerics.coupling_interval=25"}},
      {"density 49", "density_scaling",
       {"numerics.preset=paper", "numerics.density_scaling=49", "numerics.thermal_interval=7", "numerics.coupling_interval=14"}},
      {"2 threads", "threads", {"numerics.preset=paper"}, 2},
      {"accurate", "preset", {"numerics.preset=accurate"}},
      {"fast", "preset", {"numerics.preset=fast"}},
      {"E 3e7 dt 0.35 thermal 200 coupling 500", "combination",
       {"numerics.preset=paper", "physics.contact.youngs_modulus=3e7 Pa", "numerics.rayleigh_fraction=0.35",
        "numerics.thermal_interval=200", "numerics.coupling_interval=500"}},
      {"E 1e7 dt 0.35 thermal 200 coupling 500", "combination",
       {"numerics.preset=paper", "physics.contact.youngs_modulus=1e7 Pa", "numerics.rayleigh_fraction=0.35",
        "numerics.thermal_interval=200", "numerics.coupling_interval=500"}},
      {"E 3e7 dt 0.35 mesh 4 mm thermal 200 coupling 500", "combination",
       {"numerics.preset=paper", "physics.contact.youngs_modulus=3e7 Pa", "numerics.rayleigh_fraction=0.35",
        "geometry.mesh.size=4 mm", "numerics.thermal_interval=200", "numerics.coupling_interval=500"}},
  };
  if (quick) cases.resize(3);
  if (!only.empty()) {
    const std::string list = "," + only + ",";
    std::erase_if(cases, [&](const Case& c) { return list.find("," + c.name + ",") == std::string::npos; });
  }

  std::fprintf(stderr, "work-precision: reduced apparatus (4 g at 140 degC, 3 rpm, 1000 N), %.2f s after 0.15 s of settling, %d seed(s)\n",
               end_time, seeds);
  std::vector<Result> results;
  results.push_back(run(quick ? paper : reference, seeds, end_time, bed_g, out / "cases", reuse));
  // The baseline: the paper case three times, first, in the middle and last (with --reuse too,
  // each run is cached under its own name, so that a reused table keeps its own baseline).
  std::vector<double> paper_wall;
  const auto paper_run = [&](int k) {
    Case c = paper;
    c.name = "paper " + std::to_string(k) + "/3";
    Result r = run(c, seeds, end_time, bed_g, out / "cases", reuse);
    r.c.name = "paper";
    paper_wall.push_back(r.wall);
    return r;
  };
  results.push_back(paper_run(1));
  for (std::size_t k = 0; k < cases.size(); ++k) {
    results.push_back(run(cases[k], seeds, end_time, bed_g, out / "cases", reuse));
    if (k == cases.size() / 2) paper_run(2);
  }
  paper_run(3);
  const double base = median(paper_wall);
  results[1].wall = base;

  const Result& ref = results[0];
  for (auto& r : results) score(r, ref);

  // Pareto front over (wall time, rate error): no other case is both faster and more accurate.
  std::vector<bool> front(results.size(), false);
  for (std::size_t i = 1; i < results.size(); ++i) {
    if (results[i].status != "ok") continue;
    bool dominated = false;
    for (std::size_t j = 1; j < results.size() && !dominated; ++j)
      dominated = j != i && results[j].status == "ok" && results[j].wall <= results[i].wall &&
                  results[j].err_rate <= results[i].err_rate &&
                  (results[j].wall < results[i].wall || results[j].err_rate < results[i].err_rate);
    front[i] = !dominated;
  }

  std::ofstream csv(out / "work_precision.csv");
  csv << "case,knob,threads,status,dt_s,steps,wall_time_s,speedup_vs_paper,molten_final_percent,melting_rate_g_per_min,"
         "molten_l2_error,melting_rate_error,heat_walls_J,heat_friction_J,granules_lost,pareto,reused\n";
  std::printf("\n%-22s %-18s %10s %8s %9s %10s %9s %9s %s\n", "case", "knob", "dt [s]", "wall [s]", "speed-up", "rate [g/min]",
              "L2 err", "rate err", "front");
  for (std::size_t i = 0; i < results.size(); ++i) {
    const Result& r = results[i];
    const double speedup = base / std::max(r.wall, 1e-9);
    csv << '"' << r.c.name << "\"," << r.c.knob << ',' << r.c.threads << ',' << r.status << ',' << r.dt << ',' << r.steps << ','
        << r.wall << ',' << speedup << ',' << r.molten_final << ',' << r.rate << ',' << r.err_l2 << ',' << r.err_rate << ','
        << r.heat_walls << ',' << r.heat_friction << ',' << r.lost << ',' << (front[i] ? 1 : 0) << ',' << (r.reused ? 1 : 0) << '\n';
    std::printf("%-22s %-18s %10.3g %8.1f %9.2f %12.4f %8.2f%% %8.2f%% %s\n", r.c.name.c_str(), r.c.knob.c_str(), r.dt, r.wall,
                speedup, r.rate, 100 * r.err_l2, 100 * r.err_rate, front[i] ? "*" : "");
  }
  csv.close();

  // The plot: every case, the front as a line, the presets marked.
  postprocess::Chart chart;
  chart.title = "Work-precision: reduced apparatus, rate error against wall time";
  chart.x_title = "log10 (wall time / the paper preset's)";
  chart.y_title = "log10 (melting-rate error in %)";
  postprocess::ChartSeries all{"cases", {}, {}, true}, line{"Pareto front", {}, {}, false}, presets{"presets", {}, {}, true};
  std::vector<std::pair<double, double>> f;
  for (std::size_t i = 1; i < results.size(); ++i) {
    const Result& r = results[i];
    if (r.status != "ok") continue;
    const double x = std::log10(std::max(r.wall, 1e-9) / base), y = std::log10(std::max(100 * r.err_rate, 1e-3));
    all.x.push_back(x), all.y.push_back(y);
    if (r.c.knob == "preset") presets.x.push_back(x), presets.y.push_back(y);
    if (front[i]) f.emplace_back(x, y);
  }
  std::sort(f.begin(), f.end());
  for (auto [x, y] : f) line.x.push_back(x), line.y.push_back(y);
  double x_lo = 0, x_hi = 0;
  for (double x : all.x) x_lo = std::min(x_lo, x), x_hi = std::max(x_hi, x);
  postprocess::ChartSeries target{"2 % (fast's bound)", {x_lo, x_hi}, {std::log10(2.0), std::log10(2.0)}, false};
  chart.series = {all, line, presets, target};
  for (const Result& r : results)
    if (r.c.knob == "scatter") {
      Result seed = r;
      score(seed, results[1]);
      const double y = std::log10(std::max(100 * seed.err_rate, 1e-3));
      chart.series.push_back({"scatter of the fill seeds", {x_lo, x_hi}, {y, y}, false});
    }
  try {
    postprocess::VirtualDisplay display;
    postprocess::write_chart_png(chart, out / "work_precision.png");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "no plot: %s\n", e.what());
  }

  for (std::size_t i = 0; i < results.size(); ++i)
    if (results[i].c.name == "fast")
      std::printf("\nfast: %.2fx the paper preset's speed at a melting-rate error of %.2f %% (target: >= 10x at <= 2 %%)\n",
                  base / results[i].wall, 100 * results[i].err_rate);
  for (const Result& r : results)
    if (r.c.knob == "scatter") {
      Result seed = r;
      score(seed, results[1]);
      std::printf("paper's wall time: median %.1f s of %zu runs; scatter from the fill seeds alone (other seeds against "
                  "paper): rate %.2f %%, L2 %.2f %%\n",
                  base, paper_wall.size(), 100 * seed.err_rate, 100 * seed.err_l2);
    }
  std::printf("files: %s, %s\n", (out / "work_precision.csv").c_str(), (out / "work_precision.png").c_str());
  return 0;
}
