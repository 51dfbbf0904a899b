#include <meltsim/solver/dem/neighbor_list.hpp>
#include <meltsim/solver/state_archive.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace meltsim::solver::dem {

namespace {
// Room for twice n: the pair count moves up and down from rebuild to rebuild, and a bed settling
// under load still gains pairs after its last growth. A quarter to spare was not enough: a stirred
// bed that last grew while still compacting reached a new maximum later (NoAllocation test).
template <class V>
void reserve_for(V& v, std::size_t n) {
  if (v.capacity() < n) v.reserve(2 * n);
}
}  // namespace

NeighborList::NeighborList(const geometry::Aabb& domain, double skin, int history_per_pair, int sort_every)
    : domain_(domain), skin_(skin), stride_(history_per_pair), sort_every_(sort_every) {
  if (!(skin > 0)) throw std::invalid_argument("neighbour skin must be > 0");
}

void NeighborList::checkpoint(StateArchive& ar) {
  ar.array("start", start), ar.array("j", j), ar.array("first", first), ar.array("history", history);
  ar.array("live", live);
  ar.array("x0", x0_), ar.array("y0", y0_), ar.array("z0", z0_);
  ar.value("rebuilds", rebuilds_);
  // saved: per contact its key (lower id << 32 | higher id) and offset, as 64-bit numbers
  std::vector<std::uint64_t> saved;
  if (!ar.loading())
    for (const Saved& s : saved_) saved.push_back(std::uint64_t(s.lo) << 32 | s.hi), saved.push_back(s.offset);
  ar.array("saved", saved);
  if (ar.loading()) {
    if (saved.size() % 2) throw std::runtime_error("checkpoint: neighbour list saved history does not fit its type");
    saved_.clear();
    for (std::size_t k = 0; k < saved.size(); k += 2)
      saved_.push_back({std::uint32_t(saved[k] >> 32), std::uint32_t(saved[k]), std::uint32_t(saved[k + 1])});
  }
  ar.array("saved_history", saved_history_);
  ar.value("saved_pending", saved_pending_);
}

int NeighborList::cell_of(double x, double y, double z) const {
  auto idx = [&](double v, double lo, int n) { return std::clamp(int((v - lo) / cell_), 0, n - 1); };
  return (idx(z, domain_.lo.z(), nz_) * ny_ + idx(y, domain_.lo.y(), ny_)) * nx_ + idx(x, domain_.lo.x(), nx_);
}

double NeighborList::max_displacement2(const Particles& p, std::size_t lo, std::size_t hi) const {
  const double *x = p.x.data(), *y = p.y.data(), *z = p.z.data();
  const double *x0 = x0_.data(), *y0 = y0_.data(), *z0 = z0_.data();
  double worst = 0;  // a max over all particles vectorises; an early exit would not
#pragma omp simd reduction(max : worst)
  for (std::size_t i = lo; i < hi; ++i) {
    const double dx = x[i] - x0[i], dy = y[i] - y0[i], dz = z[i] - z0[i];
    worst = std::max(worst, dx * dx + dy * dy + dz * dz);
  }
  return worst;
}

bool NeighborList::needs_rebuild(const Particles& p) const {
  if (!built_for(p)) return true;
  return max_displacement2(p, 0, p.size()) > rebuild_limit2();
}

bool NeighborList::update(Particles& p, bool force) {
  if (!force && !needs_rebuild(p)) return false;
  rebuild_prepare(p, 1);
  rebuild_pairs(p, 0, p.size(), 0);
  rebuild_join(p);
  rebuild_restore(p, 0, p.size());
  rebuild_finish(p);
  return true;
}

void NeighborList::rebuild_prepare(Particles& p, int parts) {
  const double r_max = p.size() ? *std::max_element(p.radius.begin(), p.radius.end()) : skin_;
  cell_ = 2 * r_max + skin_;
  const geometry::Vec3 ext = domain_.size();
  nx_ = std::max(1, int(ext.x() / cell_)), ny_ = std::max(1, int(ext.y() / cell_)), nz_ = std::max(1, int(ext.z() / cell_));
  // Cells at least `cell_` wide: stretch them to fill the domain exactly.
  cell_ = std::max({ext.x() / nx_, ext.y() / ny_, ext.z() / nz_, cell_});
  nx_ = std::max(1, int(std::ceil(ext.x() / cell_))), ny_ = std::max(1, int(std::ceil(ext.y() / cell_)));
  nz_ = std::max(1, int(std::ceil(ext.z() / cell_)));
  if (!saved_pending_) save_history(p);
  saved_pending_ = false;
  room_ = j.capacity();
  if (sort_every_ > 0 && rebuilds_ % sort_every_ == 0) sort_by_cell(p);
  // the cells: particles by cell (CSR)
  const std::size_t n = p.size();
  const int cells = nx_ * ny_ * nz_;
  cell_start_.assign(cells + 1, 0);
  particle_cell_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    particle_cell_[i] = cell_of(p.x[i], p.y[i], p.z[i]);
    ++cell_start_[particle_cell_[i] + 1];
  }
  std::partial_sum(cell_start_.begin(), cell_start_.end(), cell_start_.begin());
  cell_particles_.resize(n);
  fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) cell_particles_[fill_[particle_cell_[i]]++] = int(i);
  parts_ = std::max(1, parts);
  if (part_j_.size() < std::size_t(parts_)) part_j_.resize(std::size_t(parts_));
  count_.resize(n);
}

void NeighborList::rebuild_pairs(const Particles& p, std::size_t lo, std::size_t hi, int part) {
  // Part 0 goes straight into the list (the old one is no longer read: its history was saved),
  // the others into buffers of their own, appended at the join.
  auto& out = part == 0 ? j : part_j_[std::size_t(part)];
  out.clear();
  // Room for the whole list, not this part's share: the parts move with the thread balance.
  if (out.capacity() < room_) out.reserve(room_);
  for (std::size_t i = lo; i < hi; ++i) {
    const std::size_t from = out.size();
    const int c = particle_cell_[i];
    const int cx = c % nx_, cy = (c / nx_) % ny_, cz = c / (nx_ * ny_);
    for (int kz = std::max(0, cz - 1); kz <= std::min(nz_ - 1, cz + 1); ++kz)
      for (int ky = std::max(0, cy - 1); ky <= std::min(ny_ - 1, cy + 1); ++ky)
        for (int kx = std::max(0, cx - 1); kx <= std::min(nx_ - 1, cx + 1); ++kx) {
          const int nc = (kz * ny_ + ky) * nx_ + kx;
          for (int s = cell_start_[nc]; s < cell_start_[nc + 1]; ++s) {
            const auto k = std::size_t(cell_particles_[s]);
            if (k <= i) continue;
            const double dx = p.x[i] - p.x[k], dy = p.y[i] - p.y[k], dz = p.z[i] - p.z[k];
            const double cut = p.radius[i] + p.radius[k] + skin_;
            if (dx * dx + dy * dy + dz * dz < cut * cut) out.push_back(std::uint32_t(k));
          }
        }
    // Neighbours in index order: the force loop then walks memory forwards.
    std::sort(out.begin() + std::ptrdiff_t(from), out.end());
    count_[i] = std::uint32_t(out.size() - from);
  }
}

void NeighborList::rebuild_join(const Particles& p) {
  const std::size_t n = p.size();
  start.resize(n + 1);
  start[0] = 0;
  for (std::size_t i = 0; i < n; ++i) start[i + 1] = start[i] + count_[i];
  const std::size_t pairs = start[n];
  reserve_for(j, pairs);
  for (int t = 1; t < parts_; ++t) j.insert(j.end(), part_j_[t].begin(), part_j_[t].end());  // ascending ranges
  reserve_for(first, pairs);
  first.resize(pairs);
  reserve_for(history, pairs * std::size_t(stride_));
  reserve_for(live, pairs);
  history.resize(pairs * std::size_t(stride_));
  live.resize(pairs);
}

void NeighborList::rebuild_restore(const Particles& p, std::size_t lo, std::size_t hi) {
  for (std::size_t i = lo; i < hi; ++i) std::fill(first.begin() + start[i], first.begin() + start[i + 1], std::uint32_t(i));
  std::fill(history.begin() + std::ptrdiff_t(start[lo]) * stride_, history.begin() + std::ptrdiff_t(start[hi]) * stride_, 0.0);
  std::fill(live.begin() + start[lo], live.begin() + start[hi], std::uint8_t(0));
  if (saved_.empty()) return;
  for (std::size_t i = lo; i < hi; ++i)
    for (std::uint32_t k = start[i]; k < start[i + 1]; ++k) {
      const std::uint32_t a = p.id[i], b = p.id[j[k]];
      const Saved key{std::min(a, b), std::max(a, b), 0};
      auto it = std::lower_bound(saved_.begin(), saved_.end(), key);
      if (it == saved_.end() || it->lo != key.lo || it->hi != key.hi) continue;
      const double sign = a < b ? 1.0 : -1.0;
      for (int s = 0; s < stride_; ++s) history[std::size_t(k) * stride_ + s] = sign * saved_history_[it->offset + s];
      live[k] = 1;
    }
}

void NeighborList::rebuild_finish(const Particles& p) {
  x0_ = p.x, y0_ = p.y, z0_ = p.z;
  ++rebuilds_;
}

std::size_t NeighborList::remove(Particles& p, const std::vector<std::uint8_t>& flags) {
  if (!saved_pending_) save_history(p);  // by id, so it survives the renumbering
  saved_pending_ = true;
  x0_.clear();  // forces the next update to rebuild
  return p.remove(flags);
}

void NeighborList::sort_by_cell(Particles& p) {
  // A counting sort by cell (stable: within a cell the particles keep their order); std::stable_sort
  // would allocate its buffer at every re-sort.
  // The cells in order of the bed's longest extent first: the threads take consecutive ranges of
  // particles, so each range is then a slab across the bed's long side and few pairs cross from
  // one to the next. (In z-first order the shipped scene's bed, 13 mm high and 47 mm long, is cut
  // across its three cell layers: a third of the first thread's pairs reached into the second's.)
  const std::size_t n = p.size();
  const int cells = nx_ * ny_ * nz_;
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (std::size_t i = 0; i < n; ++i) {
    const double c[3] = {p.x[i], p.y[i], p.z[i]};
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], c[a]), hi[a] = std::max(hi[a], c[a]);
  }
  int axes[3] = {2, 1, 0};  // slowest to fastest
  const auto longer = [&](int a, int b) { return hi[a] - lo[a] > hi[b] - lo[b]; };
  for (int k = 1; k < 3; ++k)  // an insertion sort of three, stable (std::stable_sort may allocate)
    for (int m = k; m > 0 && longer(axes[m], axes[m - 1]); --m) std::swap(axes[m], axes[m - 1]);
  const int counts[3] = {nx_, ny_, nz_};
  const auto key = [&](std::size_t i) {
    const int c = cell_of(p.x[i], p.y[i], p.z[i]);
    const int at[3] = {c % nx_, (c / nx_) % ny_, c / (nx_ * ny_)};
    return (at[axes[0]] * counts[axes[1]] + at[axes[1]]) * counts[axes[2]] + at[axes[2]];
  };
  particle_cell_.resize(n);
  cell_start_.assign(cells + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++cell_start_[(particle_cell_[i] = key(i)) + 1];
  std::partial_sum(cell_start_.begin(), cell_start_.end(), cell_start_.begin());
  fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
  order_.resize(n);
  for (std::size_t i = 0; i < n; ++i) order_[std::size_t(fill_[particle_cell_[i]]++)] = std::uint32_t(i);
  p.permute(order_);
}

void NeighborList::save_history(const Particles& p) {
  saved_.clear();
  saved_history_.clear();
  if (stride_ == 0 || start.size() != p.size() + 1) return;
  const auto in_contact = [&](std::uint32_t k) {
    const double* h = &history[std::size_t(k) * stride_];
    return !std::all_of(h, h + stride_, [](double v) { return v == 0; });
  };
  // Room for twice the contacts (counted first), grown as the lists are: for those in contact only,
  // not for every pair of the list.
  std::size_t contacts = 0;
  for (std::uint32_t k = 0; k < start[p.size()]; ++k) contacts += in_contact(k);
  reserve_for(saved_, contacts);
  reserve_for(saved_history_, contacts * std::size_t(stride_));
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::uint32_t k = start[i]; k < start[i + 1]; ++k) {
      if (!in_contact(k)) continue;
      const std::uint32_t a = p.id[i], b = p.id[j[k]];
      const double sign = a < b ? 1.0 : -1.0;  // stored oriented from the lower id to the higher
      saved_.push_back({std::min(a, b), std::max(a, b), std::uint32_t(saved_history_.size())});
      const double* h = &history[std::size_t(k) * stride_];
      for (int s = 0; s < stride_; ++s) saved_history_.push_back(sign * h[s]);
    }
  std::sort(saved_.begin(), saved_.end());
}

}  // namespace meltsim::solver::dem
