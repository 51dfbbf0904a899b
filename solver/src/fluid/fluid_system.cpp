#include <meltsim/solver/fluid/fluid_system.hpp>
#include <meltsim/solver/fluid/void_fraction.hpp>

#include <algorithm>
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
      melt_(settings_.grid, settings_.melt_density, settings_.gravity) {
  const Grid& g = settings_.grid;
  open_.assign(g.cells(), 1.0f);
  eps_.assign(g.cells(), 1.0);
  outlet_.assign(g.cells(), 0);
  placed_.resize(solids_.size());
  update_open_fraction(true);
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

bool FluidSystem::solid_at(const Vec3& x) const {
  for (const auto& s : solids_) {
    if (s.axis >= 0) {
      if (s.sign * (x[s.axis] - s.position) < 0) return true;
      continue;
    }
    const Vec3 b = s.motion ? s.motion->to_body(x) : x;
    if ((b.array() < s.body_box.lo.array()).any() || (b.array() > s.body_box.hi.array()).any()) continue;
    if (s.query->inside(b)) return true;
  }
  return false;
}

void FluidSystem::update_open_fraction(bool all) {
  const Grid& g = settings_.grid;
  // The cells to recompute: all, or those a moved part covers now or covered before.
  std::vector<geometry::Aabb>& regions = regions_;
  regions.clear();
  for (std::size_t s = 0; s < solids_.size(); ++s) {
    const auto& solid = solids_[s];
    if (solid.axis >= 0 || !solid.motion || !solid.motion->moving()) {
      if (!all) continue;
    }
    if (solid.axis >= 0) continue;
    std::array<Vec3, 8> now = corners(solid.body_box);
    for (auto& c : now) c = solid.motion ? solid.motion->to_world(c) : c;
    double moved = 0;
    for (int k = 0; k < 8; ++k) moved = std::max(moved, (now[k] - placed_[s][k]).norm());
    if (!all && moved < 0.25 * g.h) continue;  // a quarter cell: the open fraction barely changes
    geometry::Aabb region;
    for (int k = 0; k < 8; ++k) region.expand(now[k]);
    if (!all)
      for (int k = 0; k < 8; ++k) region.expand(placed_[s][k]);
    placed_[s] = now;
    regions.push_back(region);
  }
  if (!all && regions.empty()) return;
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
          for (const auto& r : regions)
            touched = touched || ((lo.array() <= r.hi.array()).all() && ((lo.array() + g.h) >= r.lo.array()).all());
          if (!touched) continue;
        }
        int open = 0;
        for (int c = 0; c < n; ++c)
          for (int b = 0; b < n; ++b)
            for (int a = 0; a < n; ++a) open += !solid_at(lo + step * Vec3(a + 0.5, b + 0.5, c + 0.5));
        open_[g.index(i, j, k)] = float(open) / float(n * n * n);
      }
}

void FluidSystem::couple(const dem::Particles& p) {
  update_open_fraction(false);
  DividedVoidFraction::solid_volume(p, settings_.grid, solid_volume_);
  DividedVoidFraction::void_fraction(solid_volume_, open_, settings_.grid, eps_);
  melt_.settle(open_, eps_, outlet_);
}

void FluidSystem::add_melt(const Vec3& where, double kg) {
  const Grid& g = settings_.grid;
  const auto cell = [&](double x, double lo, int n) { return std::clamp(int(std::floor((x - lo) / g.h)), 0, n - 1); };
  melt_.add(g.index(cell(where.x(), g.origin.x(), g.nx), cell(where.y(), g.origin.y(), g.ny),
                    cell(where.z(), g.origin.z(), g.nz)),
            kg);
}

std::size_t FluidSystem::open_cells() const {
  return std::size_t(std::count_if(open_.begin(), open_.end(), [](float f) { return f >= 0.5f; }));
}

double FluidSystem::open_volume() const {
  double v = 0;
  for (float f : open_) v += f;
  return v * settings_.grid.cell_volume();
}

}  // namespace meltsim::solver::fluid
