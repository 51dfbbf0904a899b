#include <meltsim/solver/dem/dem_system.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace meltsim::solver::dem {

double rayleigh_time(double radius, double density, double E, double nu) {
  const double G = E / (2 * (1 + nu));
  return std::numbers::pi * radius * std::sqrt(density / G) / (0.1631 * nu + 0.8766);
}

namespace {
double default_skin(const Particles& p, double skin) {
  if (skin > 0) return skin;
  const double r = p.size() ? *std::max_element(p.radius.begin(), p.radius.end()) : 1e-3;
  return 0.5 * r;
}
}  // namespace

DemSystem::DemSystem(Particles particles, Walls walls, const DemSettings& settings)
    : p_(std::move(particles)),
      walls_(std::move(walls)),
      settings_(settings),
      kernel_(make_force_kernel(settings.normal, settings.tangential, settings.rolling)),
      list_(settings.domain, default_skin(p_, settings.skin), kernel_->history()) {
  walls_.attach(p_, kernel_->history(), list_.skin());
  loads_.resize(walls_.size());
  contacts_.reserve(p_.size() * 2);
  p_.pvx = p_.vx, p_.pvy = p_.vy, p_.pvz = p_.vz, p_.pwx = p_.wx, p_.pwy = p_.wy, p_.pwz = p_.wz;
  remove_lost();
  list_.update(p_, true);
  walls_.refresh(p_);
  forces();
}

double DemSystem::kinetic_energy() const {
  double e = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    e += 0.5 * p_.mass[i] * (p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i]);
    e += 0.5 * p_.inertia(i) * (p_.wx[i] * p_.wx[i] + p_.wy[i] * p_.wy[i] + p_.wz[i] * p_.wz[i]);
  }
  return e;
}

void DemSystem::remove_lost() {
  const auto& d = settings_.domain;
  flags_.assign(p_.size(), 0);
  std::size_t n = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const bool out = !(p_.x[i] >= d.lo.x() && p_.x[i] <= d.hi.x() && p_.y[i] >= d.lo.y() && p_.y[i] <= d.hi.y() &&
                       p_.z[i] >= d.lo.z() && p_.z[i] <= d.hi.z());  // NaN counts as out
    flags_[i] = out;
    if (!out) continue;
    lost_mass_ += p_.mass[i], ++n;
    const double v = std::sqrt(p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i]);
    if (!(v <= fastest_lost_.speed)) fastest_lost_ = {p_.id[i], v, time_, Vec3(p_.x[i], p_.y[i], p_.z[i])};
  }
  if (n) lost_ += list_.remove(p_, flags_);
}

void DemSystem::forces() {
  const double g[3] = {settings_.gravity.x(), settings_.gravity.y(), settings_.gravity.z()};
  double power = kernel_->pairs(p_, list_, settings_.particle_particle, settings_.dt, g);
  walls_.contacts(p_, contacts_);
  std::fill(loads_.begin(), loads_.end(), WallLoad{});
  kernel_->walls(p_, contacts_, settings_.particle_wall, settings_.dt, loads_);
  for (const auto& l : loads_) power += l.dissipation;
  dissipated_ += power * settings_.dt;
}

void DemSystem::step() {
  const double dt = settings_.dt, half = 0.5 * dt;
  const std::size_t n = p_.size();
  double* x = p_.x.data();
  double *y = p_.y.data(), *z = p_.z.data();
  const Vec3 g = settings_.gravity;
  double work = 0;
#pragma omp parallel for schedule(static) reduction(+ : work) if (n > kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    const double im = p_.inv_mass[i], ii = p_.inv_inertia[i];
    p_.vx[i] += half * p_.fx[i] * im, p_.vy[i] += half * p_.fy[i] * im, p_.vz[i] += half * p_.fz[i] * im;
    p_.wx[i] += half * p_.tx[i] * ii, p_.wy[i] += half * p_.ty[i] * ii, p_.wz[i] += half * p_.tz[i] * ii;
    // the end-of-step velocity if the force stayed as it is (used for contact damping)
    p_.pvx[i] = p_.vx[i] + half * p_.fx[i] * im, p_.pvy[i] = p_.vy[i] + half * p_.fy[i] * im;
    p_.pvz[i] = p_.vz[i] + half * p_.fz[i] * im;
    p_.pwx[i] = p_.wx[i] + half * p_.tx[i] * ii, p_.pwy[i] = p_.wy[i] + half * p_.ty[i] * ii;
    p_.pwz[i] = p_.wz[i] + half * p_.tz[i] * ii;
    const double dx = dt * p_.vx[i], dy = dt * p_.vy[i], dz = dt * p_.vz[i];
    x[i] += dx, y[i] += dy, z[i] += dz;
    work += p_.mass[i] * (g.x() * dx + g.y() * dy + g.z() * dz);
  }
  gravity_work_ += work;
  if (walls_moving_) walls_.move(dt, loads_);
  // Lost particles are looked for when the list is rebuilt: between rebuilds none moves more than
  // half a skin, and the domain has a margin.
  if (list_.stale(p_)) {
    remove_lost();
    list_.update(p_, true);
    walls_.refresh(p_);
  }
  forces();
  const std::size_t m = p_.size();
#pragma omp parallel for schedule(static) if (m > kParallelMin)
  for (std::size_t i = 0; i < m; ++i) {
    const double im = p_.inv_mass[i], ii = p_.inv_inertia[i];
    p_.vx[i] += half * p_.fx[i] * im, p_.vy[i] += half * p_.fy[i] * im, p_.vz[i] += half * p_.fz[i] * im;
    p_.wx[i] += half * p_.tx[i] * ii, p_.wy[i] += half * p_.ty[i] * ii, p_.wz[i] += half * p_.tz[i] * ii;
  }
  time_ += dt;
  ++steps_;
}

}  // namespace meltsim::solver::dem
