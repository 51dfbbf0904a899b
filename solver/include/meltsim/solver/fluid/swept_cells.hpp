#pragma once
// Which cells of the fluid grid a turning part can open or close. A point at distance rho from the
// axis and t along it circles the axis as the part turns (in the part's frame); it stays inside or
// outside the part for every angle unless that circle meets the surface. The circle can only meet
// a triangle whose (rho, t) bounds hold the point's (rho, t). For a grooved ring only the cells at
// the grooves' radii qualify: the rest keep their open fraction however far the ring turns.
#include <meltsim/geometry/triangle_mesh.hpp>
#include <meltsim/solver/fluid/grid.hpp>

#include <cstdint>
#include <vector>

namespace meltsim::solver::fluid {

// Per cell of `grid`, 1 if the open fraction sampled at n^3 points a cell (as FluidSystem samples
// it) can change while `mesh` turns about the axis through `origin` along `axis`; 0 if it cannot.
std::vector<std::uint8_t> swept_cells(const Grid& grid, int n, const geometry::TriangleMesh& mesh,
                                      const geometry::Vec3& origin, const geometry::Vec3& axis);

}  // namespace meltsim::solver::fluid
