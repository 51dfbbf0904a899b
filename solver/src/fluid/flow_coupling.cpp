#include <meltsim/solver/fluid/flow_coupling.hpp>
#include <meltsim/solver/state_archive.hpp>
#include <meltsim/solver/fluid/void_fraction.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace meltsim::solver::fluid {

using geometry::Vec3;

FlowCoupling::FlowCoupling(const Grid& grid, FlowSettings settings) : grid_(grid), solver_(grid, std::move(settings)) {
  const std::size_t n = grid.cells();
  eps_start_.assign(n, 1.0);
  alpha_start_.assign(n, 0.0);
  weight_.assign(n, 0.0);
  for (int d = 0; d < 3; ++d) phi_[d].assign(solver_.topology().faces(d), 0.0);
}

void FlowCoupling::set_solids(const std::vector<std::uint8_t>& solid, const std::vector<Vec3>& wall_velocity,
                              const std::vector<double>& eps) {
  auto& in = solver_.inputs;
  if (solid != in.solid) ++stats_.solid_updates;
  for (std::size_t c = 0; c < solid.size(); ++c) {
    if (solid[c]) in.eps[c] = 1.0, solver_.state.alpha[c] = 0.0;  // a solid cell holds no fluid
    else if (in.solid[c]) in.eps[c] = eps[c], solver_.state.alpha[c] = 0.0;  // opened: air, at the particles' eps
  }
  in.solid = solid;
  in.wall_velocity = wall_velocity;
}

void FlowCoupling::set_void_fraction(const std::vector<double>& eps) {
  for (std::size_t c = 0; c < eps.size(); ++c) solver_.inputs.eps[c] = solid(c) ? 1.0 : eps[c];
}

std::size_t FlowCoupling::fluid_cell(const Vec3& x) const {
  const Grid& g = grid_;
  const auto at = [&](double v, double lo, int n) { return std::clamp(int(std::floor((v - lo) / g.h)), 0, n - 1); };
  const int i = at(x.x(), g.origin.x(), g.nx), j = at(x.y(), g.origin.y(), g.ny), k = at(x.z(), g.origin.z(), g.nz);
  return g.nearest(i, j, k, [&](std::size_t c) { return !solid(c); });
}

Vec3 FlowCoupling::velocity(std::size_t c) const {
  const auto [i, j, k] = grid_.ijk(c);
  return solver_.cell_velocity(i, j, k);
}

// A particle's drag acts where its volume is: split like the void fraction (DividedVoidFraction's
// sub-points, equal shares), each share in the fluid cell of its point. The particle sees the mean
// of those cells (mixture, eps, fluid velocity), the cells take its coefficient in shares, so the
// two sides of the drag see the same velocities.
template <class F>
void FlowCoupling::for_each_share(const dem::Particles& p, std::size_t i, F&& f) const {
  const auto& o = DividedVoidFraction::offsets();
  const double r = p.radius[i];
  for (const auto& d : o) f(fluid_cell(Vec3(p.x[i] + r * d.x(), p.y[i] + r * d.y(), p.z[i] + r * d.z())));
}

void FlowCoupling::particle_drag(dem::Particles& p, const std::vector<double>& eps, const DragModel& drag) const {
  const auto& f = solver_.settings().fluid;
  constexpr double share = 1.0 / DividedVoidFraction::kPoints;
  for (std::size_t i = 0; i < p.size(); ++i) {
    double a = 0, e = 0;
    Vec3 u = Vec3::Zero();
    for_each_share(p, i, [&](std::size_t c) {
      a += share * std::clamp(alpha(c), 0.0, 1.0), e += share * eps[c];
      u += share * velocity(c);
    });
    const double rho = a * f.melt_density + (1 - a) * f.air_density;
    const double mu = a * f.melt_viscosity + (1 - a) * f.air_viscosity;
    const double sx = p.vx[i] - u.x(), sy = p.vy[i] - u.y(), sz = p.vz[i] - u.z();
    const double slip = std::sqrt(sx * sx + sy * sy + sz * sz);
    p.drag_rate[i] = drag.coefficient({e, rho, mu, 2 * p.radius[i], slip}) * p.inv_mass[i];
    p.fluid_vx[i] = u.x(), p.fluid_vy[i] = u.y(), p.fluid_vz[i] = u.z();
    p.drag_jx[i] = p.drag_jy[i] = p.drag_jz[i] = 0;
  }
}

void FlowCoupling::drag_inputs(const dem::Particles& p, double interval) {
  auto& in = solver_.inputs;
  std::fill(in.drag.begin(), in.drag.end(), 0.0);
  std::fill(in.particle_velocity.begin(), in.particle_velocity.end(), Vec3::Zero());
  std::fill(weight_.begin(), weight_.end(), 0.0);
  constexpr double share = 1.0 / DividedVoidFraction::kPoints;
  const double inv_v = 1.0 / grid_.cell_volume();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r = p.radius[i], vol = share * 4.0 / 3.0 * std::numbers::pi * r * r * r;
    const double coef = p.drag_rate[i] * p.mass[i];
    Vec3 v(p.vx[i], p.vy[i], p.vz[i]);
    if (interval > 0 && coef > 0)
      v = Vec3(p.fluid_vx[i], p.fluid_vy[i], p.fluid_vz[i]) - Vec3(p.drag_jx[i], p.drag_jy[i], p.drag_jz[i]) / (coef * interval);
    for_each_share(p, i, [&](std::size_t c) {
      in.drag[c] += share * coef * inv_v;
      in.particle_velocity[c] += vol * v;
      weight_[c] += vol;
    });
  }
  for (std::size_t c = 0; c < weight_.size(); ++c)
    if (weight_[c] > 0) in.particle_velocity[c] /= weight_[c];
}

void FlowCoupling::set_melt(const std::vector<double>& melt_volume) {
  const double v = grid_.cell_volume();
  for (std::size_t c = 0; c < melt_volume.size(); ++c)
    solver_.state.alpha[c] = solid(c) ? 0.0 : melt_volume[c] / (solver_.inputs.eps[c] * v);
}

void FlowCoupling::melt_volume(std::vector<double>& out) const {
  const double v = grid_.cell_volume();
  out.resize(grid_.cells());
  for (std::size_t c = 0; c < out.size(); ++c)
    out[c] = solid(c) ? 0.0 : solver_.inputs.eps[c] * solver_.state.alpha[c] * v;
}

void FlowCoupling::advance(const std::vector<double>& eps, const std::vector<double>& melt_kg, double dt,
                           FluidEnergy* energy) {
  auto& in = solver_.inputs;
  const std::size_t n = grid_.cells();
  for (std::size_t c = 0; c < n; ++c) in.melt_source[c] = solid(c) ? 0.0 : melt_kg[c] / dt;
  eps_start_ = in.eps;
  const FlowTopology& topo = solver_.topology();
  const double h = grid_.h, h3 = h * h * h;
  double t = 0;
  while (t < dt) {
    double step = std::min(dt - t, solver_.max_time_step());
    if (dt - t - step < 1e-6 * dt) step = dt - t;  // no sliver of a last step
    t = step >= dt - t ? dt : t + step;
    // eps follows the particles linearly over the sub-steps: the projection sees its change spread out
    const double w = t / dt;
    for (std::size_t c = 0; c < n; ++c) in.eps[c] = solid(c) ? 1.0 : eps_start_[c] + w * (eps[c] - eps_start_[c]);
    alpha_start_ = solver_.state.alpha;
    solver_.step(step);
    const FlowStepReport& r = solver_.last_step();
    ++stats_.steps;
    stats_.linear_iterations += std::size_t(r.pressure.iterations + r.static_pressure.iterations);
    for (const auto& v : r.viscous) stats_.linear_iterations += std::size_t(v.iterations);
    stats_.max_continuity_error = std::max(stats_.max_continuity_error, r.continuity_error);
    // The drag term's momentum as the momentum predictor has it (implicit in the new u), the share
    // of closed faces, and the volume fluxes the heat moves with.
    for (int d = 0; d < 3; ++d) {
      std::fill(phi_[d].begin(), phi_[d].end(), 0.0);
      double kick = 0, wall = 0;
      for (int f : topo.open_faces(d)) {
        const long lo = topo.face_lo(d, std::size_t(f)), hi = topo.face_hi(d, std::size_t(f));
        const double u = solver_.state.u[d][f];
        if (in.drag[lo] > 0 || in.drag[hi] > 0)
          kick += 0.5 * (in.drag[lo] * in.particle_velocity[lo][d] + in.drag[hi] * in.particle_velocity[hi][d]) -
                  0.5 * (in.drag[lo] + in.drag[hi]) * u;
        phi_[d][f] = 0.5 * (in.eps[lo] + in.eps[hi]) * h * h * u;
      }
      for (int c : topo.fluid_cells()) {
        if (in.drag[c] == 0) continue;
        const auto& faces = topo.cell_faces(std::size_t(c));
        for (int s = 0; s < 2; ++s)
          if (!topo.open(d, std::size_t(faces[2 * d + s]))) wall += 0.5 * in.drag[c] * in.particle_velocity[c][d];
      }
      stats_.drag_to_fluid[d] += kick * h3 * step;
      stats_.drag_to_walls[d] += wall * h3 * step;
    }
    if (energy) energy->advect(phi_, alpha_start_, step);
  }
}

void FlowCoupling::checkpoint(StateArchive& ar) {
  {
    const auto s = ar.scope("solver");
    solver_.checkpoint(ar);
  }
  ar.value("steps", stats_.steps), ar.value("linear_iterations", stats_.linear_iterations);
  ar.value("max_continuity_error", stats_.max_continuity_error), ar.value("solid_updates", stats_.solid_updates);
  std::vector<geometry::Vec3> drag{stats_.drag_to_fluid, stats_.drag_to_walls};
  ar.array_of<double>("drag_to", drag, 3);
  if (ar.loading()) {
    if (drag.size() != 2) throw std::runtime_error("checkpoint: the flow books are malformed");
    stats_.drag_to_fluid = drag[0], stats_.drag_to_walls = drag[1];
  }
  ar.array("eps_start", eps_start_), ar.array("alpha_start", alpha_start_);
}

}  // namespace meltsim::solver::fluid
