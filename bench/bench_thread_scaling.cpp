// 1 against 2 threads on one run, the team switched back and forth as it goes: a run resumed from a
// run folder's newest checkpoint, whose thread count alternates 1, 2, 2, 1, 1, 2, ... at every
// progress report (10 ms of process time; 5 700 steps of the shipped apparatus' pressed bed). Each
// segment is timed per particle-step; the speed-up is the median over adjacent segment pairs of
// their ratio. The host this runs on gives two threads anything from 1.2x to 2x within minutes
// (bench_dem scaling); runs minutes apart (bench/apparatus_threads) measure that as much as the
// code, adjacent segments a second apart see the same host. Between the two segments of a pair
// the host's own two-thread throughput is measured too (host_scaling), and where the time went
// (each thread's DEM phases, and what ran outside the DEM).
//   bench_thread_scaling RUN_DIR [MAX_SECONDS]
// RUN_DIR: a folder of `meltsim run` with a checkpoint (bench/apparatus_threads makes the pressed
// bed in DIR/pressed). Nothing is written: the observer drops the rows, snapshots and checkpoints.
// The run goes to the scene's end_time, or stops after MAX_SECONDS of wall time (default 300).
#include <meltsim/postprocess/checkpoint_file.hpp>
#include <meltsim/solver/scene.hpp>
#include <meltsim/solver/simulation.hpp>

#include "process.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

using namespace meltsim;
using meltsim::bench::median;

namespace {

using Phases = solver::dem::DemSystem::PhaseTimes;

struct Segment {
  int threads = 1;
  double seconds = 0, particle_steps = 0;
  std::vector<Phases> phases;  // each thread's DEM phases in the segment (s)
  double per_step() const { return seconds / particle_steps; }
};

std::vector<Phases> minus(std::vector<Phases> a, const std::vector<Phases>& b) {
  for (std::size_t t = 0; t < a.size() && t < b.size(); ++t) {
    a[t].kick -= b[t].kick, a[t].serial -= b[t].serial, a[t].forces -= b[t].forces;
    a[t].wait -= b[t].wait, a[t].finish -= b[t].finish, a[t].walls -= b[t].walls;
  }
  return a;
}

// What the host gives two threads at this moment: independent multiply-add chains on each thread
// (floating-point throughput, nothing shared), 2 x (one thread's time) / (two threads' time) for
// the same work per thread. 128 chains a thread, 16 vectors: enough to fill a core's
// floating-point pipes, so that two vCPUs on one physical core's hyperthreads would show here
// (about 1x; 32 chains, until session 28, left most of the pipes idle and gave 2x there too), as
// would a core whose clock drops when its neighbour runs.
double fp_chains(long n) {
  constexpr int kChains = 128;
  double a[kChains];
  for (int i = 0; i < kChains; ++i) a[i] = 1.0 + 1e-9 * i;
  for (long k = 0; k < n; ++k)
#pragma omp simd
    for (int i = 0; i < kChains; ++i) a[i] = a[i] * 0.9999999 + 1e-7;
  double sum = 0;
  for (double v : a) sum += v;
  return sum;
}

double host_scaling(long n) {
  const auto timed = [n](int threads) {
    const auto from = std::chrono::steady_clock::now();
    double sink = 0;
#pragma omp parallel num_threads(threads) reduction(+ : sink)
    sink += fp_chains(n);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - from).count();
    return sink > 0 ? s : s + 1e-12;  // the sum is used, so the chains are not left out
  };
  const double one = timed(1), two = timed(2);
  return 2 * one / two;
}

// Switches the team at every progress report and times what ran in between; at each switch, the
// host's two-thread throughput (host_scaling, about 2 x 10 ms; not in the segments' times).
class Alternating : public solver::RunObserver {
 public:
  Alternating(const solver::Simulation& sim, double max_seconds) : sim_(sim), max_seconds_(max_seconds) {
    omp_set_num_threads(threads_);
  }
  void progress(const std::string&, double, double, double) override {
    const auto now = std::chrono::steady_clock::now();
    const double steps = double(sim_.dem().particle_steps());
    auto phases = sim_.dem().phase_times();
    if (started_)
      segments_.push_back({threads_, std::chrono::duration<double>(now - from_).count(), steps - steps_, minus(phases, phases_)});
    phases_ = std::move(phases), steps_ = steps, started_ = true;
    if (probe_n_ == 0) {  // about 10 ms on one thread
      probe_n_ = 100000;
      const auto from = std::chrono::steady_clock::now();
      volatile double used = fp_chains(probe_n_);  // else the call is left out and the probe sized 1e4x
      (void)used;
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - from).count();
      probe_n_ = std::max(1000L, long(double(probe_n_) * 0.01 / std::max(s, 1e-6)));
    }
    const auto probe_from = std::chrono::steady_clock::now();
    host_.push_back(host_scaling(probe_n_));
    probe_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - probe_from).count();
    from_ = std::chrono::steady_clock::now();
    // 1, 2, 2, 1, 1, 2, ...: each thread count as often first as second, so a host that drifts
    // within a pair favours neither.
    ++count_;
    if (count_ % 2 == 1) threads_ = 3 - threads_;
    omp_set_num_threads(threads_);
    total_ = std::chrono::duration<double>(now - start_).count();
  }
  bool stop_requested() override { return total_ > max_seconds_; }
  const std::vector<Segment>& segments() const { return segments_; }
  // host()[k]: the host's two-thread throughput measured after segment k - 1, before segment k.
  const std::vector<double>& host() const { return host_; }
  double probe_seconds() const { return probe_seconds_; }  // the probes' wall time, outside the segments

 private:
  const solver::Simulation& sim_;
  double max_seconds_;
  int threads_ = 1, count_ = 0;
  bool started_ = false;
  double steps_ = 0, total_ = 0;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now(), from_;
  std::vector<Segment> segments_;
  std::vector<Phases> phases_;
  std::vector<double> host_;
  long probe_n_ = 0;
  double probe_seconds_ = 0;
};

// Where a team's time went, ns a particle-step summed over its paired segments: each thread's DEM
// phases, and the rest of the segment outside the DEM's region (fluid, heat, shells, checks).
void print_phases(const char* name, const std::vector<const Segment*>& segs) {
  double wall = 0, steps = 0;
  std::vector<Phases> sum;
  for (const Segment* g : segs) {
    wall += g->seconds, steps += g->particle_steps;
    if (sum.size() < g->phases.size()) sum.resize(g->phases.size());
    for (std::size_t t = 0; t < g->phases.size(); ++t) sum[t] += g->phases[t];
  }
  const double ns = 1e9 / steps;
  for (std::size_t t = 0; t < sum.size(); ++t) {
    const Phases& f = sum[t];
    const double dem = f.kick + f.serial + f.forces + f.wait + f.finish;
    if (dem <= 0) continue;
    std::printf("  %s, thread %zu: pairs %.1f, walls %.1f, kick %.1f, rebuild and first barrier %.1f, waiting %.1f, "
                "ghost sums and kick %.1f; outside the DEM %.1f (of %.1f ns)\n",
                name, t, (f.forces - f.walls) * ns, f.walls * ns, f.kick * ns, f.serial * ns, f.wait * ns, f.finish * ns,
                t == 0 ? (wall - dem) * ns : 0.0, wall * ns);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_thread_scaling RUN_DIR [MAX_SECONDS]\n");
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  const double max_seconds = argc > 2 ? std::atof(argv[2]) : 300.0;
  try {
    const auto scene = solver::load_scene((dir / "scene.resolved.json").string(), {});
    solver::Simulation sim(scene, 2);
    const auto files = postprocess::list_checkpoints(dir);
    if (files.empty()) {
      std::fprintf(stderr, "bench_thread_scaling: no checkpoint in %s/checkpoints\n", dir.c_str());
      return 2;
    }
    auto state = postprocess::read_checkpoint(files.front());
    sim.checkpoint(state);
    std::printf("%s: resumed at t = %.4g s, %zu particles; 1 and 2 threads alternating every progress report\n",
                files.front().c_str(), state.number("meta/time_s"), sim.dem().particles().size());
    Alternating observer(sim, max_seconds);
    const auto summary = sim.run(observer);
    if (summary.status == "failed") std::printf("the run stopped: %s\n", summary.reason.c_str());
    // The first two segments warm the caches and the second thread; after them, neighbours of
    // unlike thread counts pair up ((1, 2) and (2, 1) in turn), each segment in one pair.
    const auto& s = observer.segments();
    std::vector<double> ratios, one, two;
    std::vector<const Segment*> ones, twos;
    std::vector<double> host, efficiency, full;  // per pair: the host's, the ratio over it; pairs with a full host
    for (std::size_t k = 2; k + 1 < s.size();) {
      if (s[k].threads == s[k + 1].threads || s[k].particle_steps <= 0 || s[k + 1].particle_steps <= 0) {
        ++k;
        continue;
      }
      const Segment& a = s[k].threads == 1 ? s[k] : s[k + 1];
      const Segment& b = s[k].threads == 1 ? s[k + 1] : s[k];
      ratios.push_back(a.per_step() / b.per_step());
      one.push_back(a.per_step() * 1e9), two.push_back(b.per_step() * 1e9);
      ones.push_back(&a), twos.push_back(&b);
      // the probe between the pair's two segments (segment k + 1 ran right after it)
      const double h = observer.host()[k + 1];
      host.push_back(h), efficiency.push_back(ratios.back() / h);
      if (h >= 1.9) full.push_back(ratios.back());
      k += 2;
    }
    if (ratios.empty()) {
      std::fprintf(stderr, "bench_thread_scaling: too few segments (%zu) to pair\n", s.size());
      return 1;
    }
    std::vector<double> sorted = ratios;
    std::sort(sorted.begin(), sorted.end());
    const auto at = [&](double q) { return sorted[std::size_t(q * double(sorted.size() - 1) + 0.5)]; };
    std::printf("%zu pairs of segments (%.3g s of process time each): 1 thread %.1f ns, 2 threads %.1f ns a "
                "particle-step (medians)\n",
                ratios.size(), 0.01, median(one), median(two));
    std::printf("speed-up 1 -> 2 threads: median %.2f (quartiles %.2f, %.2f; range %.2f - %.2f) (target >= 1.7)\n",
                median(ratios), at(0.25), at(0.75), sorted.front(), sorted.back());
    std::printf("the host's two-thread throughput between the pair's segments (independent multiply-add chains): "
                "median %.2f; the speed-up over it: median %.2f; in the %zu pairs where the host gave at least 1.9: "
                "median speed-up %s\n",
                median(host), median(efficiency), full.size(), full.empty() ? "-" : bench::num(median(full)).substr(0, 4).c_str());
    std::printf("(the host probes took %.1f s of the run)\n", observer.probe_seconds());
    std::printf("where the time went, ns a particle-step over the paired segments:\n");
    print_phases("1 thread", ones);
    print_phases("2 threads", twos);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_thread_scaling: %s\n", e.what());
    return 2;
  }
  return 0;
}
