#pragma once
// The particles' share of each fluid cell (Eq. 9: eps = 1 - eps_s), by the divided model: every
// particle is split into 29 sub-points of equal volume (a low-discrepancy set: golden-spiral
// directions, volume-stratified radii), each put in the cell that holds it. A particle across a cell
// face is shared between the cells, so the field is smooth as particles move, and the solid volume
// of the whole grid equals the particles' volume exactly.
#include <meltsim/solver/dem/particles.hpp>
#include <meltsim/solver/fluid/grid.hpp>

#include <vector>

namespace meltsim::solver::fluid {

class DividedVoidFraction {
 public:
  static constexpr int kPoints = 29;
  // The smallest void fraction a cell is given (a cell packed beyond it is treated as this full).
  static constexpr double kMinimum = 0.05;

  // Solid volume per cell (m^3, grid.cells() values): sub-points outside the grid go to the
  // nearest cell, so no particle volume is lost.
  static void solid_volume(const dem::Particles& p, const Grid& grid, std::vector<double>& out);
  // eps per cell from the solid volume and the cell's open (not wall) fraction, in [kMinimum, 1].
  static void void_fraction(const std::vector<double>& solid_volume, const std::vector<float>& open_fraction,
                            const Grid& grid, std::vector<double>& eps);
  // The sub-point offsets for a unit sphere (kPoints, each of volume 1/kPoints of the sphere).
  static const std::array<geometry::Vec3, kPoints>& offsets();
};

}  // namespace meltsim::solver::fluid
