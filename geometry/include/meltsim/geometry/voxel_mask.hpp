#pragma once
// A Cartesian grid over a box and the fraction of each cell that is fluid (not inside a solid part).
#include <meltsim/geometry/types.hpp>

#include <functional>
#include <vector>

namespace meltsim::geometry {

struct CartesianGrid {
  Vec3 origin = Vec3::Zero();        // low corner
  double cell = 0;                   // cell edge length, m
  std::array<int, 3> n{0, 0, 0};     // cells per direction

  // The smallest grid of cubic cells of edge `cell` that covers `box`.
  static CartesianGrid covering(const Aabb& box, double cell);
  std::size_t cells() const { return std::size_t(n[0]) * n[1] * n[2]; }
  std::size_t index(int i, int j, int k) const { return (std::size_t(k) * n[1] + j) * n[0] + i; }
  Vec3 center(int i, int j, int k) const {
    return origin + cell * Vec3(i + 0.5, j + 0.5, k + 0.5);
  }
};

struct VoxelMask {
  CartesianGrid grid;
  std::vector<float> fluid_fraction;  // per cell, in [0, 1]; index by grid.index(i, j, k)
  double fluid_volume() const;        // m^3
  std::size_t fluid_cells(float threshold = 0.5f) const;
};

// Classifies sub-points (subsamples^3 per cell) with `is_fluid`; threaded with OpenMP, so the
// predicate must be thread-safe (SurfaceQuery is).
VoxelMask build_voxel_mask(const CartesianGrid& grid, const std::function<bool(const Vec3&)>& is_fluid,
                           int subsamples = 2);

}  // namespace meltsim::geometry
