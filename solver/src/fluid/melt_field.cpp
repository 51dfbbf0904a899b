#include <meltsim/solver/fluid/melt_field.hpp>
#include <meltsim/solver/state_archive.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace meltsim::solver::fluid {

MeltField::MeltField(const Grid& grid, double melt_density, const geometry::Vec3& down)
    : grid_(grid), density_(melt_density), down_(down.norm() > 0 ? geometry::Vec3(down.normalized()) : geometry::Vec3::Zero()) {
  if (!(melt_density > 0)) throw std::invalid_argument("melt density must be > 0");
  volume_.assign(grid.cells(), 0.0);
  room_.assign(grid.cells(), 0.0);
  stamp_.assign(grid.cells(), 0);
}

void MeltField::add(std::size_t cell, double kg) {
  volume_[cell] += kg / density_;
  melted_in_ += kg;
}

void MeltField::set_initial(std::size_t cell, double volume) {
  initial_ += volume - volume_[cell];
  volume_[cell] = volume;
}

double MeltField::total_volume() const {
  double v = 0;
  for (double x : volume_) v += x;
  return v;
}

double MeltField::balance_error() const {
  const double in = initial() + melted_in_;
  return std::abs(in - mass() - out_) / std::max(in, 1e-300);
}

double MeltField::max_alpha() const {
  double a = 0;
  for (std::size_t c = 0; c < volume_.size(); ++c) a = std::max(a, alpha(c));
  return a;
}

void MeltField::settle(const std::vector<float>& open_fraction, const std::vector<double>& eps,
                       const std::vector<std::uint8_t>& outlet, const std::vector<float>* through) {
  const double vc = grid_.cell_volume();
  transfers_.clear();
  for (std::size_t c = 0; c < room_.size(); ++c) room_[c] = open_fraction[c] * eps[c] * vc;
  for (std::size_t c = 0; c < volume_.size(); ++c) {
    const double surplus = volume_[c] - room_[c];
    // a relative tolerance: round-off of the room must not start a spill
    if (surplus > 1e-12 * vc && !outlet[c]) {
      volume_[c] = room_[c];
      spill(c, surplus, outlet, through);
    }
  }
  for (std::size_t c = 0; c < volume_.size(); ++c)
    if (outlet[c] && volume_[c] > 0) {
      transfers_.push_back({std::uint32_t(c), kOut, volume_[c]});
      out_ += volume_[c] * density_, volume_[c] = 0;
    }
}

// The surplus runs down from `from` (steepest descent through open cells) to a low point, then
// fills the cells connected to it lowest first (a priority flood: when a basin is full the level
// reaches its rim and the melt runs over into the next one); an outlet cell takes all that reaches it.
void MeltField::spill(std::size_t from, double surplus, const std::vector<std::uint8_t>& outlet,
                      const std::vector<float>* through) {
  if (++visit_ == 0) std::fill(stamp_.begin(), stamp_.end(), 0), visit_ = 1;
  heap_.clear();
  std::uint32_t order = 0;
  const auto coords = [&](std::size_t c) {
    return std::array<int, 3>{int(c % grid_.nx), int(c / grid_.nx % grid_.ny), int(c / (std::size_t(grid_.nx) * grid_.ny))};
  };
  // height against gravity; without gravity all cells are level and the search order decides (nearest first)
  const auto height = [&](std::size_t c) {
    const auto [i, j, k] = coords(c);
    return -down_.dot(grid_.center(i, j, k));
  };
  const auto passable = [&](std::size_t c) { return room_[c] > 0 || outlet[c] || (through && (*through)[c] > 0); };
  const auto for_neighbours = [&](std::size_t c, auto&& f) {
    const auto [i, j, k] = coords(c);
    const int d[6][3] = {{0, 0, -1}, {-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, 1}};
    for (const auto& e : d) {
      const int a = i + e[0], b = j + e[1], z = k + e[2];
      if (a < 0 || b < 0 || z < 0 || a >= grid_.nx || b >= grid_.ny || z >= grid_.nz) continue;
      const std::size_t n = grid_.index(a, b, z);
      if (passable(n)) f(n);
    }
  };
  std::size_t low = from;
  for (bool moved = true; moved && !outlet[low];) {
    moved = false;
    std::size_t best = low;
    for_neighbours(low, [&](std::size_t n) {
      if (height(n) < height(best) - 1e-12 * grid_.h) best = n;
    });
    if (best != low) low = best, moved = true;
  }
  const auto later = [](const Entry& a, const Entry& b) {
    return a.height != b.height ? a.height > b.height : a.order > b.order;
  };
  const auto push = [&](std::size_t c) {
    if (stamp_[c] == visit_) return;
    stamp_[c] = visit_;
    heap_.push_back({height(c), order++, std::uint32_t(c)});
    std::push_heap(heap_.begin(), heap_.end(), later);
  };
  stamp_[from] = visit_;  // the source is full already
  if (low == from)
    for_neighbours(from, push);
  else
    push(low);
  double reached = room_[from];  // the room of the region the melt can reach
  while (surplus > 0 && !heap_.empty()) {
    std::pop_heap(heap_.begin(), heap_.end(), later);
    const std::size_t c = heap_.back().cell;
    heap_.pop_back();
    reached += room_[c];
    if (outlet[c]) {
      volume_[c] += surplus;  // drained by settle()
      transfers_.push_back({std::uint32_t(from), std::uint32_t(c), surplus});
      moved_ += surplus * density_;
      return;
    }
    const double free = room_[c] - volume_[c];
    if (free > 0) {
      const double put = std::min(free, surplus);
      volume_[c] += put;
      surplus -= put;
      moved_ += put * density_;
      transfers_.push_back({std::uint32_t(from), std::uint32_t(c), put});
    }
    for_neighbours(c, push);
  }
  if (surplus <= 0) return;
  // A pocket (less room than a hundredth of the domain's): its overflow leaves the domain, as it
  // would through the gap that cut it off. The domain itself full: stop.
  double total = 0;
  for (double r : room_) total += r;
  if (reached < 0.01 * total) {
    transfers_.push_back({std::uint32_t(from), kOut, surplus});
    out_ += surplus * density_, out_of_reach_ += surplus * density_;
    return;
  }
  volume_[from] += surplus;  // keep the books before stopping the run
  throw std::runtime_error("the fluid domain has no room left for the melt (alpha_melt would exceed 1)");
}

void MeltField::checkpoint(StateArchive& ar) {
  ar.array("volume", volume_), ar.array("room", room_);
  ar.value("melted_in", melted_in_), ar.value("initial", initial_), ar.value("out", out_);
  ar.value("out_of_reach", out_of_reach_), ar.value("moved", moved_);
  if (ar.loading() && volume_.size() != grid_.cells()) throw std::runtime_error("checkpoint: the melt field has another grid");
}

}  // namespace meltsim::solver::fluid
