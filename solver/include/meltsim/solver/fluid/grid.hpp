#pragma once
// The fluid grid: cubic cells of edge h over a box, cell-centred fields stored flat with x fastest
// (index = (k ny + j) nx + i). Face fields of a staggered (MAC) layout use the same numbering
// with one more face in their own direction (face_index).
#include <meltsim/geometry/types.hpp>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdlib>

namespace meltsim::solver::fluid {

struct Grid {
  geometry::Vec3 origin = geometry::Vec3::Zero();  // low corner, m
  double h = 0;                                    // cell edge, m
  int nx = 0, ny = 0, nz = 0;

  // The smallest grid of cells of edge h covering `box`, centred on it.
  static Grid covering(const geometry::Aabb& box, double h);

  std::size_t cells() const { return std::size_t(nx) * ny * nz; }
  double cell_volume() const { return h * h * h; }
  std::size_t index(int i, int j, int k) const { return (std::size_t(k) * ny + j) * nx + i; }
  // (i, j, k) of flat cell index c (the inverse of index).
  std::array<int, 3> ijk(std::size_t c) const {
    return {int(c % std::size_t(nx)), int((c / std::size_t(nx)) % std::size_t(ny)), int(c / (std::size_t(nx) * ny))};
  }
  geometry::Vec3 center(int i, int j, int k) const {
    return origin + h * geometry::Vec3(i + 0.5, j + 0.5, k + 0.5);
  }
  // The cell for which open(cell) holds whose centre is nearest to (i, j, k)'s: (i, j, k) itself
  // if open (ties: the first with z slowest, x fastest); (i, j, k)'s own index if no cell of the
  // grid is open. A granule pressed into a wall part, or between the stamp and the ring, has its
  // centre in a closed cell; its heat and melt go to the nearest fluid.
  template <class Open>
  std::size_t nearest(int i, int j, int k, Open&& open) const {
    const std::size_t c = index(i, j, k);
    if (open(c)) return c;
    const int reach = std::max({i, nx - 1 - i, j, ny - 1 - j, k, nz - 1 - k});
    std::size_t best = c;
    long best_d2 = -1;
    // the cube shells of half-width r: a cell in shell r is at least r from (i, j, k)
    for (int r = 1; r <= reach && (best_d2 < 0 || long(r) * r < best_d2); ++r)
      for (int dz = -r; dz <= r; ++dz)
        for (int dy = -r; dy <= r; ++dy)
          for (int dx = -r; dx <= r; ++dx) {
            if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) < r) continue;  // an inner shell's
            const int a = i + dx, b = j + dy, e = k + dz;
            if (a < 0 || b < 0 || e < 0 || a >= nx || b >= ny || e >= nz) continue;
            const long d2 = long(dx) * dx + long(dy) * dy + long(dz) * dz;
            if (best_d2 >= 0 && d2 >= best_d2) continue;
            const std::size_t n = index(a, b, e);
            if (open(n)) best = n, best_d2 = d2;
          }
    return best;
  }
  // The cell holding p (false outside the grid).
  bool locate(const geometry::Vec3& p, int& i, int& j, int& k) const;
  // Faces normal to direction d (0 x, 1 y, 2 z): (n_d + 1) along d, n along the others.
  std::array<int, 3> face_counts(int d) const {
    std::array<int, 3> n{nx, ny, nz};
    ++n[d];
    return n;
  }
  std::size_t face_index(int d, int i, int j, int k) const {
    const auto n = face_counts(d);
    return (std::size_t(k) * n[1] + j) * n[0] + i;
  }
};

}  // namespace meltsim::solver::fluid
