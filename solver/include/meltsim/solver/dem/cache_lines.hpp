#pragma once
// An allocator of whole, aligned cache lines (64 B). For arrays that two threads write side by
// side: the particles' arrays, whose threads' ranges are cut at a multiple of a line's 8 doubles
// (DemSystem::balance), so that no line holds particles of both; a thread's small per-wall sums.
// Aligned arrays also spare the vectorised loops the loads that straddle two lines.
#include <cstddef>
#include <new>
#include <vector>

namespace meltsim::solver::dem {

inline constexpr std::size_t kCacheLine = 64;

template <class T>
struct CacheLines {
  using value_type = T;
  CacheLines() = default;
  template <class U>
  CacheLines(const CacheLines<U>&) {}
  static std::size_t bytes(std::size_t n) { return (n * sizeof(T) + kCacheLine - 1) / kCacheLine * kCacheLine; }
  T* allocate(std::size_t n) { return static_cast<T*>(::operator new(bytes(n), std::align_val_t(kCacheLine))); }
  void deallocate(T* p, std::size_t) { ::operator delete(p, std::align_val_t(kCacheLine)); }
  template <class U>
  bool operator==(const CacheLines<U>&) const { return true; }
};

template <class T>
using LineVector = std::vector<T, CacheLines<T>>;

}  // namespace meltsim::solver::dem
