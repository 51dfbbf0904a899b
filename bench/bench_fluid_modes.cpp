// The cost of the melt/air flow: one small melting scene (60 PP granules just below Tm in a closed
// 20 mm box with hot walls, 4 mm cells, an outlet in a bottom corner, small latent heat) run with
// physics.fluid.mode = static and = flow, alternately, `runs` times each, one thread. Prints the
// median wall time of each mode and their ratio (flow / static: the baseline is static, measured in
// the same run), the melting rates of both, and the share of the run spent in the fluid couplings.
// Then the shipped apparatus scene (examples/scenes/apparatus.json, its own fluid mode) for a
// short run on one thread: the share of its coupled steps spent in the fluid.
//   bench_fluid_modes [end_time_s] [runs] [apparatus_end_time_s (0: skip)]
#include <meltsim/solver/scene.hpp>
#include <meltsim/solver/simulation.hpp>

#include "process.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

using namespace meltsim;

using meltsim::bench::median;

namespace {
// examples/scenes/melting-box.json, 1.5 s by default, output every 0.25 s without VTK files
const std::string kScene = std::string(MELTSIM_SOURCE_DIR) + "/examples/scenes/melting-box.json";

struct Result {
  double wall = 0, rate = 0, molten = 0, fluid_share = 0, flow_steps = 0, iterations = 0;
};

Result run(const std::string& mode, double end_time) {
  solver::Scene scene = solver::load_scene(kScene, {"physics.fluid.mode=" + mode, "numerics.end_time=" + std::to_string(end_time),
                                                    "numerics.coupling_interval=40", "output.interval=0.25", "output.vtk=false"});
  solver::Simulation sim(scene, 1);
  solver::RunObserver quiet;
  const solver::RunSummary s = sim.run(quiet);
  if (s.status != "ok") {
    std::fprintf(stderr, "%s run failed: %s\n", mode.c_str(), s.reason.c_str());
    std::exit(1);
  }
  Result r{s.wall_time_s, s.melted_rate_g_per_min, s.melted_mass_percent, s.fluid.value("wall_time_share", 0.0)};
  if (s.fluid.contains("flow")) {
    r.flow_steps = s.fluid["flow"]["steps"].get<double>();
    r.iterations = s.fluid["flow"]["linear_iterations"].get<double>();
  }
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const double end_time = argc > 1 ? std::atof(argv[1]) : 1.5;
  const int runs = argc > 2 ? std::atoi(argv[2]) : 3;
  std::vector<double> wall[2], share[2];
  Result last[2];
  const char* modes[2] = {"static", "flow"};
  for (int k = 0; k < runs; ++k)
    for (int m = 0; m < 2; ++m) {  // alternate, so that a change of the machine's load hits both
      last[m] = run(modes[m], end_time);
      wall[m].push_back(last[m].wall);
      share[m].push_back(last[m].fluid_share);
      std::printf("run %d %-6s: %.3f s wall, melting rate %.5g g/min, molten %.2f %%, fluid share %.1f %%\n", k + 1,
                  modes[m], last[m].wall, last[m].rate, last[m].molten, 100 * last[m].fluid_share);
    }
  const double ws = median(wall[0]), wf = median(wall[1]);
  std::printf("\n%g s simulated, %d runs each, 1 thread, median wall time:\n", end_time, runs);
  std::printf("  static %.3f s (fluid share %.1f %%)\n", ws, 100 * median(share[0]));
  std::printf("  flow   %.3f s (fluid share %.1f %%; %.0f flow steps, %.1f CG iterations per step)\n", wf,
              100 * median(share[1]), last[1].flow_steps, last[1].iterations / std::max(1.0, last[1].flow_steps));
  std::printf("  ratio flow / static: %.2f\n", wf / ws);
  std::printf("  melting rate: static %.5g g/min, flow %.5g g/min (%+.1f %%)\n", last[0].rate, last[1].rate,
              100 * (last[1].rate / last[0].rate - 1));

  const double apparatus_end = argc > 3 ? std::atof(argv[3]) : 0.5;
  if (apparatus_end <= 0) return 0;
  const auto file = std::string(MELTSIM_SOURCE_DIR) + "/examples/scenes/apparatus.json";
  solver::Scene scene = solver::load_scene(
      file, {"numerics.end_time=" + std::to_string(apparatus_end), "numerics.settle_time=" + std::to_string(0.6 * apparatus_end)});
  solver::Simulation sim(scene, 1);
  solver::RunObserver quiet;
  const solver::RunSummary s = sim.run(quiet);
  if (s.status != "ok") {
    std::fprintf(stderr, "apparatus run failed: %s\n", s.reason.c_str());
    return 1;
  }
  std::printf("\napparatus (%s, fluid mode %s), %g s simulated (settling to %g s), 1 thread: %.1f s wall, "
              "fluid share %.1f %% of the run\n",
              file.c_str(), s.fluid.value("mode", std::string("?")).c_str(), apparatus_end, 0.6 * apparatus_end,
              s.wall_time_s, 100 * s.fluid.value("wall_time_share", 0.0));
  return 0;
}
