#include <meltsim/geometry/voxel_mask.hpp>

#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <algorithm>
#include <numeric>
#include <stdexcept>

namespace meltsim::geometry {

CartesianGrid CartesianGrid::covering(const Aabb& box, double cell) {
  if (!(cell > 0) || box.empty()) throw std::invalid_argument("CartesianGrid::covering: empty box or cell <= 0");
  CartesianGrid g;
  g.origin = box.lo;
  g.cell = cell;
  for (int d = 0; d < 3; ++d) {
    // A relative slack so that a box of exactly m cells (1.0 / 0.02) does not get m + 1 from round-off.
    const double m = std::ceil(box.size()[d] / cell * (1 - 1e-12));
    if (!(m < std::numeric_limits<int>::max())) throw std::invalid_argument("CartesianGrid::covering: too many cells");
    g.n[d] = std::max(1, static_cast<int>(m));
  }
  return g;
}

double VoxelMask::fluid_volume() const {
  const double sum = std::accumulate(fluid_fraction.begin(), fluid_fraction.end(), 0.0);
  return sum * grid.cell * grid.cell * grid.cell;
}

std::size_t VoxelMask::fluid_cells(float threshold) const {
  std::size_t count = 0;
  for (float f : fluid_fraction) count += f >= threshold;
  return count;
}

VoxelMask build_voxel_mask(const CartesianGrid& grid, const std::function<bool(const Vec3&)>& is_fluid,
                           int subsamples) {
  if (subsamples < 1) throw std::invalid_argument("build_voxel_mask: subsamples < 1");
  VoxelMask mask{grid, std::vector<float>(grid.cells(), 0.0f)};
  const int s = subsamples;
  const double sub = grid.cell / s;
  const double per_point = 1.0 / (double(s) * s * s);
  // An exception must not leave an OpenMP region: keep the first, skip the rest, rethrow after.
  std::exception_ptr error;
  std::atomic<bool> failed{false};
  // Rows dealt round-robin: balanced for smoothly varying cost, and the same thread gets the same
  // rows on every run.
#pragma omp parallel for collapse(2) schedule(static, 1)
  for (int k = 0; k < grid.n[2]; ++k)
    for (int j = 0; j < grid.n[1]; ++j) {
      if (failed.load(std::memory_order_relaxed)) continue;
      try {
        for (int i = 0; i < grid.n[0]; ++i) {
          // Sub-points at the centres of the s^3 sub-cells: a midpoint rule for the fluid fraction.
          const Vec3 corner = grid.origin + grid.cell * Vec3(i, j, k);
          int fluid = 0;
          for (int c = 0; c < s; ++c)
            for (int b = 0; b < s; ++b)
              for (int a = 0; a < s; ++a) fluid += is_fluid(corner + sub * Vec3(a + 0.5, b + 0.5, c + 0.5));
          mask.fluid_fraction[grid.index(i, j, k)] = static_cast<float>(fluid * per_point);
        }
      } catch (...) {
#pragma omp critical(meltsim_voxel_mask_error)
        {
          if (!error) error = std::current_exception();
        }
        failed = true;
      }
    }
  if (error) std::rethrow_exception(error);
  return mask;
}

}  // namespace meltsim::geometry
