// Geometry generation time: the default apparatus (17 helical grooves) and the default screw,
// median of several runs, against a smooth-ring apparatus built in the same process.
#include <meltsim/geometry/builder.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <numbers>
#include <vector>

using namespace meltsim::geometry;

static double median_seconds(int runs, const std::function<void()>& f) {
  std::vector<double> t;
  for (int i = 0; i < runs; ++i) {
    const auto a = std::chrono::steady_clock::now();
    f();
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::atoi(argv[1]) : 3;
  ApparatusParams smooth;
  ApparatusParams helical;
  helical.ring.grooves = {17, 0.0055, 0.003, GroovePattern::helical, 30 * std::numbers::pi / 180};
  const ExtruderParams screw;
  const BuildOptions parts_only{false, {}}, with_fluid{true, {}};
  const double t_smooth = median_seconds(runs, [&] { build_apparatus(smooth, parts_only); });
  const double t_helical = median_seconds(runs, [&] { build_apparatus(helical, parts_only); });
  const double t_helical_fluid = median_seconds(runs, [&] { build_apparatus(helical, with_fluid); });
  const double t_screw = median_seconds(runs, [&] { build_extruder(screw, parts_only); });
  const double t_screw_fluid = median_seconds(runs, [&] { build_extruder(screw, with_fluid); });
  std::printf("geometry build times, median of %d runs (mesh size 2 mm)\n", runs);
  std::printf("%-44s %8s %10s\n", "case", "time [s]", "vs smooth");
  auto row = [&](const char* name, double t) { std::printf("%-44s %8.2f %10.2f\n", name, t, t / t_smooth); };
  row("apparatus, smooth ring, parts (baseline)", t_smooth);
  row("apparatus, 17 helical grooves, parts", t_helical);
  row("apparatus, 17 helical grooves, parts + fluid", t_helical_fluid);
  row("screw extruder (default, 600 mm), parts", t_screw);
  row("screw extruder (default, 600 mm), parts + fluid", t_screw_fluid);
}
