// No allocation inside the time step once running: the global operator new is counted (this test
// binary's own), a bed of granules with a rotating mesh paddle, contact heat and the thermal
// update is run until its buffers have grown (settling, neighbour rebuilds, re-sorts), then run on
// with the counter on. On 1 and 2 threads.
#include "../support/meshes.hpp"

#include <meltsim/solver/dem/dem_system.hpp>
#include <meltsim/solver/heat/thermal_system.hpp>

#include <omp.h>

#include <gtest/gtest.h>

#include <atomic>
#include <execinfo.h>
#include <cstdlib>
#include <new>

// ThreadSanitizer's runtime (clang links it statically) defines operator new itself, so the test
// cannot count there: under TSan it runs the same steps for their races only (scripts/sanitize --thread).
#if defined(__SANITIZE_THREAD__)
#define MELTSIM_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define MELTSIM_TSAN 1
#endif
#endif

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};

void* counted(std::size_t n, std::size_t align) {
  if (g_counting.load(std::memory_order_relaxed)) {
    // MELTSIM_ALLOC_TRACE=1: where the first allocations come from (backtrace does not allocate once loaded)
    if (g_allocations.fetch_add(1, std::memory_order_relaxed) < 3 && std::getenv("MELTSIM_ALLOC_TRACE")) {
      g_counting = false;
      void* frames[16];
      backtrace_symbols_fd(frames, backtrace(frames, 16), 2);
      g_counting = true;
    }
  }
  n = n ? n : 1;
  void* p = align > alignof(std::max_align_t) ? std::aligned_alloc(align, (n + align - 1) / align * align) : std::malloc(n);
  if (!p) throw std::bad_alloc();
  return p;
}
}  // namespace

#ifndef MELTSIM_TSAN
void* operator new(std::size_t n) { return counted(n, 0); }
void* operator new[](std::size_t n) { return counted(n, 0); }
void* operator new(std::size_t n, std::align_val_t a) { return counted(n, std::size_t(a)); }
void* operator new[](std::size_t n, std::align_val_t a) { return counted(n, std::size_t(a)); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
// The nothrow forms as well: they are counted too, and a library's new(std::nothrow) pairs with the
// free() above (under ASan its own nothrow new did not: alloc-dealloc-mismatch in libfreeimage).
namespace {
void* counted_nothrow(std::size_t n, std::size_t align) noexcept {
  try {
    return counted(n, align);
  } catch (...) {
    return nullptr;
  }
}
}  // namespace
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return counted_nothrow(n, 0); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return counted_nothrow(n, 0); }
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept { return counted_nothrow(n, std::size_t(a)); }
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept { return counted_nothrow(n, std::size_t(a)); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
#endif

using namespace meltsim::solver;
using meltsim::geometry::Vec3;

namespace {
long allocations_while_running(int threads) {
  omp_set_num_threads(threads);
  const double r = 1.75e-3, L = 0.03;
  dem::Particles p;
  p.density = 900;
  for (int k = 0; k < 600; ++k)  // a loose lattice above the paddle, 8 x 8 per layer
    p.add(0.003 + 0.0034 * (k % 8), 0.003 + 0.0034 * (k / 8 % 8), 0.014 + 0.0038 * (k / 64), r, 0, 0, 0);
  for (auto& t : p.temperature) t = 400;
  dem::Walls walls;
  const char* names[6] = {"xmin", "xmax", "ymin", "ymax", "zmin", "zmax"};
  for (int f = 0; f < 6; ++f) walls.add_plane(names[f], f / 2, (f % 2) * (f / 2 == 2 ? 0.08 : L), f % 2 ? -1 : 1, 473.15);
  walls.add_mesh("paddle", meltsim::test::cube(Vec3(0.005, 0.013, 0.001), Vec3(0.025, 0.017, 0.007)),
                 dem::RigidMotion::rotate(Vec3::UnitZ(), Vec3(0.015, 0.015, 0), 30), 450.0, 0.004);
  dem::DemSettings s;
  s.particle_particle = s.particle_wall = dem::MaterialPair::between(1e8, 0.4, 1e8, 0.4, 0.6, 0.3, 0, 1, false);
  s.dt = 0.2 * dem::rayleigh_time(r, 900, 1e8, 0.4);
  s.skin = 0.5 * r;
  s.domain.expand(Vec3(-0.01, -0.01, -0.01));
  s.domain.expand(Vec3(L + 0.01, L + 0.01, 0.09));
  s.heat.conduction = s.heat.friction = true;
  s.heat.pp_conductivity = 0.2, s.heat.pw_conductivity = 0.4;
  dem::DemSystem dem(std::move(p), std::move(walls), s);
  heat::ThermalSettings ts;
  ts.material = {900, 0.2, 2000, 1e4, 80e3, 0.1};
  ts.shells = 3;
  ts.melting = false;
  heat::ThermalSystem thermal(dem.particles(), std::move(ts));
  std::vector<std::uint8_t> molten;
  const auto advance = [&](int chunks) {
    for (int c = 0; c < chunks; ++c) {
      dem.run(50);
      thermal.update(dem.particles(), 50 * s.dt, molten);
    }
  };
  advance(800);  // 40 000 steps: the bed falls, settles on the turning paddle, the lists rebuild and re-sort
  const std::size_t rebuilds = dem.neighbors().rebuilds();
  g_allocations = 0;
  g_counting = true;
  advance(400);
  g_counting = false;
  EXPECT_GT(dem.neighbors().rebuilds(), rebuilds) << "no neighbour rebuild while counting: the test proves less";
  return g_allocations.load();
}
}  // namespace

#ifndef MELTSIM_TSAN
TEST(NoAllocation, TheTimeStepAllocatesNothingOnOneThread) { EXPECT_EQ(allocations_while_running(1), 0); }
TEST(NoAllocation, TheTimeStepAllocatesNothingOnTwoThreads) { EXPECT_EQ(allocations_while_running(2), 0); }
#else
TEST(NoAllocation, TheTimeStepRunsRaceFreeOnTwoThreads) {
  allocations_while_running(2);  // a race aborts the run (TSAN_OPTIONS=halt_on_error=1)
  GTEST_SKIP() << "allocations not counted under ThreadSanitizer (its runtime owns operator new); races checked";
}
#endif
