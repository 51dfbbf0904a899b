#include <meltsim/solver/fluid/fluid_system.hpp>
#include <meltsim/solver/state_archive.hpp>
#include <meltsim/solver/fluid/swept_cells.hpp>
#include <meltsim/solver/fluid/void_fraction.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace meltsim::solver::fluid {

using geometry::Vec3;

namespace {
std::array<Vec3, 8> corners(const geometry::Aabb& b) {
  std::array<Vec3, 8> c;
  for (int k = 0; k < 8; ++k)
    c[k] = Vec3(k & 1 ? b.hi.x() : b.lo.x(), k & 2 ? b.hi.y() : b.lo.y(), k & 4 ? b.hi.z() : b.lo.z());
  return c;
}
}  // namespace

FluidSystem::FluidSystem(FluidSettings settings, std::vector<FluidSolid> solids)
    : settings_(std::move(settings)), solids_(std::move(solids)),
      melt_(settings_.grid, settings_.properties.melt_density, settings_.gravity),
      energy_(settings_.grid, settings_.properties, settings_.initial_temperature, settings_.reference_temperature),
      drag_(make_drag_model(settings_.drag)) {
  const Grid& g = settings_.grid;
  open_.assign(g.cells(), 1.0f);
  eps_.assign(g.cells(), 1.0);
  outlet_.assign(g.cells(), 0);
  wall_of_.assign(g.cells(), -1);
  placed_.resize(solids_.size());
  for (const auto& s : solids_) wall_temperature_.push_back(s.temperature);
  // A plane at (or inside) a face of the grid is the wall beyond that face.
  for (std::size_t w = 0; w < solids_.size(); ++w) {
    const auto& s = solids_[w];
    if (s.axis < 0) continue;
    const int n[3] = {g.nx, g.ny, g.nz};
    const double lo = g.origin[s.axis], hi = lo + n[s.axis] * g.h, tol = 1e-9 * g.h;
    if (s.sign > 0 && s.position >= lo - tol) boundary_wall_[2 * s.axis] = int(w);
    if (s.sign < 0 && s.position <= hi + tol) boundary_wall_[2 * s.axis + 1] = int(w);
  }
  // A turning part changes only the cells by its surface's radii (for a ring, by its grooves).
  swept_.resize(solids_.size());
  for (std::size_t w = 0; w < solids_.size(); ++w) {
    auto& s = solids_[w];
    if (s.mesh && s.motion && s.motion->kind() == dem::RigidMotion::Kind::rotate)
      swept_[w] = swept_cells(g, std::max(1, settings_.subsamples), *s.mesh, s.motion->origin(), s.motion->axis());
    s.mesh = nullptr;  // not kept: the caller's
  }
  update_open_fraction(true);
  if (settings_.mode == "flow") {
    const auto& fp = settings_.properties;
    FlowSettings fs;
    fs.fluid = {fp.melt_density, fp.melt_viscosity, fp.gas_density, fp.gas_viscosity, settings_.surface_tension};
    fs.gravity = settings_.gravity;  // the grid's sides are walls at rest (a closed domain)
    fs.air_takes_net_source = true;   // the melt expands (rho_l < rho_s): the air makes room
    flow_ = std::make_unique<FlowCoupling>(g, fs);
    flow_open_.assign(g.cells(), 1.0f);
    flow_solid_.assign(g.cells(), 0);
    wall_velocity_.assign(g.cells(), Vec3::Zero());
    pending_kg_.assign(g.cells(), 0.0);
    flow_melt_.assign(g.cells(), 0.0);
  } else if (settings_.mode != "static") {
    throw std::invalid_argument("physics.fluid.mode: unknown mode '" + settings_.mode + "' (static, flow)");
  }
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const Vec3 c = g.center(i, j, k);
        const auto in = [&](const geometry::Aabb& b) { return (c.array() >= b.lo.array()).all() && (c.array() <= b.hi.array()).all(); };
        for (const auto& o : settings_.outlets) outlet_[g.index(i, j, k)] |= in(o);
        for (const auto& m : settings_.initial_melt)
          if (in(m.box)) melt_.set_initial(g.index(i, j, k), m.alpha * open_[g.index(i, j, k)] * g.cell_volume());
      }
}

int FluidSystem::solid_at(const Vec3& x) const {
  for (std::size_t w = 0; w < solids_.size(); ++w) {
    const auto& s = solids_[w];
    if (s.axis >= 0) {
      if (s.sign * (x[s.axis] - s.position) < 0) return int(w);
      continue;
    }
    const Vec3 b = s.motion ? s.motion->to_body(x) : x;
    if ((b.array() < s.body_box.lo.array()).any() || (b.array() > s.body_box.hi.array()).any()) continue;
    if (s.query->inside(b)) return int(w);
  }
  return -1;
}

BuriedIn find_buried(const std::vector<FluidSolid>& solids, const Vec3& x, double r) {
  for (std::size_t w = 0; w < solids.size(); ++w) {
    const auto& s = solids[w];
    double depth = 0;
    if (s.axis >= 0) {
      depth = -s.sign * (x[s.axis] - s.position);
    } else {
      const Vec3 b = s.motion ? s.motion->to_body(x) : x;
      // deeper than r inside: r inside the part's bounds too
      if ((b.array() < s.body_box.lo.array() + r).any() || (b.array() > s.body_box.hi.array() - r).any()) continue;
      if (!s.query->inside(b)) continue;
      depth = -s.query->signed_distance(b);
    }
    if (depth > r) return {int(w), s.wall, depth};
  }
  return {};
}

bool FluidSystem::Region::covers(const Vec3& lo, double h, std::size_t cell) const {
  if (swept) return (*swept)[cell];
  if (!cylinder) return (lo.array() <= box.hi.array()).all() && ((lo.array() + h) >= box.lo.array()).all();
  const Vec3 d = lo + Vec3::Constant(0.5 * h) - origin;
  const double t = d.dot(axis), half = 0.8660254037844386 * h;  // the cell's half diagonal
  return t >= t0 - half && t <= t1 + half && (d - t * axis).norm() <= radius + half;
}

bool FluidSystem::update_open_fraction(bool all) {
  const Grid& g = settings_.grid;
  // The cells to recompute: all, or those a moved part covers now or covered before.
  std::vector<Region>& regions = regions_;
  regions.clear();
  placed_angle_.resize(solids_.size(), 0.0);
  for (std::size_t s = 0; s < solids_.size(); ++s) {
    const auto& solid = solids_[s];
    if (solid.axis >= 0) continue;  // planes do not move
    if (!all && (!solid.motion || !solid.motion->moving())) continue;
    const auto body = corners(solid.body_box);
    std::array<Vec3, 8> now = body;
    for (auto& c : now) c = solid.motion ? solid.motion->to_world(c) : c;
    Region region;
    if (solid.motion && solid.motion->kind() == dem::RigidMotion::Kind::rotate) {
      // a rotating part stays inside the cylinder its body bounds sweep: only the rim moves by R dphi
      region.cylinder = true;
      if (!swept_[s].empty()) region.swept = &swept_[s];
      region.origin = solid.motion->origin(), region.axis = solid.motion->axis().normalized();
      region.t0 = 1e300, region.t1 = -1e300;
      for (const auto& c : body) {
        const Vec3 d = c - region.origin;
        const double t = d.dot(region.axis);
        region.t0 = std::min(region.t0, t), region.t1 = std::max(region.t1, t);
        region.radius = std::max(region.radius, (d - t * region.axis).norm());
      }
      const double moved = std::abs(solid.motion->angle() - placed_angle_[s]) * region.radius;
      if (!all && moved < 0.25 * g.h) continue;  // a quarter cell: the open fraction barely changes
      placed_angle_[s] = solid.motion->angle();
    } else {
      double moved = 0;
      for (int k = 0; k < 8; ++k) moved = std::max(moved, (now[k] - placed_[s][k]).norm());
      if (!all && moved < 0.25 * g.h) continue;
      for (int k = 0; k < 8; ++k) region.box.expand(now[k]);
      if (!all)
        for (int k = 0; k < 8; ++k) region.box.expand(placed_[s][k]);
    }
    placed_[s] = now;
    regions.push_back(region);
  }
  if (!all && regions.empty()) return false;
  ++mask_updates_;
  const int n = std::max(1, settings_.subsamples);
  const double step = g.h / n;
#pragma omp parallel for schedule(dynamic, 4)
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const Vec3 lo = g.origin + g.h * Vec3(i, j, k);
        if (!all) {
          bool touched = false;
          for (const auto& r : regions) touched = touched || r.covers(lo, g.h, g.index(i, j, k));
          if (!touched) continue;
        }
        int open = 0, first = -1;
        for (int c = 0; c < n; ++c)
          for (int b = 0; b < n; ++b)
            for (int a = 0; a < n; ++a) {
              const int w = solid_at(lo + step * Vec3(a + 0.5, b + 0.5, c + 0.5));
              open += w < 0;
              if (first < 0) first = w;
            }
        open_[g.index(i, j, k)] = float(open) / float(n * n * n);
        wall_of_[g.index(i, j, k)] = first;
      }
  return true;
}

void FluidSystem::couple(const dem::Particles& p, double dt) {
  if (flow_) return couple_flow(p, dt);
  const Grid& g = settings_.grid;
  update_open_fraction(false);
  DividedVoidFraction::solid_volume(p, g, solid_volume_);
  DividedVoidFraction::void_fraction(solid_volume_, open_, g, eps_);
  room_.resize(g.cells());
  for (std::size_t c = 0; c < room_.size(); ++c) room_[c] = open_[c] * eps_[c] * g.cell_volume();
  energy_.set_contents(room_, melt_.volume());
  melt_.settle(open_, eps_, outlet_);
  for (const auto& t : melt_.transfers())  // the spilled melt carries its heat
    if (t.to == MeltField::kOut) energy_.remove_melt(t.from, t.volume);
    else energy_.move_melt(t.from, t.to, t.volume);
  if (dt > 0) energy_.conduct(dt, wall_of_, wall_temperature_, boundary_wall_);
}

void FluidSystem::settle_melt(const std::vector<float>& open, const std::vector<double>& eps, bool rehome) {
  const Grid& g = settings_.grid;
  const double v = g.cell_volume();
  room_.resize(open.size());
  for (std::size_t c = 0; c < room_.size(); ++c) room_[c] = open[c] * eps[c] * v;
  energy_.set_contents(room_, melt_.volume());
  if (rehome)
    for (std::size_t c = 0; c < room_.size(); ++c) {
      const double m = melt_.volume()[c];
      if (open[c] > 0 || m <= 0) continue;
      const auto [i, j, k] = g.ijk(c);
      const std::size_t to = flow_->fluid_cell(g.center(i, j, k));
      if (to == c) continue;  // no fluid cell near: the spill below tries
      energy_.move_melt(c, to, m);
      melt_.move(c, to, m);
    }
  melt_.settle(open, eps, outlet_, &open_);  // through partly open cells too
  for (const auto& t : melt_.transfers())  // the spilled melt carries its heat
    if (t.to == MeltField::kOut) energy_.remove_melt(t.from, t.volume);
    else energy_.move_melt(t.from, t.to, t.volume);
}

// Mode flow. The melt field keeps the books (melt volume per cell, melted in, out); the flow moves
// the melt between couplings. Cells less than half open are the flow's solid cells.
void FluidSystem::couple_flow(const dem::Particles& p, double dt) {
  const Grid& g = settings_.grid;
  const bool moved = update_open_fraction(false) || !flow_started_;
  DividedVoidFraction::solid_volume(p, g, solid_volume_);
  DividedVoidFraction::void_fraction(solid_volume_, open_, g, eps_);
  if (!flow_started_) flow_->set_void_fraction(eps_);  // the particles are there from the start
  if (moved) {
    for (int k = 0; k < g.nz; ++k)
      for (int j = 0; j < g.ny; ++j)
        for (int i = 0; i < g.nx; ++i) {
          const std::size_t c = g.index(i, j, k);
          const bool solid = open_[c] < 0.5f;
          flow_solid_[c] = solid, flow_open_[c] = solid ? 0.0f : 1.0f;
          const int w = wall_of_[c];
          const dem::RigidMotion* m = solid && w >= 0 ? solids_[std::size_t(w)].motion : nullptr;
          wall_velocity_[c] = m ? m->velocity_at(g.center(i, j, k)) : Vec3::Zero();
        }
    flow_->set_solids(flow_solid_, wall_velocity_, eps_);
    // Melt in cells that turned solid is pushed to connected cells with room (the flow's present
    // eps); the melt formed since the last coupling joins the flow's alpha at once.
    settle_melt(flow_open_, flow_->solver().inputs.eps, true);
    flow_->set_melt(melt_.volume());
    std::fill(pending_kg_.begin(), pending_kg_.end(), 0.0);
  }
  flow_started_ = true;
  if (dt > 0) {
    flow_->drag_inputs(p, dt);
    flow_->advance(eps_, pending_kg_, dt, &energy_);
    std::fill(pending_kg_.begin(), pending_kg_.end(), 0.0);
    flow_->melt_volume(flow_melt_);
    melt_.assign(flow_melt_);
  }
  // A cell fuller than its room by the solver's tolerance spills (alpha stays in [0, 1]); outlets drain.
  settle_melt(flow_open_, flow_->solver().inputs.eps);
  flow_->set_melt(melt_.volume());
  if (dt > 0) energy_.conduct(dt, wall_of_, wall_temperature_, boundary_wall_);
}

std::size_t FluidSystem::cell_at(const Vec3& x) const {
  const Grid& g = settings_.grid;
  const auto cell = [&](double v, double lo, int n) { return std::clamp(int(std::floor((v - lo) / g.h)), 0, n - 1); };
  return g.index(cell(x.x(), g.origin.x(), g.nx), cell(x.y(), g.origin.y(), g.ny), cell(x.z(), g.origin.z(), g.nz));
}

std::size_t FluidSystem::fluid_cell_near(const Vec3& x) const {
  const auto [i, j, k] = settings_.grid.ijk(cell_at(x));
  return settings_.grid.nearest(i, j, k, [&](std::size_t c) { return energy_.holds_fluid(c); });
}

void FluidSystem::add_melt(const Vec3& where, double kg) {
  // A granule pressed into a wall part melts where its centre's cell is closed: its melt goes to
  // the nearest cell with fluid, as its heat does (add_heat).
  const std::size_t c = flow_ ? flow_->fluid_cell(where) : fluid_cell_near(where);
  if (flow_) pending_kg_[c] += kg;  // the flow's melt source at the next coupling
  melt_.add(c, kg);
  energy_.add_melt(c, kg / settings_.properties.melt_density);
}

void FluidSystem::add_heat(const Vec3& where, double joules) {
  const std::size_t c = fluid_cell_near(where);
  if (!energy_.holds_fluid(c))
    throw std::runtime_error("a particle exchanges heat with the gas, but no fluid cell is open (particle at " +
                             std::to_string(where.x()) + ", " + std::to_string(where.y()) + ", " +
                             std::to_string(where.z()) + " m)");
  energy_.add_heat(c, joules);
}

void FluidSystem::particle_forces(dem::Particles& p) {
  const auto& fp = settings_.properties;
  const Vec3 g = settings_.gravity;
  if (flow_) {
    for (std::size_t i = 0; i < p.size(); ++i) drag_heat_into_particle(p, i);
    flow_->particle_drag(p, eps_, *drag_);
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double a = std::clamp(flow_->alpha(flow_->fluid_cell(Vec3(p.x[i], p.y[i], p.z[i]))), 0.0, 1.0);
      const double rho = a * fp.melt_density + (1 - a) * fp.gas_density, d = 2 * p.radius[i];
      const double buoyancy = -rho * std::numbers::pi / 6 * d * d * d;
      p.fext_x[i] = buoyancy * g.x(), p.fext_y[i] = buoyancy * g.y(), p.fext_z[i] = buoyancy * g.z();
    }
    return;
  }
  for (std::size_t i = 0; i < p.size(); ++i) {
    drag_heat_into_particle(p, i);
    const std::size_t c = cell_at(Vec3(p.x[i], p.y[i], p.z[i]));
    const double a = melt_.alpha(c);
    const double rho = a * fp.melt_density + (1 - a) * fp.gas_density;
    const double mu = a * fp.melt_viscosity + (1 - a) * fp.gas_viscosity;
    const double d = 2 * p.radius[i];
    const double slip = std::sqrt(p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
    p.drag_rate[i] = drag_->coefficient({eps_[c], rho, mu, d, slip}) * p.inv_mass[i];
    const double buoyancy = -rho * std::numbers::pi / 6 * d * d * d;
    p.fext_x[i] = buoyancy * g.x(), p.fext_y[i] = buoyancy * g.y(), p.fext_z[i] = buoyancy * g.z();
  }
}

void FluidSystem::drag_heat_into_particle(dem::Particles& p, std::size_t i) {
  if (p.drag_loss[i] > 0) p.heat[i] += p.drag_loss[i], drag_heat_particles_ += p.drag_loss[i];
  p.drag_loss[i] = 0;
}

void FluidSystem::collect_drag_heat(dem::Particles& p, std::size_t i) {
  // the kinetic energy the drag took since the last collection heats the fluid around the particle
  if (p.drag_loss[i] > 0) energy_.add_drag_heat(fluid_cell_near(Vec3(p.x[i], p.y[i], p.z[i])), p.drag_loss[i]);
  p.drag_loss[i] = 0;
}

double FluidSystem::temperature_at(const Vec3& where) const { return energy_.temperature(fluid_cell_near(where)); }

void FluidSystem::exchange_temperatures(const dem::Particles& p, const std::vector<double>& conductance_dt,
                                        std::vector<double>& gas_temperature) {
  const std::size_t cells = settings_.grid.cells();
  exchange_g_.assign(cells, 0.0), exchange_gt_.assign(cells, 0.0);
  exchange_cell_.resize(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::size_t c = fluid_cell_near(Vec3(p.x[i], p.y[i], p.z[i]));
    exchange_cell_[i] = c;
    exchange_g_[c] += conductance_dt[i], exchange_gt_[c] += conductance_dt[i] * p.temperature[i];
  }
  gas_temperature.resize(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::size_t c = exchange_cell_[i];
    const double C = energy_.heat_capacity(c), T = energy_.temperature(c);
    gas_temperature[i] = C + exchange_g_[c] > 0 ? (C * T + exchange_gt_[c]) / (C + exchange_g_[c]) : T;
  }
}

std::size_t FluidSystem::open_cells() const {
  return std::size_t(std::count_if(open_.begin(), open_.end(), [](float f) { return f >= 0.5f; }));
}

double FluidSystem::open_volume() const {
  double v = 0;
  for (float f : open_) v += f;
  return v * settings_.grid.cell_volume();
}

void FluidSystem::checkpoint(StateArchive& ar) {
  ar.array("open", open_), ar.array("solid_volume", solid_volume_), ar.array("eps", eps_);
  ar.array("wall_of", wall_of_);
  ar.array_of<double>("placed", placed_, 24);
  ar.array("placed_angle", placed_angle_);
  ar.value("mask_updates", mask_updates_);
  ar.value("drag_heat_particles", drag_heat_particles_);
  {
    const auto s = ar.scope("melt");
    melt_.checkpoint(ar);
  }
  {
    const auto s = ar.scope("energy");
    energy_.checkpoint(ar);
  }
  bool flow = flow_ != nullptr;
  ar.value("flow", flow);
  if (flow != (flow_ != nullptr)) throw std::runtime_error("checkpoint: the fluid mode differs from the scene's");
  if (!flow_) return;
  const auto s = ar.scope("flow");
  ar.array("open", flow_open_), ar.array("solid", flow_solid_);
  ar.array_of<double>("wall_velocity", wall_velocity_, 3);
  ar.array("pending_kg", pending_kg_), ar.array("melt", flow_melt_);
  ar.value("started", flow_started_);
  flow_->checkpoint(ar);
}

}  // namespace meltsim::solver::fluid
