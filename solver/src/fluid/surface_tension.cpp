// Interface curvature for the CSF surface tension force (Brackbill et al. 1992): the normal
// n = grad(alpha) / |grad(alpha)| at cell centres and kappa = -div(n), both by central differences
// (one-sided next to walls). Cells without a resolvable gradient get kappa = 0.
#include <meltsim/solver/fluid/flow_solver.hpp>

#include <cmath>

namespace meltsim::solver::fluid {

namespace {
constexpr long kParallelCells = 16384;  // below: one thread

// Central difference of field f along d at cell (i,j,k), one-sided where a neighbour is missing.
template <class Get>
double difference(const FlowTopology& t, int i, int j, int k, int d, double h, Get get) {
  long lo = t.cell_neighbor(i, j, k, d, -1), hi = t.cell_neighbor(i, j, k, d, +1);
  if (lo >= 0 && t.solid(lo)) lo = -1;
  if (hi >= 0 && t.solid(hi)) hi = -1;
  const long c = long(t.grid().index(i, j, k));
  const double span = (lo >= 0 ? h : 0) + (hi >= 0 ? h : 0);
  if (span == 0) return 0;
  return (get(hi >= 0 ? hi : c) - get(lo >= 0 ? lo : c)) / span;
}
}  // namespace

void FlowSolver::compute_curvature() {
  const Grid& g = grid_;
  const double h = g.h, tiny = 1e-6 / h;
  const auto& alpha = state.alpha;
  const long ncell = long(g.cells());
#pragma omp parallel for schedule(static) if (ncell > kParallelCells)
  for (long cell = 0; cell < ncell; ++cell) {
    const std::size_t c = std::size_t(cell);
    const auto [i, j, k] = g.ijk(c);
    double n[3], mag2 = 0;
    for (int d = 0; d < 3; ++d) {
      n[d] = topo_.solid(c) ? 0.0 : difference(topo_, i, j, k, d, h, [&](long x) { return alpha[x]; });
      mag2 += n[d] * n[d];
    }
    const double mag = std::sqrt(mag2);
    for (int d = 0; d < 3; ++d) grad_alpha_[d][c] = mag > tiny ? n[d] / mag : 0.0;
  }
#pragma omp parallel for schedule(static) if (ncell > kParallelCells)
  for (long cell = 0; cell < ncell; ++cell) {
    const std::size_t c = std::size_t(cell);
    const auto [i, j, k] = g.ijk(c);
    double div = 0;
    if (!topo_.solid(c))
      for (int d = 0; d < 3; ++d)
        div += difference(topo_, i, j, k, d, h, [&](long x) { return grad_alpha_[d][x]; });
    const bool interface = alpha[c] > 1e-6 && alpha[c] < 1 - 1e-6;
    kappa_[c] = interface ? -div : 0.0;
  }
}

}  // namespace meltsim::solver::fluid
