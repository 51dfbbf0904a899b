// FlowSolver: construction, input checks, the order of one step, and the time-step limit.
#include <meltsim/solver/state_archive.hpp>
// The momentum predictor, the projection and the curvature live in their own files.
#include <meltsim/solver/fluid/flow_solver.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace meltsim::solver::fluid {

void FlowSettings::validate() const {
  const auto& f = fluid;
  if (!(f.melt_density > 0) || !(f.air_density > 0))
    throw std::invalid_argument("fluid: melt and air densities must be > 0");
  if (!(f.melt_viscosity >= 0) || !(f.air_viscosity >= 0))
    throw std::invalid_argument("fluid: melt and air viscosities must be >= 0");
  if (!(f.surface_tension >= 0)) throw std::invalid_argument("fluid: surface tension must be >= 0");
  if (!gravity.allFinite()) throw std::invalid_argument("fluid: gravity must be finite");
  if (!(courant > 0 && courant <= 1)) throw std::invalid_argument("fluid: courant must be in (0, 1]");
  if (!(tolerance > 0 && tolerance < 1))
    throw std::invalid_argument("fluid: solver tolerance must be in (0, 1)");
  if (max_iterations < 1) throw std::invalid_argument("fluid: max_iterations must be >= 1");
  boundary.validate();
}

namespace {
FlowSettings validated(FlowSettings s) {
  s.validate();
  return s;
}
}  // namespace

FlowSolver::FlowSolver(const Grid& grid, FlowSettings settings)
    : grid_(grid),
      settings_(validated(std::move(settings))),
      topo_(grid, settings_.boundary),
      vof_(topo_, settings_.vof) {
  const std::size_t n = grid.cells();
  state.alpha.assign(n, 0.0);
  state.p.assign(n, 0.0);
  inputs.eps.assign(n, 1.0);
  inputs.solid.assign(n, 0);
  inputs.wall_velocity.assign(n, geometry::Vec3::Zero());
  inputs.drag.assign(n, 0.0);
  inputs.particle_velocity.assign(n, geometry::Vec3::Zero());
  inputs.melt_source.assign(n, 0.0);
  for (auto* v :
       {&rho_, &mu_eps_, &eps_, &eps_old_, &kappa_, &dp_, &p_static_, &rhs_cell_, &melt_volume_source_, &air_sink_})
    v->assign(n, 0.0);
  poisson_.resize(n);
  poisson_.dims = {grid.nx, grid.ny, grid.nz};  // cells: the multigrid preconditioner may coarsen it
  for (auto* v : {&region_net_, &region_air_}) v->assign(n, 0.0);
  null_group_.assign(n, -1);
  std::size_t most = n;
  for (int d = 0; d < 3; ++d) {
    const std::size_t nf = topo_.faces(d);
    most = std::max(most, nf);
    state.u[d].assign(nf, 0.0);
    for (auto* v : {&u_star_[d], &beta_[d], &phi_[d], &rhs_face_[d]}) v->assign(nf, 0.0);
    grad_alpha_[d].assign(n, 0.0);
    viscous_[d].resize(nf);
    viscous_[d].dims = grid.face_counts(d);  // faces of direction d: a grid too
  }
  cg_.resize(most);
  cg_.tolerance = settings_.tolerance;
  cg_.max_iterations = settings_.max_iterations;
  cg_.preconditioner = settings_.preconditioner;
}

void FlowSolver::check_inputs(double dt) {
  if (!(dt > 0) || !std::isfinite(dt)) throw std::invalid_argument("fluid step: dt must be > 0");
  const std::size_t n = grid_.cells();
  const auto& in = inputs;
  if (in.eps.size() != n || in.solid.size() != n || in.wall_velocity.size() != n || in.drag.size() != n ||
      in.particle_velocity.size() != n || in.melt_source.size() != n || state.alpha.size() != n ||
      state.p.size() != n)
    throw std::invalid_argument("fluid step: every cell field needs " + std::to_string(n) + " values");
  for (int d = 0; d < 3; ++d)
    if (state.u[d].size() != topo_.faces(d))
      throw std::invalid_argument("fluid step: face velocity field " + std::to_string(d) +
                                  " has the wrong size");
  for (std::size_t c = 0; c < n; ++c) {
    if (in.solid[c]) continue;
    if (!(in.eps[c] > 0 && in.eps[c] <= 1))
      throw std::invalid_argument("fluid step: eps of fluid cell " + std::to_string(c) + " is " +
                                  std::to_string(in.eps[c]) +
                                  ", must be in (0, 1] (mark solid cells as solid)");
    if (!(in.drag[c] >= 0)) throw std::invalid_argument("fluid step: drag coefficient K must be >= 0");
  }
  // A moved part changes the mask: re-mark open faces (no allocation, lists keep their capacity).
  if (first_step_ || in.solid != topo_.solid_flags()) {
    // A cell that turned fluid brings its fluid along (no change of eps for the projection to fill).
    if (!first_step_)
      for (std::size_t c = 0; c < n; ++c)
        if (topo_.solid(c) && !in.solid[c]) eps_old_[c] = in.eps[c];
    topo_.set_solid(in.solid);
  }
}

void FlowSolver::update_properties() {
  const auto& f = settings_.fluid;
  const long n = long(grid_.cells());
#pragma omp parallel for schedule(static) if (n > 16384)
  for (long c = 0; c < n; ++c) {
    const double a = std::clamp(state.alpha[c], 0.0, 1.0);
    const bool solid = topo_.solid(c);
    eps_[c] = solid ? 0.0 : inputs.eps[c];
    rho_[c] = a * f.melt_density + (1 - a) * f.air_density;
    mu_eps_[c] = eps_[c] * (a * f.melt_viscosity + (1 - a) * f.air_viscosity);
    melt_volume_source_[c] = solid ? 0.0 : inputs.melt_source[c] / f.melt_density;
  }
}

void FlowSolver::step(double dt) {
  check_inputs(dt);
  update_properties();
  if (first_step_) eps_old_ = eps_;  // no change of eps before the first step
  first_step_ = false;
  if (settings_.fluid.surface_tension > 0) compute_curvature();
  if (settings_.static_pressure) {
    // p = p_static + p_dynamic: renew the static part for the present alpha, keep the dynamic one
    for (int c : topo_.fluid_cells()) state.p[c] -= p_static_[c];
    solve_static_pressure(p_static_);
    for (int c : topo_.fluid_cells()) state.p[c] += p_static_[c];
  }
  for (int d = 0; d < 3; ++d) predict_momentum(d, dt);
  project(dt);
  // Melt moves with the fluxes that satisfy continuity, so alpha stays bounded with the new eps.
  // Sub-steps keep the VOF Courant number at its setting while the flow step may be longer.
  const double dt_vof = vof_.max_time_step(phi_, eps_old_);
  const int substeps = dt_vof < dt ? int(std::ceil(dt / dt_vof)) : 1;
  vof_.advance(state.alpha, phi_, eps_old_, melt_volume_source_, dt, substeps, eps_, air_sink_);
  report_.vof_substeps = substeps;
  eps_old_ = eps_;
}

double FlowSolver::max_time_step() const {
  const double h = grid_.h;
  double speed = 0;
  for (int k = 0; k < grid_.nz; ++k)
    for (int j = 0; j < grid_.ny; ++j)
      for (int i = 0; i < grid_.nx; ++i) speed = std::max(speed, cell_velocity(i, j, k).cwiseAbs().sum());
  double dt = std::numeric_limits<double>::infinity();
  if (speed > 0) dt = settings_.courant * h / speed;
  // The VOF is sub-stepped to its own Courant number; the step itself must keep every cell's
  // outflow below its fluid volume (with the last step's fluxes; solid cells carry none).
  const double dt_vof = vof_.max_time_step(phi_, inputs.eps);
  dt = std::min(dt, dt_vof * settings_.courant / settings_.vof.courant);
  const auto& f = settings_.fluid;
  if (f.surface_tension > 0)
    dt = std::min(dt, std::sqrt(0.5 * (f.melt_density + f.air_density) * h * h * h /
                                (2 * std::numbers::pi * f.surface_tension)));
  const double g = settings_.gravity.norm();
  if (g > 0) dt = std::min(dt, std::sqrt(2 * settings_.courant * h / g));
  return dt;
}

double FlowSolver::melt_volume() const {
  double v = 0;
  for (std::size_t c = 0; c < grid_.cells(); ++c)
    if (!inputs.solid[c]) v += inputs.eps[c] * state.alpha[c];
  return v * grid_.cell_volume();
}

geometry::Vec3 FlowSolver::cell_velocity(int i, int j, int k) const {
  geometry::Vec3 v;
  for (int d = 0; d < 3; ++d)
    v[d] = 0.5 * (state.u[d][topo_.cell_face(d, i, j, k, -1)] + state.u[d][topo_.cell_face(d, i, j, k, +1)]);
  return v;
}

void FlowSolver::checkpoint(StateArchive& ar) {
  ar.array("alpha", state.alpha), ar.array("p", state.p);
  ar.array("u0", state.u[0]), ar.array("u1", state.u[1]), ar.array("u2", state.u[2]);
  ar.array("eps", inputs.eps), ar.array("solid", inputs.solid), ar.array("drag", inputs.drag);
  ar.array_of<double>("wall_velocity", inputs.wall_velocity, 3);
  ar.array_of<double>("particle_velocity", inputs.particle_velocity, 3);
  ar.array("melt_source", inputs.melt_source);
  ar.array("eps_old", eps_old_), ar.array("p_static", p_static_);
  ar.value("first_step", first_step_);
  // The open faces follow the solid cells: set as the last step left them.
  if (ar.loading() && !first_step_) topo_.set_solid(inputs.solid);
}

}  // namespace meltsim::solver::fluid
