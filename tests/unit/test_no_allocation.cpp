// No allocation inside the time step once running, and the heap a granule costs: the global
// operator new is counted (this test binary's own), a bed of granules with a rotating mesh paddle, contact heat and the thermal
// update is run until its buffers have grown (settling, neighbour rebuilds, re-sorts), then run on
// with the counter on. On 1 and 2 threads.
#include "../support/meshes.hpp"

#include <meltsim/solver/dem/dem_system.hpp>
#include <meltsim/solver/heat/thermal_system.hpp>

#include <omp.h>

#include <gtest/gtest.h>

#include <atomic>
#include <execinfo.h>
#include <malloc.h>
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
std::atomic<long> g_live{0};  // heap bytes in use (malloc_usable_size), for the memory test

void release(void* p) noexcept {
  if (p) g_live.fetch_sub(long(malloc_usable_size(p)), std::memory_order_relaxed);
  std::free(p);
}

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
  g_live.fetch_add(long(malloc_usable_size(p)), std::memory_order_relaxed);
  return p;
}
}  // namespace

#ifndef MELTSIM_TSAN
void* operator new(std::size_t n) { return counted(n, 0); }
void* operator new[](std::size_t n) { return counted(n, 0); }
void* operator new(std::size_t n, std::align_val_t a) { return counted(n, std::size_t(a)); }
void* operator new[](std::size_t n, std::align_val_t a) { return counted(n, std::size_t(a)); }
void operator delete(void* p) noexcept { release(p); }
void operator delete[](void* p) noexcept { release(p); }
void operator delete(void* p, std::size_t) noexcept { release(p); }
void operator delete[](void* p, std::size_t) noexcept { release(p); }
void operator delete(void* p, std::align_val_t) noexcept { release(p); }
void operator delete[](void* p, std::align_val_t) noexcept { release(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { release(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { release(p); }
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
void operator delete(void* p, const std::nothrow_t&) noexcept { release(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { release(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { release(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { release(p); }
#endif

using namespace meltsim::solver;
using meltsim::geometry::Vec3;

namespace {
// The bed: `count` granules in a loose lattice above the paddle (8 x 8 per layer), in a box `height`
// tall; `meshes` 3: two more mesh parts, still plates at two heights of the box's side (as the
// apparatus has three: ring, stamp, prechamber).
template <class Then>
void with_bed(int count, double height, Then&& then, int meshes = 1) {
  const double r = 1.75e-3, L = 0.03;
  dem::Particles p;
  p.density = 900;
  p.reserve(std::size_t(count));  // as the fills do: the arrays hold no room to spare
  for (int k = 0; k < count; ++k)
    p.add(0.003 + 0.0034 * (k % 8), 0.003 + 0.0034 * (k / 8 % 8), 0.014 + 0.0038 * (k / 64), r, 0, 0, 0);
  for (auto& t : p.temperature) t = 400;
  dem::Walls walls;
  const char* names[6] = {"xmin", "xmax", "ymin", "ymax", "zmin", "zmax"};
  for (int f = 0; f < 6; ++f) walls.add_plane(names[f], f / 2, (f % 2) * (f / 2 == 2 ? height : L), f % 2 ? -1 : 1, 473.15);
  walls.add_mesh("paddle", meltsim::test::cube(Vec3(0.005, 0.013, 0.001), Vec3(0.025, 0.017, 0.007)),
                 dem::RigidMotion::rotate(Vec3::UnitZ(), Vec3(0.015, 0.015, 0), 30), 450.0, 0.004);
  for (int k = 1; k < meshes; ++k)
    walls.add_mesh("plate" + std::to_string(k), meltsim::test::cube(Vec3(0.0, 0.0, 0.02 * k), Vec3(0.002, L, 0.02 * k + 0.01)),
                   dem::RigidMotion::fixed(), 450.0, 0.004);
  dem::DemSettings s;
  s.particle_particle = s.particle_wall = dem::MaterialPair::between(1e8, 0.4, 1e8, 0.4, 0.6, 0.3, 0, 1, false);
  s.dt = 0.2 * dem::rayleigh_time(r, 900, 1e8, 0.4);
  s.skin = 0.5 * r;
  s.domain.expand(Vec3(-0.01, -0.01, -0.01));
  s.domain.expand(Vec3(L + 0.01, L + 0.01, height + 0.01));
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
  then(dem, advance);
}

long allocations_while_running(int threads) {
  omp_set_num_threads(threads);
  long count = -1;
  with_bed(600, 0.08, [&](dem::DemSystem& dem, auto&& advance) {
    advance(800);  // 40 000 steps: the bed falls, settles on the turning paddle, the lists rebuild and re-sort
    const std::size_t rebuilds = dem.neighbors().rebuilds();
    g_allocations = 0;
    g_counting = true;
    advance(400);
    g_counting = false;
    EXPECT_GT(dem.neighbors().rebuilds(), rebuilds) << "no neighbour rebuild while counting: the test proves less";
    count = g_allocations.load();
  });
  return count;
}

// Heap bytes the running system holds for `count` granules (after settling: every buffer grown).
long live_bytes(int count, int meshes = 1) {
  omp_set_num_threads(1);
  const long before = g_live.load();
  long held = 0;
  with_bed(
      count, 0.16,
      [&](dem::DemSystem&, auto&& advance) {
        advance(400);
        held = g_live.load() - before;
      },
      meshes);
  return held;
}
}  // namespace

#ifndef MELTSIM_TSAN
TEST(NoAllocation, TheTimeStepAllocatesNothingOnOneThread) { EXPECT_EQ(allocations_while_running(1), 0); }
TEST(NoAllocation, TheTimeStepAllocatesNothingOnTwoThreads) { EXPECT_EQ(allocations_while_running(2), 0); }

// What a granule with 3 shells and its contact history costs (pairs, wall contacts, mesh
// candidates, with the room every buffer keeps to grow without allocating): the difference of two
// bed sizes, so that the walls, the paddle's mesh and the threads' fixed buffers cancel. Issue 8's
// budget is 1 KB: 814 B measured (1838 B before session 18, 1527 B before session 19, 950 B
// before session 22). Where it goes, per granule (live allocations by size, 800 granules): the
// particle arrays 352 B (38 doubles, the position at the last rebuild, the shells' radii), the
// wall contact history 192 B (6 slots of a 32-bit key and step and 3 history values), the pairs
// 227 B (list, history and flags at up to twice the pair count, the rebuild's saved history at
// twice the contacts), the shells' temperatures and the lists' indices 48 B; the paddle's
// candidates and their test 140 B a granule near it (a pool's slot), 4 B for the others.
TEST(Memory, AGranuleWithThreeShellsAndItsContactHistoryCostsUnderOneKilobyte) {
  const long small = live_bytes(400), large = live_bytes(800);
  const double per_particle = double(large - small) / 400;
  std::printf("heap held by the running bed: 400 granules %.1f kB, 800 granules %.1f kB: %.0f B per granule "
              "(issue 8's budget: 1024 B)\n", small / 1024.0, large / 1024.0, per_particle);
  EXPECT_LT(per_particle, 1024);
}

// The same with three mesh parts (two plates at the side): a part keeps candidates only for the
// granules near it, 878 B measured (1275 B when every part kept them for every granule).
TEST(Memory, WithThreeMeshPartsAGranuleCostsUnderOneKilobyte) {
  const long small = live_bytes(400, 3), large = live_bytes(800, 3);
  const double per_particle = double(large - small) / 400;
  std::printf("with three mesh parts: 400 granules %.1f kB, 800 granules %.1f kB: %.0f B per granule\n",
              small / 1024.0, large / 1024.0, per_particle);
  EXPECT_LT(per_particle, 1024);
}
#else
TEST(NoAllocation, TheTimeStepRunsRaceFreeOnTwoThreads) {
  allocations_while_running(2);  // a race aborts the run (TSAN_OPTIONS=halt_on_error=1)
  GTEST_SKIP() << "allocations not counted under ThreadSanitizer (its runtime owns operator new); races checked";
}
#endif
