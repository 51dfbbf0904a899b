// DEM building blocks: particle arrays, the neighbour list against brute force, history hand-over,
// coefficient formulas, the Rayleigh time, the fill.
#include <meltsim/solver/dem/contact_models.hpp>
#include <meltsim/solver/dem/dem_system.hpp>
#include <meltsim/solver/dem/force_kernel.hpp>
#include <meltsim/solver/dem/neighbor_list.hpp>
#include <meltsim/solver/dem/spin_barrier.hpp>
#include <meltsim/solver/dem/team_choice.hpp>
#include <meltsim/solver/particle_fill.hpp>
#include <meltsim/solver/scene.hpp>

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <memory>
#include <random>
#include <set>
#include <thread>

using namespace meltsim::solver;
using namespace meltsim::solver::dem;
using meltsim::geometry::Aabb;
using meltsim::geometry::Vec3;

namespace {
Particles random_cloud(int n, unsigned seed) {
  Particles p;
  p.density = 900;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 0.03), r(0.5e-3, 1.5e-3);
  for (int i = 0; i < n; ++i) p.add(u(rng), u(rng), u(rng), r(rng));
  return p;
}
Aabb cube(double lo, double hi) {
  Aabb b;
  b.expand(Vec3::Constant(lo));
  b.expand(Vec3::Constant(hi));
  return b;
}
std::set<std::pair<std::uint32_t, std::uint32_t>> pairs_by_id(const Particles& p, const NeighborList& l, double skin) {
  std::set<std::pair<std::uint32_t, std::uint32_t>> s;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (auto k = l.start[i]; k < l.start[i + 1]; ++k) {
      const auto j = l.j[k];
      EXPECT_GT(j, i);
      const double d = std::hypot(p.x[i] - p.x[j], p.y[i] - p.y[j], p.z[i] - p.z[j]);
      EXPECT_LT(d, p.radius[i] + p.radius[j] + skin);
      s.insert(std::minmax(p.id[i], p.id[j]));
    }
  return s;
}
}  // namespace

TEST(DemCore, NeighborListMatchesBruteForce) {
  Particles p = random_cloud(600, 3);
  const double skin = 0.4e-3;
  NeighborList list(cube(0, 0.03), skin, 3);
  list.update(p, true);
  const auto found = pairs_by_id(p, list, skin);
  std::size_t expected = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double d = std::hypot(p.x[i] - p.x[j], p.y[i] - p.y[j], p.z[i] - p.z[j]);
      if (d < p.radius[i] + p.radius[j] + skin) {
        ++expected;
        EXPECT_TRUE(found.count(std::minmax(p.id[i], p.id[j]))) << i << " " << j;
      }
    }
  EXPECT_EQ(found.size(), expected);
  EXPECT_GT(expected, 100u);
}

// Two threads take the two halves of the particle order: sorted along the bed's longest side, a
// flat bed (the shipped scene's pressed bed: 29 x 47 x 13 mm) is cut across that side, and only the
// pairs near the cut cross. Cut across its height (cells in z-major order) a third of the first
// half's pairs crossed.
TEST(DemCore, ASortedFlatBedIsCutAcrossItsLongestSide) {
  Particles p;
  p.density = 900;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> ux(0.0, 0.03), uy(0.0, 0.048), uz(0.0, 0.012);
  for (int i = 0; i < 600; ++i) p.add(ux(rng), uy(rng), uz(rng), 1.6e-3);
  Aabb box;
  box.expand(Vec3(-0.005, -0.005, -0.005));
  box.expand(Vec3(0.05, 0.05, 0.05));
  NeighborList list(box, 0.4e-3, 3, /*sort_every=*/1);
  list.update(p, true);
  const std::size_t half = p.size() / 2;
  double y_first = 0, y_second = 0;
  std::size_t pairs = 0, crossing = 0;
  for (std::size_t i = 0; i < p.size(); ++i) (i < half ? y_first : y_second) += p.y[i];
  for (std::size_t i = 0; i < half; ++i)
    for (auto k = list.start[i]; k < list.start[i + 1]; ++k) ++pairs, crossing += list.j[k] >= half;
  EXPECT_LT(y_first / double(half), 0.4 * 0.048);  // the first half lies at low y, the second at high
  EXPECT_GT(y_second / double(p.size() - half), 0.6 * 0.048);
  ASSERT_GT(pairs, 200u);
  EXPECT_LT(double(crossing) / double(pairs), 0.2) << crossing << " of " << pairs;
}

TEST(DemCore, NeighborListRebuildsOnlyAfterHalfASkin) {
  Particles p = random_cloud(100, 4);
  NeighborList list(cube(0, 0.03), 1e-3, 0);
  EXPECT_TRUE(list.update(p));
  p.x[5] += 0.49e-3;
  EXPECT_FALSE(list.update(p));
  p.x[5] += 0.02e-3;
  EXPECT_TRUE(list.update(p));
}

TEST(DemCore, HistoryFollowsThePairThroughResortAndRemoval) {
  Particles p = random_cloud(400, 5);
  NeighborList list(cube(0, 0.03), 0.4e-3, 3, /*sort_every=*/1);
  list.update(p, true);
  // Mark every pair's history with a value derived from its ids, oriented lower id -> higher id.
  auto tag = [](std::uint32_t a, std::uint32_t b) { return 1000.0 * a + b; };
  for (std::size_t i = 0; i < p.size(); ++i)
    for (auto k = list.start[i]; k < list.start[i + 1]; ++k) {
      const auto a = p.id[i], b = p.id[list.j[k]];
      const double v = a < b ? tag(a, b) : -tag(b, a);
      for (int s = 0; s < 3; ++s) list.history[k * 3 + s] = v;
    }
  std::vector<std::uint8_t> flags(p.size(), 0);
  for (std::size_t i = 0; i < p.size(); i += 7) flags[i] = 1;
  list.remove(p, flags);
  list.update(p, true);  // re-sorts (sort_every = 1) and rebuilds
  std::size_t checked = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (auto k = list.start[i]; k < list.start[i + 1]; ++k) {
      const auto a = p.id[i], b = p.id[list.j[k]];
      const double v = a < b ? tag(a, b) : -tag(b, a);
      EXPECT_EQ(list.history[k * 3], v);
      ++checked;
    }
  EXPECT_GT(checked, 50u);
}

TEST(DemCore, AttachedArraysFollowPermuteAndRemove) {
  Particles p = random_cloud(10, 6);
  LineVector<double> t(20);
  for (int i = 0; i < 20; ++i) t[i] = i;  // two values per particle: 2i, 2i+1
  p.attach(&t, 2);
  std::vector<std::uint32_t> order{9, 8, 7, 6, 5, 4, 3, 2, 1, 0};
  p.permute(order);
  EXPECT_EQ(p.id[0], 9u);
  EXPECT_EQ(t[0], 18.0);
  EXPECT_EQ(t[1], 19.0);
  std::vector<std::uint8_t> flags(10, 0);
  flags[0] = 1;
  p.remove(flags);
  EXPECT_EQ(p.size(), 9u);
  EXPECT_EQ(p.id[0], 8u);
  EXPECT_EQ(t.size(), 18u);
  EXPECT_EQ(t[0], 16.0);
}

TEST(DemCore, CoefficientsAsLiggghts) {
  // Equal materials: Y* = E / (2 (1 - v^2)), G* = E / (4 (2 - v)(1 + v)).
  const auto m = MaterialPair::between(1e8, 0.4, 1e8, 0.4, 0.6, 0.3, 0.0, 1.0, false);
  EXPECT_NEAR(m.youngs, 1e8 / (2 * (1 - 0.16)), 1e-6);
  EXPECT_NEAR(m.shear, 1e8 / (4 * 1.6 * 1.4), 1e-6);
  const double le = std::log(0.6);
  EXPECT_NEAR(m.beta, le / std::sqrt(le * le + M_PI * M_PI), 1e-15);
  // Rayleigh time: pi r sqrt(rho / G) / (0.1631 v + 0.8766)
  const double G = 1e8 / (2 * 1.4);
  EXPECT_NEAR(rayleigh_time(1.75e-3, 900, 1e8, 0.4), M_PI * 1.75e-3 * std::sqrt(900 / G) / (0.1631 * 0.4 + 0.8766), 1e-18);
}

TEST(DemCore, UnknownContactModelNamesTheChoices) {
  try {
    make_force_kernel("hertzian", "history", "none");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "Unknown normal contact model 'hertzian'. Valid: hertz, hooke");
  }
  EXPECT_THROW(make_force_kernel("hertz", "histroy", "none"), std::invalid_argument);
  EXPECT_EQ(make_force_kernel("hooke", "none", "epsd")->name(), "hooke/none/epsd");
}

TEST(DemCore, VectorisedPairLoopMatchesTheScalarOne) {
  // A cloud of overlapping spheres with random velocities, spins and temperatures; two steps (the
  // second after a move that ends some contacts and makes others), two threads' ranges (the first
  // leaves its far pairs in ghost arrays). Large enough steps that some contacts slide. Dense enough
  // that each range holds more contacts than one of the SIMD loop's chunks (1024).
  if (std::string(vectorised_pair_loop()).empty()) GTEST_SKIP() << "this build has no SIMD pair loop";
  Particles p = random_cloud(2500, 11);
  const std::size_t n = p.size();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> v(-1.0, 1.0), w(-300.0, 300.0), T(300.0, 450.0);
  for (std::size_t i = 0; i < n; ++i) {
    const double scale = std::pow(10.0, -2.0 * (i % 3) / 2.0);  // 1, 0.1, 0.01 m/s
    p.pvx[i] = scale * v(rng), p.pvy[i] = scale * v(rng), p.pvz[i] = scale * v(rng);
    p.pwx[i] = w(rng), p.pwy[i] = w(rng), p.pwz[i] = w(rng);
    p.temperature[i] = T(rng);
  }
  NeighborList list(cube(0, 0.03), 0.3e-3, 3);
  list.update(p, true);
  ContactHeat heat;
  heat.conduction = heat.friction = true;
  heat.pp_conductivity = 0.2, heat.pp_overlap_scale = 0.4;
  const auto simd = make_force_kernel("hertz", "history", "none", true, true);
  const auto scalar = make_force_kernel("hertz", "history", "none", true, false);
  const std::size_t split = n / 2;
  const auto touching = [&](std::size_t lo, std::size_t hi) {
    std::size_t c = 0;
    for (std::size_t i = lo; i < hi; ++i)
      for (auto k = list.start[i]; k < list.start[i + 1]; ++k) {
        const std::size_t j = list.j[k];
        c += std::hypot(p.x[i] - p.x[j], p.y[i] - p.y[j], p.z[i] - p.z[j]) < p.radius[i] + p.radius[j];
      }
    return c;
  };
  for (int step = 0; step < 2; ++step) {
    EXPECT_GT(touching(0, split), 1024u);
    EXPECT_GT(touching(split, n), 1024u);
    for (const bool limit : {false, true}) {
      const MaterialPair m = MaterialPair::between(1e8, 0.4, 1e8, 0.4, 0.6, 0.3, 0, 1, limit);
      const std::vector<double> history = list.history;
      const std::vector<std::uint8_t> live = list.live;
      struct Result {
        std::vector<double> f, ghost, history;
        double dissipated;
      };
      const auto run = [&](const ForceKernel& k) {
        list.history = history, list.live = live;
        p.clear_forces();
        std::fill(p.heat.begin(), p.heat.end(), 0.0);
        std::vector<double> ghost(7 * n, 0.0);
        const double d = k.pairs(p, list, m, heat, 2e-4, 0, split, ghost.data()).dissipated +
                         k.pairs(p, list, m, heat, 2e-4, split, n, nullptr).dissipated;
        Result r{{}, ghost, list.history, d};
        for (const auto* a : {&p.fx, &p.fy, &p.fz, &p.tx, &p.ty, &p.tz, &p.heat}) r.f.insert(r.f.end(), a->begin(), a->end());
        return r;
      };
      const Result a = run(*scalar), b = run(*simd);
      const auto expect_close = [](const std::vector<double>& x, const std::vector<double>& y, const char* what) {
        ASSERT_EQ(x.size(), y.size());
        double big = 0, worst = 0;
        for (std::size_t i = 0; i < x.size(); ++i) big = std::max(big, std::abs(x[i]));
        ASSERT_GT(big, 0) << what;
        for (std::size_t i = 0; i < x.size(); ++i) worst = std::max(worst, std::abs(x[i] - y[i]));
        EXPECT_LE(worst, 1e-12 * big) << what;
      };
      expect_close(a.f, b.f, "forces, torques, heat");
      expect_close(a.ghost, b.ghost, "ghost parts");
      expect_close(a.history, b.history, "history");
      EXPECT_NEAR(a.dissipated, b.dissipated, 1e-12 * std::abs(a.dissipated));
      // The same pairs ended: a history is zero in one exactly when in the other.
      for (std::size_t k = 0; k < a.history.size(); ++k) ASSERT_EQ(a.history[k] == 0, b.history[k] == 0) << k;
    }
    // Keep the springs (the SIMD loop's, the last to run), then move: some contacts end, others begin.
    for (std::size_t i = 0; i < n; ++i) p.x[i] += 1e-4 * v(rng), p.y[i] += 1e-4 * v(rng), p.z[i] += 1e-4 * v(rng);
  }
}

TEST(DemCore, FillIsSeededWithoutOverlapAndRefusesWhatDoesNotFit) {
  const auto spec = [](int count, int seed) {
    return nlohmann::json{{"fill", {{"count", count}}}, {"diameter", 3.5e-3}, {"velocity", {0, 0, 0}}, {"seed", seed}};
  };
  FillRegion region;
  region.box = cube(0, 0.04);
  const Particles a = make_particles(spec(300, 1), 900, region), b = make_particles(spec(300, 1), 900, region),
                  c = make_particles(spec(300, 2), 900, region);
  ASSERT_EQ(a.size(), 300u);
  EXPECT_EQ(a.x, b.x);
  EXPECT_NE(a.x, c.x);
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = i + 1; j < a.size(); ++j)
      ASSERT_GE(std::hypot(a.x[i] - a.x[j], a.y[i] - a.y[j], a.z[i] - a.z[j]), 3.5e-3);
  try {
    make_particles(spec(5000, 1), 900, region);
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_EQ(e.key, "particles.fill");
  }
}

TEST(DemCore, FillByMassAndDistributions) {
  FillRegion region;
  region.box = cube(0, 0.05);
  nlohmann::json spec{{"fill", {{"mass", 0.012}}}, {"diameter", 3.5e-3}, {"velocity", {0, 0, 0}}, {"seed", 1}};
  const Particles p = make_particles(spec, 900, region);
  double m = 0;
  for (double v : p.mass) m += v;
  EXPECT_NEAR(m, 0.012, 0.5 * p.mass[0]);  // the nearest whole particle
  spec["diameter"] = {{"mean", 3.5e-3}, {"std", 0.3e-3}, {"min", 3e-3}, {"max", 4e-3}};
  const Particles q = make_particles(spec, 900, region);
  for (double r : q.radius) {
    EXPECT_GE(2 * r, 3e-3);
    EXPECT_LE(2 * r, 4e-3);
  }
  spec["diameter"] = {{"table", {{3e-3, 0.5}, {4e-3, 0.5}}}};
  const Particles t = make_particles(spec, 900, region);
  double m3 = 0, m4 = 0;
  for (std::size_t i = 0; i < t.size(); ++i) (t.radius[i] < 1.75e-3 ? m3 : m4) += t.mass[i];
  EXPECT_NEAR(m3 / (m3 + m4), 0.5, 0.1);  // mass fractions as given
}

TEST(DemCore, ServoStopsAtItsEndStopAndBacksOffFromIt) {
  // Nothing under it: the servo runs at full speed (0.1 m/s down) until its 12 mm stroke is used,
  // then rests there; a load above the target backs it off again.
  auto m = RigidMotion::servo(-Vec3::UnitZ(), 1000.0, 0.1, 0.012);
  const double dt = 1e-3;
  for (int k = 0; k < 119; ++k) m.advance(dt, Vec3::Zero());
  EXPECT_NEAR(m.shift().z(), -0.0119, 1e-12);
  EXPECT_FALSE(m.at_end_stop());
  for (int k = 0; k < 100; ++k) m.advance(dt, Vec3::Zero());
  EXPECT_NEAR(m.shift().z(), -0.012, 1e-15);
  EXPECT_TRUE(m.at_end_stop());
  EXPECT_EQ(m.servo_speed(), 0.0);
  EXPECT_EQ(m.velocity_at(Vec3::Zero()), Vec3::Zero());
  m.advance(dt, Vec3(0, 0, 2000.0));  // the bed pushes up with twice the target
  EXPECT_LT(m.servo_speed(), 0.0);
  EXPECT_GT(m.shift().z(), -0.012);
  EXPECT_FALSE(m.at_end_stop());
  // Without a stroke it would have gone on.
  auto free = RigidMotion::servo(-Vec3::UnitZ(), 1000.0, 0.1);
  for (int k = 0; k < 219; ++k) free.advance(dt, Vec3::Zero());
  EXPECT_NEAR(free.shift().z(), -0.0219, 1e-12);
}

TEST(DemCore, SpinBarrierLetsNoThreadAheadOfTheOthers) {
  // Each round every thread writes its slot, waits, checks that all slots hold this round, waits
  // again. A thread let through early would see a slot of the last round (or, after the second
  // barrier, its own next write would be seen by a thread still checking). Three threads on this
  // two-core machine also take the yielding path.
  for (const int threads : {2, 3}) {
    const int rounds = threads == 2 ? 20000 : 300;
    SpinBarrier barrier(threads);
    std::vector<std::atomic<int>> slot(threads);
    for (auto& s : slot) s.store(-1);
    std::atomic<int> wrong{0};
    std::vector<std::thread> team;
    for (int t = 0; t < threads; ++t)
      team.emplace_back([&, t] {
        bool sense = false;
        for (int round = 0; round < rounds; ++round) {
          slot[t].store(round, std::memory_order_relaxed);
          barrier.wait(sense);
          for (int u = 0; u < threads; ++u)
            if (slot[u].load(std::memory_order_relaxed) != round) ++wrong;
          barrier.wait(sense);
        }
      });
    for (auto& th : team) th.join();
    EXPECT_EQ(wrong.load(), 0) << threads << " threads";
  }
}

namespace {
// `count` granules of 1.5 mm radius on a 3.5 mm lattice of nx x ny columns from 4 mm up, in a
// closed box of side `side`: E 1e8 Pa, a step of 20 % of the Rayleigh time.
std::unique_ptr<DemSystem> lattice_in_box(int count, int nx, int ny, double side) {
  Particles p;
  p.density = 900;
  const double r = 1.5e-3;
  for (int k = 0; k < count; ++k)
    p.add(0.004 + 0.0035 * (k % nx), 0.004 + 0.0035 * ((k / nx) % ny), 0.004 + 0.0035 * (k / (nx * ny)), r);
  Walls walls;
  const char* names[6] = {"xmin", "xmax", "ymin", "ymax", "zmin", "zmax"};
  for (int f = 0; f < 6; ++f) walls.add_plane(names[f], f / 2, (f % 2) * side, f % 2 ? -1 : 1, 293.15);
  DemSettings s;
  s.particle_particle = s.particle_wall = MaterialPair::between(1e8, 0.4, 1e8, 0.4, 0.6, 0.3, 0, 1, false);
  s.dt = 0.2 * rayleigh_time(r, 900, 1e8, 0.4);
  s.skin = 0.5 * r;
  s.domain.expand(Vec3::Constant(-0.01));
  s.domain.expand(Vec3::Constant(side + 0.01));
  return std::make_unique<DemSystem>(std::move(p), std::move(walls), s);
}
}  // namespace

TEST(DemCore, PhaseTimesOutliveAChangeOfTheTeam) {
  // 300 granules run on 2 threads; with 100 removed (below kParallelMin) the system goes on with
  // one (deterministic: not a timed choice). Each thread's times keep what it spent before: the
  // run's breakdown covers the whole run.
  omp_set_num_threads(2);
  const auto system = lattice_in_box(300, 10, 10, 0.042);
  DemSystem& dem = *system;
  dem.set_deterministic(true);
  dem.run(300);
  const auto two = dem.phase_times();
  ASSERT_EQ(two.size(), 2u);
  ASSERT_GT(two[1].forces, 0.0);
  std::vector<std::uint8_t> flags(300, 0);
  for (int k = 0; k < 100; ++k) flags[std::size_t(k)] = 1;
  EXPECT_EQ(dem.remove(flags), 100u);
  dem.run(300);
  const auto after = dem.phase_times();
  ASSERT_EQ(after.size(), 2u);
  EXPECT_EQ(after[1].forces, two[1].forces);  // thread 1 did nothing since
  EXPECT_GT(after[0].forces, two[0].forces);
  EXPECT_GE(after[0].kick, two[0].kick);
  omp_set_num_threads(omp_get_num_procs());
}

namespace {
// Steps a TeamChoice through `calls` calls whose cost per particle step is cost(call, team); returns
// the seconds spent on each team ([0] one thread, [1] two) from call `from` on.
template <class Cost>
std::array<double, 2> time_on_teams(TeamChoice& choice, int calls, Cost cost, int from = 0) {
  std::array<double, 2> spent{0, 0};
  const double particle_steps = 50 * 200;  // a chunk of 50 steps of 200 granules
  for (int c = 0; c < calls; ++c) {
    const int team = choice.choose(2);
    const double seconds = cost(c, team) * particle_steps;
    choice.record(team, seconds, particle_steps);
    if (c >= from) spent[team > 1 ? 1 : 0] += seconds;
  }
  return spent;
}
}  // namespace

TEST(TeamChoice, StepsOnTheCheaperTeamAndTimesTheOtherAtMostTwoPercent) {
  {  // two threads faster (a bed among mesh walls): they step, one thread is timed now and then
    TeamChoice choice;
    const auto spent = time_on_teams(choice, 20000, [](int, int team) { return team > 1 ? 80e-9 : 100e-9; });
    EXPECT_LT(spent[0] / (spent[0] + spent[1]), 0.025);
    EXPECT_GT(spent[0], 0.0);  // it was timed again
  }
  {  // a team whose other core runs another process: 100x slower; one thread steps
    TeamChoice choice;
    const auto spent = time_on_teams(choice, 20000, [](int, int team) { return team > 1 ? 10e-6 : 100e-9; });
    EXPECT_LT(spent[1] / (spent[0] + spent[1]), 0.03);
  }
  {  // one thread faster (a small bed in a box)
    TeamChoice choice;
    const auto spent = time_on_teams(choice, 20000, [](int, int team) { return team > 1 ? 130e-9 : 100e-9; });
    EXPECT_LT(spent[1] / (spent[0] + spent[1]), 0.025);
  }
}

TEST(TeamChoice, FollowsABedWhoseCostsChange) {
  // Two threads win for the first 10 000 calls, then lose 3:1 (another process took the other
  // core); later one thread slows down 4x (the bed grew denser). Each time the choice follows:
  // over the last half of each phase at least 95 % of the time is on the cheaper team.
  TeamChoice choice;
  const auto phase = [](int c) { return c < 10000 ? 0 : c < 20000 ? 1 : 2; };
  const auto cost = [&](int c, int team) {
    switch (phase(c)) {
      case 0: return team > 1 ? 60e-9 : 100e-9;
      case 1: return team > 1 ? 300e-9 : 100e-9;
      default: return team > 1 ? 300e-9 : 400e-9;
    }
  };
  std::array<double, 2> late[3] = {};
  const double particle_steps = 1e4;
  for (int c = 0; c < 30000; ++c) {
    const int team = choice.choose(2);
    const double seconds = cost(c, team) * particle_steps;
    choice.record(team, seconds, particle_steps);
    if (c % 10000 >= 5000) late[phase(c)][team > 1 ? 1 : 0] += seconds;
  }
  EXPECT_GT(late[0][1] / (late[0][0] + late[0][1]), 0.95);
  EXPECT_GT(late[1][0] / (late[1][0] + late[1][1]), 0.95);
  EXPECT_GT(late[2][1] / (late[2][0] + late[2][1]), 0.95);
}

TEST(DemCore, ABedOfMiddlingSizeStepsOnEitherTeamWithItsBooksClosed) {
  // 150 granules settling in a box on 2 threads, in chunks of 20 steps: the team size is timed
  // (both are used), every step is counted once, and the mechanical book closes as on one thread.
  omp_set_num_threads(2);
  const auto settle = [](bool deterministic) {
    auto dem = lattice_in_box(150, 6, 5, 0.025);
    dem->set_deterministic(deterministic);
    for (int c = 0; c < 400; ++c) dem->run(20);
    return dem;
  };
  const auto timed = settle(false), fixed = settle(true);
  const auto by_team = timed->steps_by_team();
  EXPECT_EQ(by_team[0] + by_team[1], timed->steps());
  EXPECT_GT(by_team[0], 0u);
  EXPECT_GT(by_team[1], 0u);  // timed at least once
  EXPECT_EQ(fixed->steps_by_team()[1], 0u);
  EXPECT_EQ(timed->particles().size(), 150u);
  // The bed settles alike: its mean height within 10 % of its drop (from 11 mm: layers 0-4 at 4 +
  // 3.5 k mm) of the one-thread bed's
  const auto mean_z = [](const DemSystem& d) {
    double z = 0;
    for (std::size_t i = 0; i < d.particles().size(); ++i) z += d.particles().z[i];
    return z / double(d.particles().size());
  };
  const double drop = 0.011 - mean_z(*fixed);
  ASSERT_GT(drop, 1e-3);
  EXPECT_NEAR(mean_z(*timed), mean_z(*fixed), 0.1 * drop);
  EXPECT_GE(timed->mechanical_residual(), -0.01 * std::abs(timed->gravity_work()));
  omp_set_num_threads(omp_get_num_procs());
}
