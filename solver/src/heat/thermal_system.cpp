#include <meltsim/solver/heat/thermal_system.hpp>
#include <meltsim/solver/state_archive.hpp>

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace meltsim::solver::heat {

namespace {
// Without melting the melting temperature is moved out of reach: the shells only conduct.
ShellMaterial material_of(const ThermalSettings& s) {
  ShellMaterial m = s.material;
  if (!s.melting) m.melting_temperature = 1e6;
  return m;
}
}  // namespace

ThermalSystem::ThermalSystem(dem::Particles& p, ThermalSettings settings)
    : p_(p), s_(std::move(settings)), model_(material_of(s_), s_.shells) {
  model_.reserve(p.size());
  t_ref_ = p.size() ? *std::min_element(p.temperature.begin(), p.temperature.end()) : 293.15;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.temperature[i] > model_.material().melting_temperature)
      throw std::invalid_argument("particle " + std::to_string(p.id[i]) + " starts above the melting temperature");
    model_.add(p.radius[i], p.temperature[i]);
    enthalpy0_ += model_.enthalpy(i, t_ref_);
  }
  p_.follow(this);
}

ThermalSystem::~ThermalSystem() { p_.unfollow(this); }

double ThermalSystem::h(const dem::Particles& p, std::size_t i) const {
  if (!s_.convection) return 0.0;
  ConvectionInput in = s_.gas;
  in.diameter = 2 * p.radius[i];
  in.speed = std::sqrt(p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);  // gas at rest
  return s_.convection->h(in);
}

void ThermalSystem::convective_conductances(const dem::Particles& p, std::vector<double>& out) const {
  out.resize(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) out[i] = h(p, i) * 4 * std::numbers::pi * p.radius[i] * p.radius[i];
}

std::size_t ThermalSystem::update(dem::Particles& p, double dt, std::vector<std::uint8_t>& molten,
                                  const FluidExchange& fluid) {
  const std::size_t n = p.size();
  molten.assign(n, 0);
  if (fluid.melted) fluid.melted->assign(n, 0.0);
  if (fluid.convective) fluid.convective->assign(n, 0.0);
  double* const melted_i = fluid.melted ? fluid.melted->data() : nullptr;
  double* const convective_i = fluid.convective ? fluid.convective->data() : nullptr;
  const double* const gas_i = fluid.gas_temperature ? fluid.gas_temperature->data() : nullptr;
  struct alignas(64) Sums {  // a cache line per thread
    double contact = 0, convection = 0, sensible = 0, latent = 0, removal = 0, melted = 0;
    std::size_t count = 0;
  };
  const auto h_of = [&](std::size_t i) { return h(p, i); };
  // one particle, q J of contact heat
  const auto one = [&](std::size_t i, double q, double h, Sums& sum) {
    const ShellStep st = model_.advance(i, dt, q / dt, h, gas_i ? gas_i[i] : s_.gas_temperature);
    sum.contact += q, sum.convection += st.convective, sum.sensible += st.sensible, sum.latent += st.latent;
    sum.removal += st.removal_heat, sum.melted += st.melted_mass;
    if (melted_i) melted_i[i] = st.melted_mass;
    if (convective_i) convective_i[i] = st.convective;
    p.temperature[i] = model_.surface_temperature(i);
    if (st.removed) {
      molten[i] = 1, ++sum.count;
    } else if (st.radius != p.radius[i]) {
      p.set_radius(i, st.radius);  // mass and inertia follow; contacts see the smaller sphere
    }
  };
  // Lumped particles: the common case (staying solid) in one vectorised loop, the rest one by one.
  const bool lumped = model_.shells() == 1;
  if (lumped) heat_.resize(n), h_.resize(n), rest_.resize(n);  // grown only: no allocation per step
  const auto range = [&](std::size_t lo, std::size_t hi, Sums& sum) {
    if (!lumped) {
      for (std::size_t i = lo; i < hi; ++i) {
        const double q = p.heat[i];
        p.heat[i] = 0;
        one(i, q, h_of(i), sum);
      }
      return;
    }
    double contact = 0;
    for (std::size_t i = lo; i < hi; ++i) contact += p.heat[i], heat_[i] = p.heat[i], p.heat[i] = 0;
    for (std::size_t i = lo; i < hi; ++i) h_[i] = h_of(i);
    const auto done = model_.advance_lumped(lo, hi, dt, heat_.data(), h_.data(), gas_i, s_.gas_temperature,
                                            p.temperature.data(), convective_i, rest_.data());
    Sums rest;
    for (std::size_t i = lo; i < hi; ++i)
      if (rest_[i]) one(i, heat_[i], h_[i], rest);
    sum.contact += contact, sum.convection += done.convective + rest.convection;
    sum.sensible += done.sensible + rest.sensible, sum.latent += rest.latent, sum.removal += rest.removal;
    sum.melted += rest.melted, sum.count += rest.count;
  };
  // Per-thread sums added in thread order (reproducible books); one thread runs without a team.
  constexpr int kMaxThreads = 64;
  const int threads = n > 256 ? std::min(omp_get_max_threads(), kMaxThreads) : 1;
  std::array<Sums, kMaxThreads> sums{};
  if (threads == 1) {
    range(0, n, sums[0]);
  } else {
#pragma omp parallel num_threads(threads)
    {
      const std::size_t t = std::size_t(omp_get_thread_num()), nt = std::size_t(omp_get_num_threads());
      range(n * t / nt, n * (t + 1) / nt, sums[t]);
    }
  }
  Sums total;
  for (int k = 0; k < threads; ++k) {
    const Sums& t = sums[std::size_t(k)];
    total.contact += t.contact, total.convection += t.convection, total.sensible += t.sensible;
    total.latent += t.latent, total.removal += t.removal, total.melted += t.melted, total.count += t.count;
  }
  const auto [contact, convection, sensible, latent, removal, melted, count] = total;
  books_.contact_heat += contact, books_.convection += convection, books_.sensible += sensible;
  books_.latent += latent, books_.removal += removal, books_.melted_mass += melted;
  books_.melted_particles += count;
  return count;
}

double ThermalSystem::balance_error(const dem::Particles& p, double heat_from_contacts) const {
  const ShellMaterial& m = model_.material();
  double stored = books_.lost_enthalpy - enthalpy0_ + books_.melted_mass * (m.heat_capacity * (m.melting_temperature - t_ref_) + m.latent_heat);
  for (std::size_t i = 0; i < p.size(); ++i) stored += model_.enthalpy(i, t_ref_) + p.heat[i];
  const double in = heat_from_contacts + books_.convection + books_.removal;
  const double scale = std::abs(heat_from_contacts) + std::abs(books_.convection) + std::abs(books_.removal);
  return scale > 0 ? std::abs(stored - in) / scale : 0.0;
}

double ThermalSystem::mean_temperature() const {
  double mt = 0, mass = 0;
  for (std::size_t i = 0; i < model_.size(); ++i) {
    const double mi = model_.mass(i);
    mt += mi * model_.mean_temperature(i), mass += mi;
  }
  return mass > 0 ? mt / mass : 0.0;
}

double ThermalSystem::max_temperature() const {
  double t = 0;
  for (std::size_t i = 0; i < model_.size(); ++i) t = std::max(t, model_.surface_temperature(i));
  return t;
}

void ThermalSystem::permute(const std::vector<std::uint32_t>& order) { model_.permute(order); }

void ThermalSystem::remove(const std::vector<std::uint8_t>& flags) {
  // Particles leaving the domain take their enthalpy and their pending contact heat with them;
  // those that melted away have none left (ShellModel) and no pending heat (just consumed).
  for (std::size_t i = 0; i < flags.size(); ++i)
    if (flags[i]) books_.lost_enthalpy += model_.enthalpy(i, t_ref_) + p_.heat[i];
  model_.remove(flags);
}

void ThermalSystem::checkpoint(StateArchive& ar) {
  {
    const auto s = ar.scope("shells");
    model_.checkpoint(ar);
  }
  auto& b = books_;
  ar.value("contact_heat", b.contact_heat), ar.value("convection", b.convection), ar.value("sensible", b.sensible);
  ar.value("latent", b.latent), ar.value("removal", b.removal), ar.value("melted_mass", b.melted_mass);
  ar.value("lost_enthalpy", b.lost_enthalpy), ar.value("melted_particles", b.melted_particles);
  ar.value("t_ref", t_ref_), ar.value("enthalpy0", enthalpy0_);
}

}  // namespace meltsim::solver::heat
