#pragma once
// The fluid grid: cubic cells of edge h over a box, cell-centred fields stored flat with x fastest
// (index = (k ny + j) nx + i). Face fields of a staggered (MAC) layout use the same numbering
// with one more face in their own direction (face_index).
#include <meltsim/geometry/types.hpp>

#include <array>
#include <cstddef>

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
