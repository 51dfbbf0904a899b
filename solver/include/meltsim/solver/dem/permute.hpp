#pragma once
// Reordering per-particle arrays in place: the particle now at order[k] moves to k (`stride`
// values each), cycle by cycle, so that no array needs a copy of its size (the largest, the walls'
// contact history, is 144 B a particle). `held` and `placed` are the caller's buffers, kept between
// calls so that a re-sort allocates nothing.
#include <algorithm>
#include <cstdint>
#include <vector>

namespace meltsim::solver::dem {

template <class T, class Allocator>
void permute_in_place(std::vector<T, Allocator>& values, std::size_t stride, const std::vector<std::uint32_t>& order,
                      std::vector<T>& held, std::vector<std::uint8_t>& placed) {
  const std::size_t n = order.size();
  T* v = values.data();
  if (held.size() < stride) held.resize(stride);
  placed.assign(n, 0);
  for (std::size_t start = 0; start < n; ++start) {
    if (placed[start]) continue;
    std::copy(v + start * stride, v + (start + 1) * stride, held.begin());
    for (std::size_t k = start;;) {
      placed[k] = 1;
      const std::size_t from = order[k];
      if (from == start) {
        std::copy(held.begin(), held.begin() + std::ptrdiff_t(stride), v + k * stride);
        break;
      }
      std::copy(v + from * stride, v + (from + 1) * stride, v + k * stride);
      k = from;
    }
  }
}

}  // namespace meltsim::solver::dem
