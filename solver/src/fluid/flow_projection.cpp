// The pressure projection of FlowSolver (incremental pressure correction). The predicted face
// velocities u* (which saw the old pressure) are corrected by the gradient of a pressure increment
// dp,  u = u* - beta grad dp,  beta = eps / (eps rho / dt + K)  (the predictor's diagonal without
// viscosity, so that strong drag stays consistent), such that the fluid volume fluxes
// phi = eps_f h^2 u satisfy continuity,
//   sum over a cell's faces of phi = s / rho_l - V d(eps)/dt.
// A symmetric positive semi-definite system (pure Neumann: p up to a constant).
// Where viscosity dominates (mu dt / (rho h^2) >> 1, the melt) this increment follows a change of
// the forcing only over many steps (the splitting error is ~ rho h^2 / (mu dt) per step; the
// rotational form p += dp - mu div u* removes it for uniform viscosity but was unstable here with
// the melt/air viscosity jump). So the pressure is split, p = p_static + p_dynamic: the static part
// balances gravity and surface tension for the present alpha (solve_static_pressure, every step),
// the increments only carry the dynamic part.
#include <meltsim/solver/fluid/flow_solver.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace meltsim::solver::fluid {

template <class Face, class Rhs>
void FlowSolver::assemble_poisson(Face&& face, Rhs&& rhs) {
  StencilMatrix& a = poisson_;
  a.active = topo_.fluid_cells();
  const auto& cells = a.active;
  const long nc = long(cells.size());
#pragma omp parallel for schedule(static) if (nc > 16384)
  for (long q = 0; q < nc; ++q) {
    const int c = cells[q];
    const auto& faces = topo_.cell_faces(std::size_t(c));
    const auto& nbs = topo_.cell_neighbors(std::size_t(c));
    double diag = 0, outflow = 0;
    a.nbr[c] = {-1, -1, -1, -1, -1, -1};
    a.off[c] = {0, 0, 0, 0, 0, 0};
    for (int d = 0; d < 3; ++d)
      for (int s = 0; s < 2; ++s) {
        const int m = 2 * d + s;
        const std::size_t f = std::size_t(faces[m]);
        if (!topo_.open(d, f)) continue;
        const auto [coef, flux] = face(d, f, topo_.face_lo(d, f), topo_.face_hi(d, f));
        outflow += (s ? 1 : -1) * flux;
        if (nbs[m] == c) continue;  // periodic axis one cell long
        diag += coef;
        a.nbr[c][m] = nbs[m];
        a.off[c][m] = -coef;
      }
    // a cell without open faces (enclosed by solids) has nothing to solve: dp = 0
    a.diag[c] = diag > 0 ? diag : 1.0;
    rhs_cell_[c] = diag > 0 ? rhs(c) - outflow : 0.0;
    null_group_[c] = diag > 0 ? topo_.component(std::size_t(c)) : -1;
  }
}

void FlowSolver::project(double dt) {
  const Grid& g = grid_;
  const double h = g.h, vol = g.cell_volume();
  StencilMatrix& a = poisson_;
  a.active = topo_.fluid_cells();
  const auto& cells = a.active;
  const long nc = long(cells.size());
  const int regions = topo_.components();
  if (settings_.air_takes_net_source) {
    // each connected region's net volume source goes to its air, in proportion to each cell's air volume
    std::fill(region_net_.begin(), region_net_.begin() + regions, 0.0);
    std::fill(region_air_.begin(), region_air_.begin() + regions, 0.0);
    for (int c : cells) {
      const int r = topo_.component(std::size_t(c));
      region_net_[r] += melt_volume_source_[c] - vol * (eps_[c] - eps_old_[c]) / dt;
      region_air_[r] += (1 - std::clamp(state.alpha[c], 0.0, 1.0)) * eps_[c];
    }
    for (int c : cells) {
      const int r = topo_.component(std::size_t(c));
      const double air = region_air_[r];
      air_sink_[c] = air > 0 ? region_net_[r] / air * (1 - std::clamp(state.alpha[c], 0.0, 1.0)) * eps_[c] : 0.0;
    }
  }
  assemble_poisson(
      [&](int d, std::size_t f, long lo, long hi) {
        const double eps_f = 0.5 * (eps_[lo] + eps_[hi]);
        return std::array<double, 2>{eps_f * h * beta_[d][f], eps_f * h * h * u_star_[d][f]};
      },
      [&](int c) { return melt_volume_source_[c] - vol * (eps_[c] - eps_old_[c]) / dt - air_sink_[c]; });
  for (int c : cells) dp_[c] = 0;
  report_.pressure = cg_.solve(a, rhs_cell_, dp_, NullSpace{true, &null_group_, regions});
  if (!report_.pressure.converged)
    throw std::runtime_error("fluid: the pressure solve did not converge: residual " +
                             std::to_string(report_.pressure.residual) + " after " +
                             std::to_string(report_.pressure.iterations) + " iterations");

  // Correct the open faces, close the others; the new fluxes feed the VOF step.
  for (int d = 0; d < 3; ++d) {
    const long nf = long(topo_.faces(d));
#pragma omp parallel for schedule(static) if (nf > 16384)
    for (long f = 0; f < nf; ++f) {
      if (!topo_.open(d, f)) {
        state.u[d][f] = phi_[d][f] = 0;
        continue;
      }
      const long lo = topo_.face_lo(d, f), hi = topo_.face_hi(d, f);
      const double un = u_star_[d][f] - beta_[d][f] * (dp_[hi] - dp_[lo]) / h;
      state.u[d][f] = un;
      phi_[d][f] = 0.5 * (eps_[lo] + eps_[hi]) * h * h * un;
    }
  }
  topo_.copy_periodic(state.u);
  topo_.copy_periodic(phi_);
#pragma omp parallel for schedule(static) if (nc > 16384)
  for (long q = 0; q < nc; ++q) state.p[cells[q]] += dp_[cells[q]];
  report_.continuity_error = continuity_error(dt);
}

void FlowSolver::initialize_pressure() {
  check_inputs(1.0);
  update_properties();
  if (settings_.fluid.surface_tension > 0) compute_curvature();
  solve_static_pressure(p_static_);
  state.p = p_static_;
}

void FlowSolver::solve_static_pressure(std::vector<double>& p) {
  const Grid& g = grid_;
  const double h = g.h;
  assemble_poisson(
      [&](int d, std::size_t, long lo, long hi) {
        const double w = 0.5 * (eps_[lo] + eps_[hi]) / (0.5 * (rho_[lo] + rho_[hi]));
        return std::array<double, 2>{w * h, w * h * h * body_force(d, lo, hi)};
      },
      [](int) { return 0.0; });
  // warm start from the last one; a cell cut off from all others has p = 0 (its own equation)
  for (int c : topo_.fluid_cells())
    if (null_group_[c] < 0) p[c] = 0;
  report_.static_pressure = cg_.solve(poisson_, rhs_cell_, p, NullSpace{true, &null_group_, topo_.components()});
  if (!report_.static_pressure.converged)
    throw std::runtime_error("fluid: the static pressure solve did not converge: residual " +
                             std::to_string(report_.static_pressure.residual));
}

// Largest |sum(phi) - source| dt / (eps V) over the fluid cells: how far continuity is off.
double FlowSolver::continuity_error(double dt) const {
  const Grid& g = grid_;
  const double vol = g.cell_volume();
  double worst = 0;
  for (int c : topo_.fluid_cells()) {
    const auto& faces = topo_.cell_faces(std::size_t(c));
    double net = 0;
    for (int d = 0; d < 3; ++d) net += phi_[d][faces[2 * d + 1]] - phi_[d][faces[2 * d]];
    const double source = melt_volume_source_[c] - vol * (eps_[c] - eps_old_[c]) / dt - air_sink_[c];
    worst = std::max(worst, std::abs(net - source) * dt / (eps_[c] * vol));
  }
  return worst;
}

}  // namespace meltsim::solver::fluid
