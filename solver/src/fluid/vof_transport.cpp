#include <meltsim/solver/fluid/vof_transport.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace meltsim::solver::fluid {

VofTransport::VofTransport(const FlowTopology& topology, VofSettings settings)
    : topo_(topology), settings_(settings) {
  if (!(settings.compression >= 0))
    throw std::invalid_argument("VOF compression factor c_alpha must be >= 0");
  if (!(settings.courant > 0 && settings.courant <= 1))
    throw std::invalid_argument("VOF Courant number must be in (0, 1]");
  const std::size_t n = topo_.grid().cells();
  for (int d = 0; d < 3; ++d) {
    low_[d].assign(topo_.faces(d), 0.0);
    anti_[d].assign(topo_.faces(d), 0.0);
    grad_[d].assign(n, 0.0);
  }
  melt_low_.assign(n, 0.0);
  fluid_.assign(n, 0.0);
  fluid_next_.assign(n, 0.0);
  alpha_low_.assign(n, 0.0);
  r_plus_.assign(n, 0.0);
  r_minus_.assign(n, 0.0);
}

namespace {
// Below this many cells (or faces) a loop runs on one thread: starting threads costs more.
constexpr long kParallelCells = 16384;

}  // namespace

void VofTransport::advance(std::vector<double>& alpha, const std::array<std::vector<double>, 3>& phi,
                           const std::vector<double>& eps, const std::vector<double>& source, double dt,
                           int substeps, const std::vector<double>& eps_new, const std::vector<double>& air_sink) {
  const Grid& g = topo_.grid();
  const std::size_t nc = g.cells();
  if (!(dt > 0)) throw std::invalid_argument("VOF step: dt must be > 0");
  if (alpha.size() != nc || eps.size() != nc || (!source.empty() && source.size() != nc) ||
      (!eps_new.empty() && eps_new.size() != nc) || (!air_sink.empty() && air_sink.size() != nc))
    throw std::invalid_argument("VOF step: alpha, eps and source need one value per cell (" +
                                std::to_string(nc) + ")");
  for (int d = 0; d < 3; ++d)
    if (phi[d].size() != topo_.faces(d))
      throw std::invalid_argument("VOF step: the face flux of direction " + std::to_string(d) +
                                  " has the wrong size");
  const double vol = g.cell_volume();
  const long ncell = long(nc);
  if (substeps < 1) throw std::invalid_argument("VOF step: substeps must be >= 1");
#pragma omp parallel for schedule(static) if (ncell > kParallelCells)
  for (long c = 0; c < ncell; ++c) fluid_[c] = eps[c] > 0 ? eps[c] * vol : 0.0;
  // Sub-steps carry their own fluid volume on, so each one is bounded and conservative.
  for (int m = 0; m < substeps; ++m) {
    stage(alpha, fluid_, phi, source, air_sink, dt / substeps, alpha, fluid_next_);
    std::swap(fluid_, fluid_next_);
  }
  if (eps_new.empty()) return;
    // The melt volume over the caller's fluid volume: exact melt books; bounded to the continuity
    // error of the fluxes.
#pragma omp parallel for schedule(static) if (ncell > kParallelCells)
  for (long c = 0; c < ncell; ++c)
    if (fluid_[c] > 0 && eps_new[c] > 0) alpha[c] *= fluid_[c] / (eps_new[c] * vol);
}

void VofTransport::stage(const std::vector<double>& alpha, const std::vector<double>& fluid,
                         const std::array<std::vector<double>, 3>& phi, const std::vector<double>& source,
                         const std::vector<double>& air_sink, double dt, std::vector<double>& alpha_out,
                         std::vector<double>& fluid_out) {
  const Grid& g = topo_.grid();
  const long ncell = long(g.cells());
  const double h = g.h;
  const bool compress = settings_.scheme != VofScheme::upwind && settings_.compression > 0;

  // Cell-centred gradient of alpha (central inside, one-sided next to walls): the interface normal.
  if (settings_.scheme != VofScheme::upwind) {
#pragma omp parallel for schedule(static) if (ncell > kParallelCells)
    for (long cell = 0; cell < ncell; ++cell) {
      const std::size_t c = std::size_t(cell);
      const auto& nb = topo_.cell_neighbors(c);
      for (int d = 0; d < 3; ++d) {
        long lo = nb[2 * d], hi = nb[2 * d + 1];
        if (lo >= 0 && fluid[lo] <= 0) lo = -1;
        if (hi >= 0 && fluid[hi] <= 0) hi = -1;
        const double a_lo = lo >= 0 ? alpha[lo] : alpha[c], a_hi = hi >= 0 ? alpha[hi] : alpha[c];
        const double span = (lo >= 0 ? h : 0) + (hi >= 0 ? h : 0);
        grad_[d][c] = span > 0 ? (a_hi - a_lo) / span : 0.0;
      }
    }
  }

  // Upwind and antidiffusive (high-order minus upwind) fluxes on every face that carries flow.
  for (int d = 0; d < 3; ++d) {
    const long nf = long(topo_.faces(d));
#pragma omp parallel for schedule(static) if (nf > kParallelCells)
    for (long f = 0; f < nf; ++f) {
      low_[d][f] = anti_[d][f] = 0;
      const double F = phi[d][f];
      if (F == 0) continue;
      if (topo_.alias(d, f)) continue;
      const long lo = topo_.face_lo(d, f), hi = topo_.face_hi(d, f);
      if (lo < 0 || hi < 0) continue;
      const long up = F > 0 ? lo : hi, down = F > 0 ? hi : lo;
      const double a_up = alpha[up], a_down = alpha[down];
      low_[d][f] = F * a_up;
      if (settings_.scheme == VofScheme::upwind) continue;
      const long upup = topo_.cell_neighbors(std::size_t(up))[2 * d + (F > 0 ? 0 : 1)];  // behind up
      if (upup < 0 || fluid[upup] <= 0) continue;  // next to a wall: upwind
      const double a_upup = alpha[upup];
      const double courant = std::min(1.0, std::abs(F) * dt / fluid[up]);  // of the face
      // the interface normal at the face: the face difference along d, cell gradients across
      const double gd = (alpha[hi] - alpha[lo]) / h;
      double mag2 = gd * gd;
      for (int e = 0; e < 3; ++e)
        if (e != d) {
          const double ge = 0.5 * (grad_[e][lo] + grad_[e][hi]);
          mag2 += ge * ge;
        }
      const double mag = std::sqrt(mag2);
      const double n_d = mag > 1e-8 / h ? gd / mag : 0.0;
      double a_face = a_up;
      if (settings_.scheme == VofScheme::tvd) {
        // Flux-limited Lax-Wendroff with the compressive superbee limiter.
        const double jump = a_down - a_up;
        if (jump != 0) {
          const double r = (a_up - a_upup) / jump;
          const double psi = std::max({0.0, std::min(2 * r, 1.0), std::min(r, 2.0)});
          a_face = a_up + 0.5 * (1 - courant) * psi * jump;
        }
      } else if (std::abs(a_down - a_upup) > 1e-12) {
        // CICSAM (Ubbink 1997), normalised variables: the compressive Hyper-C where the interface
        // lies across the face, ULTIMATE-QUICKEST where it lies along it.
        const double c = std::max(courant, 1e-12);
        const double t = (a_up - a_upup) / (a_down - a_upup);
        double t_face = t;
        if (t >= 0 && t <= 1) {
          const double cbc = std::min(1.0, t / c);
          const double uq = std::min((8 * c * t + (1 - c) * (6 * t + 3)) / 8, cbc);
          const double gamma = std::min(1.0, n_d * n_d);  // (cos 2 theta + 1) / 2
          t_face = gamma * cbc + (1 - gamma) * uq;
        }
        a_face = a_upup + t_face * (a_down - a_upup);
      }
      double high = F * a_face;
      if (compress && n_d != 0) {
        // Eq. 18's compression: a flux c_alpha |phi| n_d alpha (1 - alpha) towards the melt.
        const double a_mid = 0.5 * (alpha[lo] + alpha[hi]);
        high += settings_.compression * std::abs(F) * n_d * a_mid * (1 - a_mid);
      }
      anti_[d][f] = high - low_[d][f];
    }
  }

  // Upwind step: bounded (while no cell loses more than its fluid volume) and conservative.
  bool too_long = false;
#pragma omp parallel for schedule(static) reduction(|| : too_long) if (ncell > kParallelCells)
  for (long cell = 0; cell < ncell; ++cell) {
    const std::size_t c = std::size_t(cell);
    if (fluid[c] <= 0) continue;
    const auto& faces = topo_.cell_faces(c);
    double net_phi = 0, net_low = 0;
    for (int d = 0; d < 3; ++d) {
      const std::size_t fm = faces[2 * d], fp = faces[2 * d + 1];
      net_phi += phi[d][fp] - phi[d][fm];
      net_low += low_[d][fp] - low_[d][fm];
    }
    const double s = source.empty() ? 0.0 : source[c];
    fluid_out[c] = fluid[c] - dt * net_phi + dt * s - (air_sink.empty() ? 0.0 : dt * air_sink[c]);
    melt_low_[c] = fluid[c] * alpha[c] - dt * net_low + dt * s;
    if (!(fluid_out[c] > 0)) too_long = true;
    alpha_low_[c] = fluid_out[c] > 0 ? melt_low_[c] / fluid_out[c] : alpha[c];
  }
  if (too_long)
    throw std::invalid_argument(
        "VOF step: dt is too long, a cell would lose all its fluid (use "
        "max_time_step)");

    // Zalesak's limiter: the share of each cell's incoming / outgoing antidiffusion that keeps it
    // within the extremes of itself and its neighbours, before and after the upwind step.
#pragma omp parallel for schedule(static) if (ncell > kParallelCells)
  for (long cell = 0; cell < ncell; ++cell) {
    const std::size_t c = std::size_t(cell);
    if (fluid[c] <= 0) continue;
    const auto& nbs = topo_.cell_neighbors(c);
    const auto& faces = topo_.cell_faces(c);
    double a_max = std::max(alpha[c], alpha_low_[c]), a_min = std::min(alpha[c], alpha_low_[c]);
    double p_in = 0, p_out = 0;
    for (int d = 0; d < 3; ++d)
      for (int s = -1; s <= 1; s += 2) {
        const long nb = nbs[2 * d + (s > 0)];
        if (nb >= 0 && fluid[nb] > 0) {
          a_max = std::max({a_max, alpha[nb], alpha_low_[nb]});
          a_min = std::min({a_min, alpha[nb], alpha_low_[nb]});
        }
        const double a = anti_[d][faces[2 * d + (s > 0)]];
        const double gain = s < 0 ? a : -a;  // melt entering this cell
        (gain > 0 ? p_in : p_out) += dt * std::abs(gain);
      }
    a_max = std::min(a_max, 1.0);
    a_min = std::max(a_min, 0.0);
    const double q_in = std::max(0.0, a_max * fluid_out[c] - melt_low_[c]);
    const double q_out = std::max(0.0, melt_low_[c] - a_min * fluid_out[c]);
    r_plus_[c] = p_in > 0 ? std::min(1.0, q_in / p_in) : 1.0;
    r_minus_[c] = p_out > 0 ? std::min(1.0, q_out / p_out) : 1.0;
  }
  for (int d = 0; d < 3; ++d) {
    const long nf = long(topo_.faces(d));
#pragma omp parallel for schedule(static) if (nf > kParallelCells)
    for (long f = 0; f < nf; ++f) {
      const double a = anti_[d][f];
      if (a == 0) continue;
      const long lo = topo_.face_lo(d, f), hi = topo_.face_hi(d, f);
      anti_[d][f] = a * (a > 0 ? std::min(r_plus_[hi], r_minus_[lo]) : std::min(r_plus_[lo], r_minus_[hi]));
    }
  }

  // Limited correction, then alpha = melt volume / fluid volume (alpha_out may be alpha: every
  // read of alpha is done by now).
#pragma omp parallel for schedule(static) if (ncell > kParallelCells)
  for (long cell = 0; cell < ncell; ++cell) {
    const std::size_t c = std::size_t(cell);
    if (fluid[c] <= 0) {
      fluid_out[c] = fluid[c];
      continue;
    }
    const auto& faces = topo_.cell_faces(c);
    double net = 0;
    for (int d = 0; d < 3; ++d) net += anti_[d][faces[2 * d + 1]] - anti_[d][faces[2 * d]];
    alpha_out[c] = (melt_low_[c] - dt * net) / fluid_out[c];
  }
}

double VofTransport::max_time_step(const std::array<std::vector<double>, 3>& phi,
                                   const std::vector<double>& eps) const {
  const double courant = settings_.courant;
  const Grid& g = topo_.grid();
  const double vol = g.cell_volume();
  double dt = std::numeric_limits<double>::infinity();
  for (std::size_t c = 0; c < g.cells(); ++c) {
    if (eps[c] <= 0) continue;
    const auto& faces = topo_.cell_faces(c);
    double out = 0;
    for (int d = 0; d < 3; ++d) {
      out += std::max(0.0, phi[d][faces[2 * d + 1]]);
      out += std::max(0.0, -phi[d][faces[2 * d]]);
    }
    if (out > 0) dt = std::min(dt, courant * eps[c] * vol / out);
  }
  return dt;
}

}  // namespace meltsim::solver::fluid
