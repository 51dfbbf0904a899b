#include <meltsim/solver/dem/dem_system.hpp>
#include <meltsim/solver/dem/spin_barrier.hpp>
#include <meltsim/solver/state_archive.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

#include <omp.h>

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
// A cut between two threads' ranges moved to the nearest whole cache line of the particles' arrays
// (line-aligned, cache_lines.hpp): no line then holds particles of both threads, which would hand
// it back and forth between the cores at every pass that writes them (kick, forces, ghost sums).
std::size_t on_line(std::size_t cut, std::size_t n) {
  constexpr std::size_t kLine = kCacheLine / sizeof(double);
  return std::min(n, (cut + kLine / 2) / kLine * kLine);
}
}  // namespace

DemSystem::DemSystem(Particles particles, Walls walls, const DemSettings& settings)
    : p_(std::move(particles)),
      walls_(std::move(walls)),
      settings_(settings),
      kernel_(make_force_kernel(settings.normal, settings.tangential, settings.rolling, settings.heat.on())),
      list_(settings.domain, default_skin(p_, settings.skin), kernel_->history()) {
  walls_.attach(p_, kernel_->history(), list_.skin());
  loads_.resize(walls_.size());
  for (std::size_t w = 0; w < walls_.size(); ++w) wall_temperature_.push_back(walls_.part(w).temperature);
  p_.pvx = p_.vx, p_.pvy = p_.vy, p_.pvz = p_.vz, p_.pwx = p_.wx, p_.pwy = p_.wy, p_.pwz = p_.wz;
  advance(false, 1);
  initial_kinetic_ = kinetic_energy();
  initial_elastic_ = contact_elastic_energy();
}

double DemSystem::contact_elastic_energy() {
  const bool hooke = std::string(kernel_->name()).rfind("hooke", 0) == 0;
  const auto energy = [&](const MaterialPair& m, double r_eff, double m_eff, double overlap) {
    return hooke ? HookeNormal::elastic_energy(m, r_eff, m_eff, overlap) : HertzNormal::elastic_energy(m, r_eff, m_eff, overlap);
  };
  double e = 0;
  for (std::size_t k = 0; k < list_.j.size(); ++k) {
    const std::size_t i = list_.first[k], j = list_.j[k];
    const double dx = p_.x[i] - p_.x[j], dy = p_.y[i] - p_.y[j], dz = p_.z[i] - p_.z[j];
    const double overlap = p_.radius[i] + p_.radius[j] - std::sqrt(dx * dx + dy * dy + dz * dz);
    if (overlap > 0)
      e += energy(settings_.particle_particle, p_.radius[i] * p_.radius[j] / (p_.radius[i] + p_.radius[j]),
                  p_.mass[i] * p_.mass[j] / (p_.mass[i] + p_.mass[j]), overlap);
  }
  std::vector<WallContact> contacts;
  if (walls_.needs_refresh()) walls_.refresh(p_);
  walls_.begin_step(p_, 1);
  walls_.contacts(p_, 0, p_.size(), 0, contacts);
  for (const auto& c : contacts) e += energy(settings_.particle_wall, p_.radius[c.particle], p_.mass[c.particle], c.overlap);
  return e;
}

double DemSystem::mechanical_residual() const {
  return initial_kinetic_ + initial_elastic_ + gravity_work_ + wall_work_ + drag_work_ - kinetic_energy() -
         removed_kinetic_ - dissipated_;
}

namespace {
double kinetic_energy_of(const Particles& p, std::size_t i) {
  return 0.5 * p.mass[i] * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]) +
         0.5 * p.inertia(i) * (p.wx[i] * p.wx[i] + p.wy[i] * p.wy[i] + p.wz[i] * p.wz[i]);
}
}  // namespace

double DemSystem::kinetic_energy() const {
  double e = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) e += kinetic_energy_of(p_, i);
  return e;
}

void DemSystem::remove_lost() {
  const auto& d = settings_.domain;
  flags_.assign(p_.size(), 0);
  std::size_t n = 0, fast = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const bool out = !(p_.x[i] >= d.lo.x() && p_.x[i] <= d.hi.x() && p_.y[i] >= d.lo.y() && p_.y[i] <= d.hi.y() &&
                       p_.z[i] >= d.lo.z() && p_.z[i] <= d.hi.z());  // NaN counts as out
    flags_[i] = out;
    if (!out) continue;
    lost_mass_ += p_.solid_mass(i), ++n;
    removed_kinetic_ += kinetic_energy_of(p_, i);
    const double v = std::sqrt(p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i]);
    if (!(v <= fastest_lost_.speed)) fastest_lost_ = {p_.id[i], v, time_, Vec3(p_.x[i], p_.y[i], p_.z[i])};
    if (!(v <= kDriftSpeed)) ++fast;  // NaN counts as fast
  }
  if (n) lost_ += list_.remove(p_, flags_), lost_fast_ += fast;
}

void DemSystem::checkpoint(StateArchive& ar) {
  {
    const auto s = ar.scope("particles");
    p_.checkpoint(ar);
  }
  {
    const auto s = ar.scope("walls");
    walls_.checkpoint(ar, p_);
  }
  {
    const auto s = ar.scope("neighbors");
    list_.checkpoint(ar);
  }
  ar.array_of<double>("loads", loads_, 5);
  ar.array("ranges", ranges_), ar.array("ghost_end", ghost_end_);
  std::size_t threads = threads_.size();
  ar.value("threads", threads);
  if (ar.loading() && threads != threads_.size()) {
    threads_.clear();
    threads_.resize(threads);
  }
  ar.value("walls_moving", walls_moving_), ar.value("fluid_forces", fluid_forces_), ar.value("fluid_moving", fluid_moving_);
  walls_.set_moving(walls_moving_);
  ar.value("heat_conduction", settings_.heat.conduction), ar.value("heat_friction", settings_.heat.friction);
  std::vector<double> impulse{drag_impulse_.x(), drag_impulse_.y(), drag_impulse_.z()};
  ar.array("drag_impulse", impulse);
  ar.value("time", time_), ar.value("steps", steps_), ar.value("lost", lost_), ar.value("particle_steps", particle_steps_);
  ar.value("lost_mass", lost_mass_), ar.value("dissipated", dissipated_), ar.value("gravity_work", gravity_work_);
  ar.value("drag_work", drag_work_), ar.value("heat_walls", heat_walls_), ar.value("wall_work", wall_work_);
  ar.value("initial_kinetic", initial_kinetic_), ar.value("removed_kinetic", removed_kinetic_);
  ar.value("initial_elastic", initial_elastic_);
  ar.value("friction_particles", friction_particles_), ar.value("friction_walls", friction_walls_);
  ar.array_of<double>("wall_heat", wall_heat_, 2);
  std::vector<double> lost{double(fastest_lost_.id), fastest_lost_.speed, fastest_lost_.time, fastest_lost_.position.x(),
                           fastest_lost_.position.y(), fastest_lost_.position.z()};
  ar.array("fastest_lost", lost);
  // Checkpoints from before the count: all lost ones fast if the fastest was (the rule they ran by).
  if (!ar.loading() || ar.has("lost_fast")) ar.value("lost_fast", lost_fast_);
  else lost_fast_ = lost.size() == 6 && !(lost[1] <= kDriftSpeed) ? lost_ : 0;
  if (ar.loading()) {
    if (impulse.size() != 3 || lost.size() != 6 || loads_.size() != walls_.size())
      throw std::runtime_error("checkpoint: the DEM books do not fit this scene");
    drag_impulse_ = Vec3(impulse[0], impulse[1], impulse[2]);
    fastest_lost_ = {std::uint32_t(lost[0]), lost[1], lost[2], Vec3(lost[3], lost[4], lost[5])};
  }
}

void DemSystem::balance(int threads) {
  // Cost of particle i: its pairs, more for those in contact now, and a share for the integration
  // and the wall test; times the cost per unit each thread measured since the last balance (walls,
  // cache effects and contact states differ between regions of a bed).
  const std::size_t n = p_.size();
  if (threads == 1) {
    ranges_ = {0, n};
    ghost_end_ = {n};
    return;
  }
  const auto cost = [&](std::size_t i) {
    double c = 6.0;  // the integration passes and the wall test, measured as about 4 pairs
    for (std::uint32_t k = list_.start[i]; k < list_.start[i + 1]; ++k) {
      const std::size_t j = list_.j[k];
      const double dx = p_.x[i] - p_.x[j], dy = p_.y[i] - p_.y[j], dz = p_.z[i] - p_.z[j];
      const double rs = p_.radius[i] + p_.radius[j];
      c += dx * dx + dy * dy + dz * dz < rs * rs ? 4.0 : 1.0;
    }
    return c;
  };
  const bool measured =
      !deterministic_ && ranges_.size() == std::size_t(threads) + 1 && ranges_.back() == n && threads > 1;
  std::vector<double>& w = balance_weight_;
  w.assign(n, 0.0);
  double total = 0;
  for (std::size_t i = 0; i < n; ++i) w[i] = cost(i);
  if (measured) {
    for (int t = 0; t < threads; ++t) {
      double units = 0;
      for (std::size_t i = ranges_[t]; i < ranges_[t + 1]; ++i) units += w[i];
      const double per_unit = threads_[t].busy > 0 && units > 0 ? threads_[t].busy / units : 1.0;
      for (std::size_t i = ranges_[t]; i < ranges_[t + 1]; ++i) w[i] *= per_unit;
    }
  }
  for (auto& ts : threads_) ts.busy = 0;
  for (std::size_t i = 0; i < n; ++i) total += w[i];
  ranges_.assign(std::size_t(threads) + 1, n);
  ranges_[0] = 0;
  double sum = 0;
  int t = 1;
  for (std::size_t i = 0; i < n && t < threads; ++i) {
    sum += w[i];
    while (t < threads && sum >= total * t / threads) ranges_[t++] = i + 1;
  }
  for (int k = 1; k < threads; ++k) ranges_[k] = on_line(ranges_[k], n);
  // How far into the later ranges each thread's ghost forces reach (the half list is sorted).
  ghost_end_.assign(std::size_t(threads), 0);
  for (int t = 0; t < threads; ++t)
    for (std::size_t i = ranges_[t]; i < ranges_[t + 1]; ++i)
      if (list_.start[i + 1] > list_.start[i])
        ghost_end_[t] = std::max<std::size_t>(ghost_end_[t], list_.j[list_.start[i + 1] - 1] + 1);
}

void DemSystem::advance(bool integrate, std::size_t steps) {
  const double step_dt = settings_.dt;
  // The initial forces put no heat in: heat counts from the first step on.
  const ContactHeat heat = integrate ? settings_.heat : ContactHeat{};
  const int threads = team_size();
  // A team that shrinks keeps the states of the threads that leave (their phase times, buffers):
  // a timed team size (TeamChoice) may come back to them at the next call.
  if (threads_.size() < std::size_t(threads)) threads_.resize(threads);
  for (auto& ts : threads_) ts.loads.resize(walls_.size()), ts.wall_heat.assign(walls_.size(), {0.0, 0.0});
  // The ghost buffers are sized at each rebuild; a team that grew since (a run resumed on more
  // threads than it was saved with) has threads without one until then.
  for (int k = 0; k + 1 < threads; ++k)
    if (threads_[k].ghost.size() != 7 * p_.size()) threads_[k].ghost.assign(7 * p_.size(), 0.0);
  wall_heat_.resize(walls_.size(), {0.0, 0.0});
  const bool first_rebuild = !integrate || !list_.built_for(p_);
  if (ranges_.size() != std::size_t(threads) + 1 || ranges_.back() != p_.size()) {
    if (first_rebuild) {  // no list for these particles yet: an even split until the rebuild below
      ranges_.resize(std::size_t(threads) + 1);
      for (int t = 0; t <= threads; ++t) ranges_[t] = on_line(p_.size() * t / threads, p_.size());
      ghost_end_.assign(std::size_t(threads), p_.size());
    } else {
      balance(threads);
    }
  }

  // The walls of the first step (their motion depends only on the last step's loads).
  if (integrate && walls_moving_) walls_.move(step_dt, loads_);
  walls_.begin_step(p_, threads);
  for (auto& ts : threads_) ts.work = ts.drag = 0, ts.power = ContactPower{}, ts.impulse = {0, 0, 0};

  // `steps` steps in one parallel region, two barriers a step (and the one-thread section only
  // when the list is rebuilt). The step's two are a SpinBarrier (spin_barrier.hpp says why not
  // omp's); the rebuild's barriers and singles are omp's, orphaned, so they bind to the calling
  // team (none for one thread).
  SpinBarrier barrier(threads);
  const std::size_t step0 = steps_;
  const auto region = [&] {
    bool sense = false;  // this thread's, for `barrier`
    const auto step_barrier = [&] { barrier.wait(sense); };
    const double dt = step_dt;
    const Vec3 g = weight_acceleration();
    const int t = omp_get_thread_num();
    ThreadState& ts = threads_[t];
    // This thread's particles, for the forces and the kicks alike, so that a particle's forces,
    // position and velocities stay in the cache of the core that uses them; only the pairs across
    // a range boundary read the other core's lines. (Over an even split instead, the particles between the two cuts
    // crossed between the cores twice a step: on the shipped scene's pressed bed 1 -> 2 threads
    // gave 1.31-1.58 that way, 1.45-1.75 this way with the balance below every kRebalanceSteps.)
    // The kick's share is then uneven, but the kick is a few per cent of the step.
    const auto my_range = [&] { return std::pair{ranges_[t], ranges_[t + 1]}; };
    for (std::size_t step = 0; step < steps; ++step) {
      const double t0 = omp_get_wtime();
      if (integrate) {
        // The last step's second half kick (deferred to here: one pass over the arrays less), the
        // first half kick, the drift and the forces reset.
        const auto [lo, hi] = my_range();
        first_kick(lo, hi, step > 0, ts);
        ts.worst = step == 0 && first_rebuild ? 0.0 : list_.max_displacement2(p_, lo, hi);
      }
      const double t1 = omp_get_wtime();
      if (threads > 1) step_barrier();
      // Every thread takes the same decision from the same numbers.
      bool rebuild = step == 0 && first_rebuild;
      if (integrate)
        for (int k = 0; k < threads; ++k) rebuild = rebuild || threads_[k].worst > list_.rebuild_limit2();
      if (rebuild) {
        // Lost particles are looked for when the list is rebuilt: between rebuilds none moves more
        // than half a skin, and the domain has a margin. The pair search and the history hand-over
        // run on every thread, each over an even share of the particles.
#pragma omp single
        {
          remove_lost();
          list_.rebuild_prepare(p_, threads);
        }
        {
          const std::size_t count = p_.size(), from = count * t / threads, to = count * (t + 1) / threads;
          list_.rebuild_pairs(p_, from, to, t);
#pragma omp barrier
#pragma omp single
          list_.rebuild_join(p_);
          list_.rebuild_restore(p_, from, to);
#pragma omp barrier
        }
#pragma omp single
        {
          list_.rebuild_finish(p_);
          walls_.refresh(p_);
          balance(threads);
          if (!integrate) {  // the initial state: forces start from the weight
            for (std::size_t i = 0; i < p_.size(); ++i) {
              p_.fx[i] = p_.mass[i] * g.x(), p_.fy[i] = p_.mass[i] * g.y(), p_.fz[i] = p_.mass[i] * g.z();
              p_.tx[i] = p_.ty[i] = p_.tz[i] = 0;
            }
          }
          for (int k = 0; k + 1 < threads; ++k)
            if (threads_[k].ghost.size() != 7 * p_.size()) threads_[k].ghost.assign(7 * p_.size(), 0.0);
        }
      } else if (walls_.needs_refresh()) {
        // A moving part left its margin (a ring at 3 rpm: every few thousand steps): the walls'
        // lists anew, once every thread has read the same answer.
        if (threads > 1) {
#pragma omp barrier
        }
#pragma omp single
        walls_.refresh(p_);
      }
      if (threads > 1 && integrate && !rebuild && (step0 + step + 1) % kRebalanceSteps == 0) {
        // The ranges anew from the force phases' times since the last balance: between rebuilds
        // (thousands of steps in a pressed bed) the costs drift, and the faster thread waits.
#pragma omp single
        balance(threads);
      }
      // Forces: this thread's pairs and wall contacts, then the ghost parts other threads left for it.
      const std::size_t n = p_.size();
      const auto [lo, hi] = my_range();
      const double busy_from = omp_get_wtime();
      ts.power += kernel_->pairs(p_, list_, settings_.particle_particle, heat, dt, lo, hi,
                                 t + 1 < threads ? ts.ghost.data() : nullptr);
      // The wall contacts of kWallChunk particles at a time: a buffer of fixed size per thread, not
      // one contact per particle of the bed (104 B a granule). The contacts meet the forces in the
      // same order, and the loads add up in it.
      if (ts.contacts.capacity() < kWallChunkContacts) ts.contacts.reserve(kWallChunkContacts);
      const double walls_from = omp_get_wtime();
      std::fill(ts.loads.begin(), ts.loads.end(), WallLoad{});
      for (std::size_t from = lo; from < hi; from += kWallChunk) {
        walls_.contacts(p_, from, std::min(hi, from + kWallChunk), t, ts.contacts);
        ts.power += kernel_->walls(p_, ts.contacts.data(), ts.contacts.size(), settings_.particle_wall, heat,
                                   wall_temperature_.data(), dt, ts.loads.data());
      }
      if (kernel_->heat() && integrate) {
        const double share = heat.friction ? heat.pw_particle_share : 0.0;
        for (std::size_t w = 0; w < ts.loads.size(); ++w)
          ts.wall_heat[w][0] += ts.loads[w].heat * dt, ts.wall_heat[w][1] += share * ts.loads[w].dissipation * dt;
      }
      const double t3 = omp_get_wtime();
      ts.busy += t3 - busy_from;
      if (threads > 1) step_barrier();
      const double t4 = omp_get_wtime();
      // Into my range first the ghost forces that the earlier threads' pairs left (thread k's reach
      // [ranges_[k + 1], ghost_end_[k]); zeroed after use; added in thread order), then the second
      // half kick.
      const auto [klo, khi] = my_range();
      for (int k = 0; k + 1 < threads; ++k) {
        double* gh = threads_[k].ghost.data();
        double* f[7] = {p_.fx.data(), p_.fy.data(), p_.fz.data(), p_.tx.data(),
                        p_.ty.data(), p_.tz.data(), p_.heat.data()};
        const std::size_t from = std::max(klo, ranges_[k + 1]), end = std::min(khi, ghost_end_[k]);
        for (int c = 0; c < (kernel_->heat() ? 7 : 6); ++c)
          for (std::size_t i = from; i < end; ++i) f[c][i] += gh[c * n + i], gh[c * n + i] = 0;
      }
      if (integrate && step + 1 == steps) second_kick(klo, khi, ts);  // else in the next first pass
      // The next step's walls, from this step's loads (complete after the barrier; no thread writes
      // them before the next barrier). The others go on with their kick meanwhile.
      if (t == 0 && integrate) {
        if (step + 1 < steps) {
          if (walls_moving_) {
            sum_loads(threads);
            walls_.move(dt, loads_);
          }
          walls_.begin_step(p_, threads);
        }
        time_ += dt;
        ++steps_;
        particle_steps_ += p_.size();
      }
      const double t5 = omp_get_wtime();
      // The balance weighs the force phase alone: the barrier after it makes the faster thread
      // wait for the slower every step, and balancing forces plus kicks left both phases uneven
      // (in the apparatus the thread with the wall-heavy particles was slower in the forces, the
      // other in the kick: each waited for the other). Apparatus, 2 threads: 65.2 -> 60.0 s.
      ts.phase.kick += t1 - t0, ts.phase.serial += busy_from - t1, ts.phase.forces += t3 - busy_from;
      ts.phase.wait += t4 - t3, ts.phase.finish += t5 - t4, ts.phase.walls += t3 - walls_from;
    }
  };
  const double called = omp_get_wtime();
  if (threads == 1) {
    region();  // without a team: in a team of one each barrier still makes a futex syscall
  } else {
#pragma omp parallel num_threads(threads)
    region();
  }
  if (integrate) {
    team_choice_.record(threads, omp_get_wtime() - called, double(steps) * double(p_.size()));
    steps_by_team_[threads > 1 ? 1 : 0] += steps;
  }

  sum_loads(threads);
  if (!integrate) return;
  // Each thread's sums over the steps (the sum of the powers times the constant step)
  ContactPower power;
  for (const auto& ts : threads_) power += ts.power, gravity_work_ += ts.work, drag_work_ += ts.drag;
  if (fluid_moving_)
    for (const auto& ts : threads_) drag_impulse_ += Vec3(ts.impulse[0], ts.impulse[1], ts.impulse[2]);
  dissipated_ += power.dissipated * step_dt;
  wall_work_ += power.wall_work * step_dt;
  heat_walls_ += power.wall_conduction * step_dt;
  friction_particles_ += power.friction_particles * step_dt;
  friction_walls_ += power.friction_walls * step_dt;
  for (const auto& ts : threads_)
    for (std::size_t w = 0; w < wall_heat_.size(); ++w)
      wall_heat_[w][0] += ts.wall_heat[w][0], wall_heat_[w][1] += ts.wall_heat[w][1];
}

namespace {
// A half kick with the drag implicit towards the fluid velocity uf: from u (the velocity after the
// kick without the drag), v = (u + h r uf) / (1 + h r). Its books: the heat, the drag force's power
// in the fluid's frame over the half step, h m r |v - uf|^2 = m h r keep^2 |u - uf|^2, the drag's
// work on the particle (the impulse I = m (v - u) times v: I . uf less that heat) and the impulse.
// Not the kinetic energy the step removes, 1/2 m (1 - keep^2) |u - uf|^2: a particle held by
// contacts in stiff melt (h r >> 1) gets h F / m from each kick, which the drag then removes, and
// that kinetic energy never was physical: booked as heat it melted granules from nothing (a factor
// 1 + h r / 2 too much; the mechanical energy book found it). The overdamped limit is F^2 / (m r).
struct DragKick {
  double vx, vy, vz, ix, iy, iz, loss, drag;
};
inline DragKick drag_kick(double ux, double uy, double uz, double ufx, double ufy, double ufz, double hr, double keep,
                          double m) {
  DragKick k;
  k.vx = (ux + hr * ufx) * keep, k.vy = (uy + hr * ufy) * keep, k.vz = (uz + hr * ufz) * keep;
  const double wx = ux - ufx, wy = uy - ufy, wz = uz - ufz;
  k.loss = m * hr * keep * keep * (wx * wx + wy * wy + wz * wz);
  k.ix = m * (k.vx - ux), k.iy = m * (k.vy - uy), k.iz = m * (k.vz - uz);
  k.drag = k.ix * ufx + k.iy * ufy + k.iz * ufz - k.loss;
  return k;
}
// The drift, then the forces reset to the weight plus the external force (buoyancy) of the fluid
// paths; returns the work of those forces over the drift.
inline double drift_and_reset(double& x, double& y, double& z, double vx, double vy, double vz, double dt, double m,
                              const Vec3& g, double ex, double ey, double ez, double& fx, double& fy, double& fz,
                              double& tx, double& ty, double& tz) {
  const double dx = dt * vx, dy = dt * vy, dz = dt * vz;
  x += dx, y += dy, z += dz;
  const double Fx = m * g.x() + ex, Fy = m * g.y() + ey, Fz = m * g.z() + ez;
  fx = Fx, fy = Fy, fz = Fz;
  tx = 0, ty = 0, tz = 0;
  return Fx * dx + Fy * dy + Fz * dz;
}
}  // namespace

void DemSystem::first_kick(std::size_t lo, std::size_t hi, bool second, ThreadState& ts) {
  // Locals, not members: GCC would reload them in every iteration (they might alias the arrays).
  const double dt = settings_.dt, half = 0.5 * dt;
  const Vec3 g = weight_acceleration();
  if (second && fluid_forces_) second_kick(lo, hi, ts);  // the drag's books keep the two kicks apart
    double* __restrict x = p_.x.data();
    double *__restrict y = p_.y.data(), *__restrict z = p_.z.data();
    double *__restrict vx = p_.vx.data(), *__restrict vy = p_.vy.data(), *__restrict vz = p_.vz.data();
    double *__restrict wx = p_.wx.data(), *__restrict wy = p_.wy.data(), *__restrict wz = p_.wz.data();
    double *__restrict fx = p_.fx.data(), *__restrict fy = p_.fy.data(), *__restrict fz = p_.fz.data();
    double *__restrict tx = p_.tx.data(), *__restrict ty = p_.ty.data(), *__restrict tz = p_.tz.data();
    double *__restrict pvx = p_.pvx.data(), *__restrict pvy = p_.pvy.data(), *__restrict pvz = p_.pvz.data();
    double *__restrict pwx = p_.pwx.data(), *__restrict pwy = p_.pwy.data(), *__restrict pwz = p_.pwz.data();
    const double *__restrict im = p_.inv_mass.data(), *__restrict ii = p_.inv_inertia.data(),
                              *__restrict ms = p_.mass.data();
    double work = 0, drag = 0;
    if (!fluid_forces_) {
      const double s2 = second ? 1.0 : 0.0;
#pragma omp simd reduction(+ : work)
      for (std::size_t i = lo; i < hi; ++i) {
        const double ax = half * fx[i] * im[i], ay = half * fy[i] * im[i], az = half * fz[i] * im[i];
        const double bx = half * tx[i] * ii[i], by = half * ty[i] * ii[i], bz = half * tz[i] * ii[i];
        // s2 = 1: the last step's second half kick first (1 * a = a: the same numbers as two passes)
        vx[i] = (vx[i] + s2 * ax) + ax, vy[i] = (vy[i] + s2 * ay) + ay, vz[i] = (vz[i] + s2 * az) + az;
        wx[i] = (wx[i] + s2 * bx) + bx, wy[i] = (wy[i] + s2 * by) + by, wz[i] = (wz[i] + s2 * bz) + bz;
        pvx[i] = vx[i] + ax, pvy[i] = vy[i] + ay, pvz[i] = vz[i] + az;
        pwx[i] = wx[i] + bx, pwy[i] = wy[i] + by, pwz[i] = wz[i] + bz;
        const double dx = dt * vx[i], dy = dt * vy[i], dz = dt * vz[i];
        x[i] += dx, y[i] += dy, z[i] += dz;
        work += ms[i] * (g.x() * dx + g.y() * dy + g.z() * dz);
        fx[i] = ms[i] * g.x(), fy[i] = ms[i] * g.y(), fz[i] = ms[i] * g.z();
        tx[i] = 0, ty[i] = 0, tz[i] = 0;
      }
    } else if (fluid_moving_) {
      // A flowing fluid: the drag relaxes towards the fluid velocity u_f of the particle's cell,
      // v = (v + h a + h r u_f) / (1 + h r). Booked: the drag impulse m (v - v_without_drag) (the
      // fluid gets its opposite), the drag work and, as heat, the drag's power in the fluid's frame
      // (drag_kick).
      const double *__restrict rate = p_.drag_rate.data(), *__restrict ex = p_.fext_x.data(),
                               *__restrict ey = p_.fext_y.data(), *__restrict ez = p_.fext_z.data();
      const double *__restrict ufx = p_.fluid_vx.data(), *__restrict ufy = p_.fluid_vy.data(),
                               *__restrict ufz = p_.fluid_vz.data();
      double* __restrict loss = p_.drag_loss.data();
      double *__restrict pjx = p_.drag_jx.data(), *__restrict pjy = p_.drag_jy.data(), *__restrict pjz = p_.drag_jz.data();
      double jx = 0, jy = 0, jz = 0;
#pragma omp simd reduction(+ : work, drag, jx, jy, jz)
      for (std::size_t i = lo; i < hi; ++i) {
        const double ax = half * fx[i] * im[i], ay = half * fy[i] * im[i], az = half * fz[i] * im[i];
        const double bx = half * tx[i] * ii[i], by = half * ty[i] * ii[i], bz = half * tz[i] * ii[i];
        const double hr = half * rate[i], keep = 1.0 / (1.0 + hr);
        const double ux = vx[i] + ax, uy = vy[i] + ay, uz = vz[i] + az;  // without the drag
        const DragKick k = drag_kick(ux, uy, uz, ufx[i], ufy[i], ufz[i], hr, keep, ms[i]);
        vx[i] = k.vx, vy[i] = k.vy, vz[i] = k.vz, loss[i] += k.loss, drag += k.drag;
        pjx[i] += k.ix, pjy[i] += k.iy, pjz[i] += k.iz, jx += k.ix, jy += k.iy, jz += k.iz;
        wx[i] += bx, wy[i] += by, wz[i] += bz;
        pvx[i] = (vx[i] + ax + hr * ufx[i]) * keep, pvy[i] = (vy[i] + ay + hr * ufy[i]) * keep;
        pvz[i] = (vz[i] + az + hr * ufz[i]) * keep;
        pwx[i] = wx[i] + bx, pwy[i] = wy[i] + by, pwz[i] = wz[i] + bz;
        work += drift_and_reset(x[i], y[i], z[i], vx[i], vy[i], vz[i], dt, ms[i], g, ex[i], ey[i], ez[i], fx[i], fy[i],
                                fz[i], tx[i], ty[i], tz[i]);
      }
      ts.impulse[0] += jx, ts.impulse[1] += jy, ts.impulse[2] += jz;
    } else {
      // The same with the fluid: the drag implicit in each half kick, v = (v + h a) / (1 + h r),
      // which holds the terminal velocity a / r exactly however stiff the drag; its power, the
      // heat, is booked (drag_kick). Buoyancy joins the weight.
      const double *__restrict rate = p_.drag_rate.data(), *__restrict ex = p_.fext_x.data(),
                               *__restrict ey = p_.fext_y.data(), *__restrict ez = p_.fext_z.data();
      double* __restrict loss = p_.drag_loss.data();
#pragma omp simd reduction(+ : work, drag)
      for (std::size_t i = lo; i < hi; ++i) {
        const double ax = half * fx[i] * im[i], ay = half * fy[i] * im[i], az = half * fz[i] * im[i];
        const double bx = half * tx[i] * ii[i], by = half * ty[i] * ii[i], bz = half * tz[i] * ii[i];
        const double hr = half * rate[i], keep = 1.0 / (1.0 + hr);
        const double ux = vx[i] + ax, uy = vy[i] + ay, uz = vz[i] + az;  // without the drag
        vx[i] = ux * keep, vy[i] = uy * keep, vz[i] = uz * keep;
        const double taken = ms[i] * hr * keep * keep * (ux * ux + uy * uy + uz * uz);  // as drag_kick's loss
        drag -= taken, loss[i] += taken;
        wx[i] += bx, wy[i] += by, wz[i] += bz;
        pvx[i] = (vx[i] + ax) * keep, pvy[i] = (vy[i] + ay) * keep, pvz[i] = (vz[i] + az) * keep;
        pwx[i] = wx[i] + bx, pwy[i] = wy[i] + by, pwz[i] = wz[i] + bz;
        work += drift_and_reset(x[i], y[i], z[i], vx[i], vy[i], vz[i], dt, ms[i], g, ex[i], ey[i], ez[i], fx[i], fy[i],
                                fz[i], tx[i], ty[i], tz[i]);
      }
    }
  ts.drag += drag;
  ts.work += work;
}

void DemSystem::second_kick(std::size_t lo, std::size_t hi, ThreadState& ts) {
  const double half = 0.5 * settings_.dt;
  // The same rounding as first_kick's fused second half kick, v + s2 * a with a rounded: a run
  // split into more chunks (thermal updates, couplings, outputs) then steps bit for bit alike.
  // Written as v + a, the compiler would fuse it into fma(half f, 1/m, v), rounded once less.
  const double one = settings_.dt > 0 ? 1.0 : 0.0;  // a run-time 1: keeps `a` a rounded product
    double *__restrict vx = p_.vx.data(), *__restrict vy = p_.vy.data(), *__restrict vz = p_.vz.data();
    double *__restrict wx = p_.wx.data(), *__restrict wy = p_.wy.data(), *__restrict wz = p_.wz.data();
    const double *__restrict fx = p_.fx.data(), *__restrict fy = p_.fy.data(), *__restrict fz = p_.fz.data();
    const double *__restrict tx = p_.tx.data(), *__restrict ty = p_.ty.data(), *__restrict tz = p_.tz.data();
    const double *__restrict im = p_.inv_mass.data(), *__restrict ii = p_.inv_inertia.data();
    if (!fluid_forces_) {
#pragma omp simd
      for (std::size_t i = lo; i < hi; ++i) {
        const double ax = half * fx[i] * im[i], ay = half * fy[i] * im[i], az = half * fz[i] * im[i];
        const double bx = half * tx[i] * ii[i], by = half * ty[i] * ii[i], bz = half * tz[i] * ii[i];
        vx[i] = vx[i] + one * ax, vy[i] = vy[i] + one * ay, vz[i] = vz[i] + one * az;
        wx[i] = wx[i] + one * bx, wy[i] = wy[i] + one * by, wz[i] = wz[i] + one * bz;
      }
    } else if (fluid_moving_) {
      const double *__restrict rate = p_.drag_rate.data(), *__restrict ms = p_.mass.data();
      const double *__restrict ufx = p_.fluid_vx.data(), *__restrict ufy = p_.fluid_vy.data(),
                               *__restrict ufz = p_.fluid_vz.data();
      double* __restrict loss = p_.drag_loss.data();
      double *__restrict pjx = p_.drag_jx.data(), *__restrict pjy = p_.drag_jy.data(), *__restrict pjz = p_.drag_jz.data();
      double drag = 0, jx = 0, jy = 0, jz = 0;
#pragma omp simd reduction(+ : drag, jx, jy, jz)
      for (std::size_t i = lo; i < hi; ++i) {
        const double hr = half * rate[i], keep = 1.0 / (1.0 + hr);
        const double ux = vx[i] + one * (half * fx[i] * im[i]), uy = vy[i] + one * (half * fy[i] * im[i]),
                     uz = vz[i] + one * (half * fz[i] * im[i]);
        const DragKick k = drag_kick(ux, uy, uz, ufx[i], ufy[i], ufz[i], hr, keep, ms[i]);
        vx[i] = k.vx, vy[i] = k.vy, vz[i] = k.vz, loss[i] += k.loss, drag += k.drag;
        pjx[i] += k.ix, pjy[i] += k.iy, pjz[i] += k.iz, jx += k.ix, jy += k.iy, jz += k.iz;
        wx[i] += half * tx[i] * ii[i], wy[i] += half * ty[i] * ii[i], wz[i] += half * tz[i] * ii[i];
      }
      ts.drag += drag;
      ts.impulse[0] += jx, ts.impulse[1] += jy, ts.impulse[2] += jz;
    } else {
      const double *__restrict rate = p_.drag_rate.data(), *__restrict ms = p_.mass.data();
      double* __restrict loss = p_.drag_loss.data();
      double drag = 0;
#pragma omp simd reduction(+ : drag)
      for (std::size_t i = lo; i < hi; ++i) {
        const double hr = half * rate[i], keep = 1.0 / (1.0 + hr);
        const double ux = vx[i] + one * (half * fx[i] * im[i]), uy = vy[i] + one * (half * fy[i] * im[i]),
                     uz = vz[i] + one * (half * fz[i] * im[i]);
        vx[i] = ux * keep, vy[i] = uy * keep, vz[i] = uz * keep;
        const double taken = ms[i] * hr * keep * keep * (ux * ux + uy * uy + uz * uz);  // as drag_kick's loss
        drag -= taken, loss[i] += taken;
        wx[i] += half * tx[i] * ii[i], wy[i] += half * ty[i] * ii[i], wz[i] += half * tz[i] * ii[i];
      }
      ts.drag += drag;
    }
}

void DemSystem::sum_loads(int threads) {
  std::fill(loads_.begin(), loads_.end(), WallLoad{});
  for (int k = 0; k < threads; ++k)  // not the threads left out of a smaller team: their loads are old
    for (std::size_t w = 0; w < loads_.size(); ++w) {
      const auto& ts = threads_[k];
      loads_[w].fx += ts.loads[w].fx, loads_[w].fy += ts.loads[w].fy, loads_[w].fz += ts.loads[w].fz;
      loads_[w].dissipation += ts.loads[w].dissipation, loads_[w].heat += ts.loads[w].heat;
    }
}

int DemSystem::team_size() {
  const int most = omp_get_max_threads();
  const std::size_t n = p_.size();
  if (n > kParallelMin) return most;
  // A deterministic run keeps the fixed rule: a timed choice would differ from run to run.
  if (n < kTeamTrialMin || deterministic_) return 1;
  return team_choice_.choose(most);
}

void DemSystem::step() { advance(true, 1); }

void DemSystem::run(std::size_t steps) {
  if (steps > 0) advance(true, steps);
}

std::vector<DemSystem::PhaseTimes> DemSystem::phase_times() const {
  std::vector<PhaseTimes> out(threads_.size());
  for (std::size_t t = 0; t < threads_.size(); ++t) out[t] = threads_[t].phase;
  return out;
}

std::size_t DemSystem::remove(const std::vector<std::uint8_t>& flags) {
  if (std::none_of(flags.begin(), flags.end(), [](std::uint8_t f) { return f != 0; })) return 0;
  for (std::size_t i = 0; i < p_.size(); ++i)
    if (flags[i]) removed_kinetic_ += kinetic_energy_of(p_, i);
  return list_.remove(p_, flags);  // the next step rebuilds the list
}

}  // namespace meltsim::solver::dem
