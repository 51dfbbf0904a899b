#pragma once
// A barrier for the DEM step loop's team: a counter and a sense flag on cache lines of their own.
// Why not `#pragma omp barrier`: a step of a small bed lasts tens of microseconds and has two
// barriers, and on a machine whose cores hand a cache line over in about 200 ns (this one, see
// bench/README.md) libgomp's barrier, which touches several lines of its team, cost 2-3 us each
// in the step loop. This one moves two lines: the count in, the sense out. It spins with a pause
// and yields after a while, so that a team larger than the machine's cores still gets on.
#include <atomic>
#include <thread>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace meltsim::solver::dem {

class SpinBarrier {
 public:
  explicit SpinBarrier(int threads = 1) : threads_(threads), count_(threads) {}

  // Each thread keeps its own `sense`, false at the start, across the calls.
  void wait(bool& sense) {
    sense = !sense;
    if (count_.fetch_sub(1, std::memory_order_acq_rel) == 1) {  // the last to arrive
      count_.store(threads_, std::memory_order_relaxed);
      flag_.store(sense, std::memory_order_release);
      return;
    }
    for (int spins = 0; flag_.load(std::memory_order_acquire) != sense; ++spins) {
      if (spins < kSpins) {
#if defined(__x86_64__) || defined(__i386__)
        _mm_pause();
#endif
      } else {
        std::this_thread::yield();
      }
    }
  }

 private:
  static constexpr int kSpins = 20000;  // a few hundred microseconds
  int threads_;
  alignas(64) std::atomic<int> count_;
  alignas(64) std::atomic<bool> flag_{false};
};

}  // namespace meltsim::solver::dem
