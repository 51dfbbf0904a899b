// Skipping what a scene does not need: the cost of each scene type, and that leaving a module out
// changes no result where that module contributes nothing.
// A bed of PP granules in a closed box of plane walls (examples/scenes/box.json's box, fewer
// granules), the same fixed time step in every run (E softened to 1e8 Pa), one thread. Each pair runs a module that can
// contribute nothing here against the same scene without it (the module skipped):
//   heat       every wall and granule at 20 degC, no frictional heat, no convection
//   fluid      the fluid grid in static mode with no drag and no convection to feel it; the air's
//              buoyancy (1.3e-3 of a granule's weight) still acts, so this pair differs by that
//              physics, amplified by the bed's chaos: not a skipping error
//   melting    a 200 degC floor, the granules far below the melting temperature for the whole run
// For each pair: the wall times (median of `runs`, alternating), their ratio, summary.json's
// modules of both, and the largest difference in the final positions (relative to the diameter)
// and temperatures (K) of the granules matched by id. Then the scene types on their own: DEM
// only, DEM + heat, heat + melting, + fluid static, + fluid flow (examples/scenes/melting-box.json
// for the melting ones), each with its particle-steps per second.
//   bench_skipping [runs] [end_time_s]
#include <meltsim/solver/scene.hpp>
#include <meltsim/solver/simulation.hpp>

#include "process.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

using namespace meltsim;

using meltsim::bench::median;

namespace {

const std::string kBox = std::string(MELTSIM_SOURCE_DIR) + "/examples/scenes/box.json";
const std::string kMeltingBox = std::string(MELTSIM_SOURCE_DIR) + "/examples/scenes/melting-box.json";

struct Outcome {
  double wall = 0, particle_steps_per_s = 0;
  std::string modules, status;
  std::map<std::uint32_t, std::array<double, 4>> state;  // id -> x, y, z, T
};

Outcome run_once(const std::string& file, std::vector<std::string> set) {
  set.push_back("output.vtk=false");
  set.push_back("output.hdf5=false");
  set.push_back("output.images=false");
  const solver::Scene scene = solver::load_scene(file, set);
  solver::Simulation sim(scene, 1);
  solver::RunObserver quiet;
  const solver::RunSummary s = sim.run(quiet);
  Outcome o;
  o.wall = s.wall_time_s, o.particle_steps_per_s = s.particle_steps_per_s;
  o.status = s.status == "ok" ? "ok" : s.status + ": " + s.reason;
  for (const auto& m : s.modules) o.modules += (o.modules.empty() ? "" : "+") + m;
  const auto& p = sim.dem().particles();
  for (std::size_t i = 0; i < p.size(); ++i) o.state[p.id[i]] = {p.x[i], p.y[i], p.z[i], p.temperature[i]};
  return o;
}

struct Pair {
  std::string name;
  std::vector<std::string> with, without;  // on top of the common box scene
};

}  // namespace

int main(int argc, char** argv) try {
  const int runs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 3;
  const double end_time = argc > 2 ? std::atof(argv[2]) : 0.2;
  const double d = 3.5e-3;
  // 500 granules, settling 0.1 s, then end_time; dt fixed so that every variant steps alike (the
  // automatic step depends on whether particles can shrink).
  const std::vector<std::string> box = {"particles.fill.count=500", "numerics.settle_time=0.1 s",
                                        "numerics.end_time=" + std::to_string(end_time), "numerics.dt=1.5e-6 s",
                                        "physics.contact.youngs_modulus=1e8 Pa", "physics.melting.r_min=0.3",
                                        "output.interval=0.1 s"};
  const std::string cold = "geometry.walls.temperature=20 degC";
  const std::vector<Pair> pairs = {
      {"heat",
       {cold, "physics.heat={\"friction_heating\": false, \"convection\": {\"model\": \"none\"}}",
        "physics.melting.enabled=false"},
       {cold, "physics.heat=false", "physics.melting.enabled=false"}},
      {"fluid",
       {cold, "physics.heat={\"convection\": {\"model\": \"none\"}, \"friction_heating\": false}",
        "physics.fluid={\"enabled\": true, \"mode\": \"static\", \"drag\": \"none\"}"},
       {cold, "physics.heat={\"convection\": {\"model\": \"none\"}, \"friction_heating\": false}",
        "physics.fluid.enabled=false"}},
      {"melting", {"physics.melting.enabled=true"}, {"physics.melting.enabled=false"}},
  };

  std::printf("bench_skipping: %d runs each, 500 granules, 0.1 s settling + %.2f s, dt 1.5e-6 s (E 1e8 Pa), 1 thread\n\n", runs, end_time);
  std::printf("%-8s %-28s %-28s %9s %9s %7s %12s %10s\n", "module", "modules (with)", "modules (skipped)", "with [s]",
              "skip [s]", "ratio", "max dx / d", "max dT [K]");
  for (const auto& pr : pairs) {
    std::vector<double> with_wall, without_wall;
    Outcome w, wo;
    for (int k = 0; k < runs; ++k) {
      std::vector<std::string> a = box, b = box;
      a.insert(a.end(), pr.with.begin(), pr.with.end());
      b.insert(b.end(), pr.without.begin(), pr.without.end());
      w = run_once(kBox, a);
      wo = run_once(kBox, b);
      with_wall.push_back(w.wall), without_wall.push_back(wo.wall);
    }
    double dx = 0, dT = 0;
    std::size_t unmatched = 0;
    for (const auto& [id, s] : w.state) {
      const auto it = wo.state.find(id);
      if (it == wo.state.end()) {
        ++unmatched;
        continue;
      }
      const auto& t = it->second;
      dx = std::max(dx, std::hypot(s[0] - t[0], s[1] - t[1], s[2] - t[2]) / d);
      dT = std::max(dT, std::abs(s[3] - t[3]));
    }
    const double mw = median(with_wall), mwo = median(without_wall);
    std::printf("%-8s %-28s %-28s %9.3f %9.3f %7.2f %12.3g %10.3g%s%s%s\n", pr.name.c_str(), w.modules.c_str(),
                wo.modules.c_str(), mw, mwo, mw / mwo, dx, dT, unmatched ? "  (particles unmatched)" : "",
                w.status == "ok" ? "" : ("  with: " + w.status).c_str(), wo.status == "ok" ? "" : ("  skipped: " + wo.status).c_str());
  }

  std::printf("\nscene types (median of %d):\n%-34s %-36s %9s %14s\n", runs, "scene", "modules", "wall [s]", "particle-steps/s");
  struct Type {
    std::string name, file;
    std::vector<std::string> set;
  };
  const std::vector<Type> types = {
      {"box, DEM only", kBox, {"physics.heat=false", "physics.melting.enabled=false"}},
      {"box, DEM + heat", kBox, {"physics.melting.enabled=false"}},
      {"box, DEM + heat + 3 shells", kBox, {}},
      {"melting box, fluid static", kMeltingBox, {"numerics.end_time=1 s", "physics.fluid.mode=static"}},
      {"melting box, fluid flow", kMeltingBox, {"numerics.end_time=1 s", "physics.fluid.mode=flow"}},
  };
  for (const auto& t : types) {
    std::vector<std::string> set = t.file == kBox ? box : std::vector<std::string>{};
    set.insert(set.end(), t.set.begin(), t.set.end());
    std::vector<double> wall, rate;
    Outcome o;
    for (int k = 0; k < runs; ++k) o = run_once(t.file, set), wall.push_back(o.wall), rate.push_back(o.particle_steps_per_s);
    std::printf("%-34s %-36s %9.3f %14.3g%s\n", t.name.c_str(), o.modules.c_str(), median(wall), median(rate),
                o.status == "ok" ? "" : ("  " + o.status).c_str());
  }
  return 0;
}
catch (const std::exception& e) {
  std::fprintf(stderr, "bench_skipping: %s\n", e.what());
  return 1;
}
