// The apparatus ring's wall contacts, from its triangles against from its exact surface
// (geometry.mesh.wall_contacts): the same granules lying on the turning ring, both in one process,
// alternating, the median of several runs.
//   bench_ring_contacts [RUNS] [MESH_SIZE_MM]   (default 5 runs, the shipped 2 mm mesh)
// Granules: a layer over the prechamber's footprint (30 x 50 mm), each lowered onto the ring's exact
// surface until it overlaps by 0.1 mm; the ring turns at 3 rpm with a step of 1.8e-6 s (the shipped
// scene's) for 20 000 steps, so about 6 mm of its surface (grooves, lips, land) passes under them.
#include <meltsim/geometry/builder.hpp>
#include <meltsim/solver/dem/grooved_ring.hpp>
#include <meltsim/solver/dem/walls.hpp>

#include "process.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <random>
#include <vector>

using namespace meltsim;
using geometry::Vec3;
namespace dem = solver::dem;

using meltsim::bench::median;

namespace {

constexpr double kRadius = 0.00175, kSkin = 0.5 * kRadius, kDt = 1.8e-6;
constexpr int kSteps = 20000;

struct Result {
  double seconds = 0;
  long contacts = 0;
};

Result run(const geometry::TriangleMesh& mesh, const geometry::ApparatusParams& spec, bool exact,
           const std::vector<Vec3>& at) {
  dem::Particles p;
  p.density = 900;
  for (const Vec3& x : at) p.add(x.x(), x.y(), x.z(), kRadius);
  dem::Walls walls;
  const double R = spec.ring.diameter / 2;
  walls.add_mesh("ring", mesh, dem::RigidMotion::rotate(Vec3::UnitX(), Vec3(0, 0, -R), 3), 473.15, 2 * kRadius);
  if (exact) walls.set_exact_surface(0, std::make_unique<dem::GroovedRing>(R, spec.ring.width, spec.ring.grooves));
  walls.attach(p, 3, kSkin);
  walls.refresh(p);
  std::vector<dem::WallContact> got;
  std::vector<dem::WallLoad> loads(1);
  Result r;
  const auto start = std::chrono::steady_clock::now();
  for (int step = 0; step < kSteps; ++step) {
    walls.move(kDt, loads);
    if (walls.needs_refresh()) walls.refresh(p);
    walls.begin_step(p, 1);
    walls.contacts(p, 0, p.size(), 0, got);
    r.contacts += long(got.size());
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::atoi(argv[1]) : 5;
  geometry::ApparatusParams spec;
  spec.ring.grooves = {17, 0.0055, 0.003, geometry::GroovePattern::helical, 30 * std::numbers::pi / 180};
  if (argc > 2) spec.mesh_size = std::atof(argv[2]) * 1e-3;
  const auto model = geometry::build_apparatus(spec, {false, {}});
  const auto& mesh = model.find("ring")->mesh;
  const double R = spec.ring.diameter / 2;
  // One granule per 3.5 mm square of the footprint, jittered, lowered radially onto the surface.
  const dem::GroovedRing surface(R, spec.ring.width, spec.ring.grooves);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> jitter(-0.7e-3, 0.7e-3);
  std::vector<Vec3> at;
  std::vector<dem::MeshContact> found;
  for (double x = -0.013; x <= 0.013; x += 0.0035)
    for (double y = -0.023; y <= 0.023; y += 0.0035) {
      const double theta = (y + jitter(rng)) / R, xx = x + jitter(rng);
      double lo = R - 0.003, hi = R + kRadius;  // deepest overlap above 0.1 mm / below
      for (int k = 0; k < 60; ++k) {
        const double rho = (lo + hi) / 2;
        found.clear();
        surface.contacts(Vec3(xx, rho * std::sin(theta), rho * std::cos(theta) - R), kRadius, found);
        double deepest = 0;
        for (const auto& c : found) deepest = std::max(deepest, c.overlap);
        (deepest > 1e-4 ? lo : hi) = rho;
      }
      at.emplace_back(xx, hi * std::sin(theta), hi * std::cos(theta) - R);
    }
  std::printf("ring meshed at %.1f mm: %zu triangles; %zu granules on it; %d steps a run\n", spec.mesh_size * 1e3,
              mesh.size(), at.size(), kSteps);
  std::vector<double> tri, ex;
  for (int k = 0; k < runs; ++k) {
    const Result a = run(mesh, spec, false, at), b = run(mesh, spec, true, at);
    tri.push_back(a.seconds), ex.push_back(b.seconds);
    std::printf("run %d: triangles %.3f s (%.0f ns a contact, %.3f contacts a granule), exact %.3f s (%.0f ns, %.3f)\n",
                k + 1, a.seconds, 1e9 * a.seconds / a.contacts, double(a.contacts) / kSteps / at.size(), b.seconds,
                1e9 * b.seconds / b.contacts, double(b.contacts) / kSteps / at.size());
  }
  std::printf("medians: triangles %.3f s, exact %.3f s: exact %.2fx faster\n", median(tri), median(ex),
              median(tri) / median(ex));
}
