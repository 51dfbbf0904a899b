#include <meltsim/solver/heat/shell_model.hpp>
#include <meltsim/solver/dem/permute.hpp>
#include <meltsim/solver/state_archive.hpp>

#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace meltsim::solver::heat {

namespace {
constexpr double kFourPi = 4 * std::numbers::pi;
// A partly melted outer shell thinner than this (relative to its mass) is melted whole: its
// half-shell conductance would grow without bound.
constexpr double kSliver = 1e-9;

template <class T>
void compact(std::vector<T>& v, const std::vector<std::uint8_t>& flags, int stride) {
  std::size_t w = 0;
  for (std::size_t i = 0; i < flags.size(); ++i) {
    if (flags[i]) continue;
    for (int s = 0; s < stride; ++s) v[w * stride + s] = v[i * stride + s];
    ++w;
  }
  v.resize(w * stride);
}

// Shell [a, b] in factored forms, so that a thin outer shell (b -> a) keeps its volume and its
// node-to-surface gap accurate (no cancellation).
// b^3 - a^3 = (b - a)(b^2 + ab + a^2)
double shell_volume_factor(double a, double b) { return (b - a) * (b * b + a * b + a * a); }
// <r^2> over the shell (volume-weighted), 3/5 (b^5 - a^5) / (b^3 - a^3).
double mean_r2(double a, double b) {
  const double a2 = a * a, b2 = b * b;
  return 0.6 * (b2 * b2 + b2 * b * a + b2 * a2 + b * a2 * a + a2 * a2) / (b2 + a * b + a2);
}
// b^2 - mean_r2(a, b) = (b - a)(0.4 b^3 + 0.8 a b^2 + 1.2 a^2 b + 0.6 a^3) / (b^2 + ab + a^2):
// 0.4 b^2 for the centre sphere, (b - a) b for a thin shell.
double r2_gap_to_outer_face(double a, double b) {
  return (b - a) * (0.4 * b * b * b + 0.8 * a * b * b + 1.2 * a * a * b + 0.6 * a * a * a) / (b * b + a * b + a * a);
}

// Solves the backward-Euler step for the temperature changes d (n unknowns, centre first):
//   (mc_k + dt sum G) d_k - dt sum G d_nb = -dt sum G (T_k - T_nb)
// and the boundary on the outer row: its heat flow is b_flow - b_diag d_outer (W), b_flow its value
// at the old temperatures (passed in, so that no large a (Tm - T) is formed as a difference).
// Solving for changes instead of new values keeps the sensible-heat sum exact to round-off of the
// change itself.
void solve_changes(int n, double dt, const double* mc, const double* g, const double* t, double b_diag, double b_flow,
                   double* d, double* cp, double* dp) {
  double prev_cp = 0, prev_dp = 0;
  for (int k = 0; k < n; ++k) {
    const double g_lo = k > 0 ? dt * g[k - 1] : 0.0, g_hi = k < n - 1 ? dt * g[k] : 0.0;
    double diag = mc[k] + g_lo + g_hi;
    double rhs = (k > 0 ? -g_lo * (t[k] - t[k - 1]) : 0.0) + (k < n - 1 ? -g_hi * (t[k] - t[k + 1]) : 0.0);
    if (k == n - 1) {
      diag += dt * b_diag;
      rhs += dt * b_flow;
    }
    const double inv = 1.0 / (diag + g_lo * prev_cp);  // sub-diagonal is -g_lo
    cp[k] = -g_hi * inv;
    dp[k] = (rhs + g_lo * prev_dp) * inv;
    prev_cp = cp[k], prev_dp = dp[k];
  }
  d[n - 1] = dp[n - 1];
  for (int k = n - 2; k >= 0; --k) d[k] = dp[k] - cp[k] * d[k + 1];
}
}  // namespace

ShellModel::ShellModel(const ShellMaterial& material, int shells) : m_(material), n_(shells) {
  auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("ShellModel: ") + what);
  };
  require(m_.density > 0, "density must be > 0");
  require(m_.conductivity > 0, "conductivity must be > 0");
  require(m_.heat_capacity > 0, "heat capacity must be > 0");
  require(m_.latent_heat > 0, "latent heat must be > 0");
  require(m_.melting_temperature > 0, "melting temperature must be > 0 K");
  require(m_.r_min > 0 && m_.r_min < 1, "r_min must be in (0, 1)");
  require(shells >= 1 && shells <= kMaxShells, "shells must be in 1..200");
  four_thirds_pi_rho_ = kFourPi / 3 * m_.density;
  // Full shells in units of dr: volume factor, <r^2>, and the conductance factor to the next shell.
  unit_volume_.resize(n_), unit_r2_.resize(n_), unit_g_.resize(n_, 0.0);
  for (int k = 0; k < n_; ++k) unit_volume_[k] = shell_volume_factor(k, k + 1), unit_r2_[k] = mean_r2(k, k + 1);
  for (int k = 0; k + 1 < n_; ++k) unit_g_[k] = 2.0 * (k + 1) * (k + 1) * (k + 1) / (unit_r2_[k + 1] - unit_r2_[k]);
}

void ShellModel::reserve(std::size_t particles) {
  for (auto* v : {&r0_, &radius_, &surface_}) v->reserve(particles);
  left_.reserve(particles);
  temp_.reserve(particles * n_);
}

std::size_t ShellModel::add(double r0, double t0) {
  if (!(r0 > 0)) throw std::invalid_argument("ShellModel::add: radius must be > 0");
  if (!(t0 > 0 && t0 <= m_.melting_temperature))
    throw std::invalid_argument("ShellModel::add: a particle starts solid, 0 < T0 <= Tm");
  r0_.push_back(r0), radius_.push_back(r0), surface_.push_back(t0);
  left_.push_back(n_);
  temp_.insert(temp_.end(), n_, t0);
  return size() - 1;
}

double ShellModel::shell_mass(std::size_t i, int k) const {
  const double dr = r0_[i] / n_, r_in = k * dr, r_out = k == left_[i] - 1 ? radius_[i] : (k + 1) * dr;
  return four_thirds_pi_rho_ * shell_volume_factor(r_in, r_out);
}

double ShellModel::mass(std::size_t i) const {
  const double r = radius_[i];
  return four_thirds_pi_rho_ * r * r * r;
}

double ShellModel::mean_temperature(std::size_t i) const {
  if (left_[i] == 0) return m_.melting_temperature;
  double mt = 0, m = 0;
  for (int k = 0; k < left_[i]; ++k) {
    const double mk = shell_mass(i, k);
    mt += mk * temp_[i * n_ + k], m += mk;
  }
  return mt / m;
}

double ShellModel::centre_temperature(std::size_t i) const {
  const int n = left_[i];
  if (n == 0) return m_.melting_temperature;
  const double* t = &temp_[i * n_];
  if (n == 1) return t[0];
  // The profile is symmetric about r = 0, T = T_c + beta r^2 near the centre: fitted so that its
  // means over shells 0 and 1 are theirs.
  const double dr = r0_[i] / n_;
  const double s0 = mean_r2(0, dr), s1 = mean_r2(dr, n == 2 ? radius_[i] : 2 * dr);
  const double beta = (t[1] - t[0]) / (s1 - s0);
  return t[0] - beta * s0;
}

double ShellModel::enthalpy(std::size_t i, double t_ref) const {
  double h = 0;
  for (int k = 0; k < left_[i]; ++k) h += shell_mass(i, k) * m_.heat_capacity * (temp_[i * n_ + k] - t_ref);
  return h;
}

ShellModel::LumpedSums ShellModel::advance_lumped(std::size_t lo, std::size_t hi, double dt, const double* heat,
                                                  const double* h_conv, const double* t_fluid, double t_fluid_all,
                                                  double* temperature_out, double* convective_out,
                                                  std::uint8_t* rest) {
  const double c = m_.heat_capacity, tm = m_.melting_temperature, k = four_thirds_pi_rho_;
  double* const t = temp_.data();
  double* const surface = surface_.data();
  const double* const radius = radius_.data();
  const std::int32_t* const left = left_.data();
  double convective = 0, sensible = 0;
#pragma omp simd reduction(+ : convective, sensible)
  for (std::size_t i = lo; i < hi; ++i) {
    // advance()'s lumped branch: shell_volume_factor(0, r) = r (r r)
    const double r = radius[i], q_in = heat[i] / dt, tf = t_fluid ? t_fluid[i] : t_fluid_all;
    const double mc0 = k * (r * (r * r)) * c, b = h_conv[i] * kFourPi * r * r;
    const double flow_old = q_in + b * (tf - t[i]);
    const double d0 = dt * flow_old * (1.0 / (mc0 + dt * b));
    const bool solid = left[i] != 0 && t[i] + d0 <= tm;
    const double flux = flow_old - b * d0, t_new = t[i] + d0;
    const double conv = (flux - q_in) * dt;
    rest[i] = !solid;
    t[i] = solid ? t_new : t[i];
    surface[i] = solid ? t_new : surface[i];
    temperature_out[i] = solid ? t_new : temperature_out[i];
    if (convective_out) convective_out[i] = solid ? conv : convective_out[i];
    convective += solid ? conv : 0.0;
    sensible += solid ? mc0 * d0 : 0.0;
  }
  return {convective, sensible};
}

ShellStep ShellModel::advance(std::size_t i, double dt, double q_in, double h_conv, double t_fluid) {
  ShellStep out;
  int n = left_[i];
  if (n == 0) return out;  // already molten; waits for the caller's remove()
  double* t = &temp_[i * n_];
  const double c = m_.heat_capacity, tm = m_.melting_temperature, lat = m_.latent_heat;
  const double dr = r0_[i] / n_;
  double r = radius_[i];

  if (n_ == 1) {  // lumped and still solid after the step (the common case): the same arithmetic
    const double mc0 = four_thirds_pi_rho_ * shell_volume_factor(0.0, r) * c, b = h_conv * kFourPi * r * r;
    const double flow_old = q_in + b * (t_fluid - t[0]);
    const double d0 = dt * flow_old * (1.0 / (mc0 + dt * b));
    if (t[0] + d0 <= tm) {
      const double flux = flow_old - b * d0;
      t[0] += d0;
      surface_[i] = t[0];
      out.convective = (flux - q_in) * dt;
      out.heat_in = flux * dt;
      out.sensible = mc0 * d0;
      out.radius = r;
      return out;
    }
  }

  // Geometry of the shells left: heat capacities and conductances. A conductance is the one that is
  // exact for a profile T = A + B r^2 between the shell means: G = 4 pi k 2 r_f^3 / (<r^2>_k+1 - <r^2>_k)
  // through the face r_f (the symmetric profile near the centre; far from it, the usual k A / distance).
  std::array<double, kMaxShells> mc, g, d, cp, dp;
  const double four_pi_k = kFourPi * m_.conductivity, mc_unit = four_thirds_pi_rho_ * c * dr * dr * dr;
  for (int k = 0; k + 1 < n; ++k) mc[k] = mc_unit * unit_volume_[k], g[k] = four_pi_k * dr * unit_g_[k];
  const double outer_in = (n - 1) * dr;  // the outer shell, [outer_in, r], may be partly melted
  mc[n - 1] = four_thirds_pi_rho_ * shell_volume_factor(outer_in, r) * c;
  if (n >= 2)
    g[n - 2] = four_pi_k * 2 * outer_in * outer_in * outer_in / (mean_r2(outer_in, r) - dr * dr * unit_r2_[n - 2]);
  const double outer_r2_gap = r2_gap_to_outer_face(outer_in, r);  // R^2 - <r^2> of the outer shell
  const bool lumped = n_ == 1;
  // Half-shell conductance from the outer shell's mean to the surface, same rule (infinite when lumped).
  const double a_half = lumped ? 0.0 : four_pi_k * 2 * r * r * r / outer_r2_gap;
  const double r_half = lumped ? 0.0 : 1.0 / a_half;
  const double b = h_conv * kFourPi * r * r;  // W/K

  // 1. Robin: flux into the outer shell = q_in + b (T_f - T_s) with T_s = T_o + flux r_half,
  //    i.e. flux = (q_in + b (T_f - T_o)) / (1 + b r_half), linear in T_o.
  const double b_diag = b / (1 + b * r_half), flow_old = (q_in + b * (t_fluid - t[n - 1])) / (1 + b * r_half);
  solve_changes(n, dt, mc.data(), g.data(), t, b_diag, flow_old, d.data(), cp.data(), dp.data());
  const double flux = flow_old - b_diag * d[n - 1];
  const double t_surface = t[n - 1] + d[n - 1] + flux * r_half;

  if (t_surface <= tm) {
    double sensible = 0;
    for (int k = 0; k < n; ++k) sensible += mc[k] * d[k], t[k] += d[k];
    surface_[i] = t_surface;
    out.convective = (flux - q_in) * dt;
    out.heat_in = flux * dt;
    out.sensible = sensible;
    out.radius = r;
    return out;
  }

  // 2. Melting: the surface is held at Tm for this step (Dirichlet through the half shell; lumped:
  //    the whole particle goes to Tm). The surplus over what the solid takes up melts it.
  out.melting = true;
  if (lumped) {
    d[0] = tm - t[0];
  } else {
    solve_changes(n, dt, mc.data(), g.data(), t, a_half, a_half * (tm - t[n - 1]), d.data(), cp.data(), dp.data());
  }
  double sensible = 0;
  for (int k = 0; k < n; ++k) sensible += mc[k] * d[k], t[k] += d[k];
  const double q_surface = q_in + b * (t_fluid - tm);
  out.convective = b * (t_fluid - tm) * dt;
  out.heat_in = q_surface * dt;
  double surplus = out.heat_in - sensible;  // > 0: the surface would have risen above Tm
  double melted = 0, melt_sensible = 0;
  auto mass_between = [&](double r_in, double r_out) { return four_thirds_pi_rho_ * shell_volume_factor(r_in, r_out); };
  while (surplus > 0 && n > 0) {
    const int o = n - 1;
    const double r_in = o * dr, m_outer = mass_between(r_in, r);
    const double per_kg = lat + c * (tm - t[o]);  // bring to Tm, then melt
    const double dm = surplus / per_kg;
    if (dm >= m_outer * (1 - kSliver)) {  // the whole outer shell; the rest goes on inwards
      melted += m_outer, melt_sensible += m_outer * c * (tm - t[o]);
      surplus -= m_outer * per_kg;
      r = r_in;
      --n;
    } else {
      r = std::cbrt(r_in * r_in * r_in + (m_outer - dm) / four_thirds_pi_rho_);
      melted += dm, melt_sensible += dm * c * (tm - t[o]);
      surplus = 0;
    }
  }
  if (surplus < 0 && n > 0) {  // a sliver melted whole cost slightly more than the surplus: from the next shell
    t[n - 1] += surplus / (mass_between((n - 1) * dr, r) * c);
    sensible += surplus;
    surplus = 0;
  }
  out.sensible = sensible + melt_sensible;
  out.melted_mass = melted;
  out.latent = lat * melted;
  if (n == 0) out.removal_heat = -surplus;  // melted completely with heat to spare: it leaves with the melt

  out.radius = r;
  if (n > 0 && r < m_.r_min * r0_[i]) {  // the rest counts as melt at Tm (header: removal_heat)
    for (int k = 0; k < n; ++k) {
      const double mk = mass_between(k * dr, k == n - 1 ? r : (k + 1) * dr);
      const double to_tm = mk * c * (tm - t[k]);
      out.sensible += to_tm, out.latent += lat * mk, out.melted_mass += mk;
      out.removal_heat += to_tm + lat * mk;
    }
    n = 0;
  }
  if (n == 0) {
    r = 0;
    out.removed = true;
  }
  left_[i] = n;
  radius_[i] = r;
  surface_[i] = tm;
  return out;
}

void ShellModel::permute(const std::vector<std::uint32_t>& order) {
  if (order.size() != size()) throw std::invalid_argument("ShellModel::permute: order must have one entry per particle");
  for (auto* v : {&r0_, &radius_, &surface_}) dem::permute_in_place(*v, 1, order, held_, placed_);
  dem::permute_in_place(temp_, std::size_t(n_), order, held_, placed_);
  dem::permute_in_place(left_, 1, order, held_int_, placed_);
}

std::size_t ShellModel::remove(const std::vector<std::uint8_t>& flags) {
  if (flags.size() != size()) throw std::invalid_argument("ShellModel::remove: flags must have one entry per particle");
  const std::size_t before = size();
  for (auto* v : {&r0_, &radius_, &surface_}) compact(*v, flags, 1);
  compact(temp_, flags, n_);
  compact(left_, flags, 1);
  return before - size();
}

void ShellModel::checkpoint(StateArchive& ar) {
  ar.array("r0", r0_), ar.array("radius", radius_), ar.array("surface", surface_);
  ar.array("left", left_), ar.array("temperature", temp_);
  if (ar.loading() && (radius_.size() != r0_.size() || surface_.size() != r0_.size() || left_.size() != r0_.size() ||
                       temp_.size() != r0_.size() * std::size_t(n_)))
    throw std::runtime_error("checkpoint: the shells do not fit this scene's shell count");
}

}  // namespace meltsim::solver::heat
