#pragma once
// Cell list + Verlet skin: a half list of particle pairs (i < j) closer than r_i + r_j + skin, rebuilt
// only when a particle has moved more than skin / 2. Each pair carries the contact history of its
// interaction (tangential spring, rolling torque), handed over to the new list at a rebuild by the
// particles' ids. Every few rebuilds the particles are re-sorted by cell, so neighbours sit close in
// memory.
#include <meltsim/geometry/types.hpp>
#include <meltsim/solver/dem/particles.hpp>

#include <cstdint>
#include <vector>

namespace meltsim::solver {
class StateArchive;
}

namespace meltsim::solver::dem {

class NeighborList {
 public:
  // `domain`: where particles can be (outside it they are removed before an update).
  NeighborList(const geometry::Aabb& domain, double skin, int history_per_pair, int sort_every = 10);

  // Rebuilds if needed (or if `force`); may re-sort `p`. Returns true when it rebuilt.
  bool update(Particles& p, bool force = false);
  // The same rebuild in steps, for a team of `parts` threads (update() runs them in a row):
  // prepare (one thread: the grid, the history saved, a re-sort, the cells), pairs of particles
  // [lo, hi) into part `part` (every thread its own range, ascending with the part), join (one
  // thread: the list), restore [lo, hi) (every thread: the history of its range's pairs), finish
  // (one thread). The list is the same as update()'s, pair for pair.
  void rebuild_prepare(Particles& p, int parts);
  void rebuild_pairs(const Particles& p, std::size_t lo, std::size_t hi, int part);
  void rebuild_join(const Particles& p);
  void rebuild_restore(const Particles& p, std::size_t lo, std::size_t hi);
  void rebuild_finish(const Particles& p);
  // True when a particle has moved more than skin / 2 since the last build (or the count changed).
  bool stale(const Particles& p) const { return needs_rebuild(p); }
  // The same test split over threads: the largest squared displacement of particles [lo, hi) since
  // the last build, against (skin / 2)^2; and whether the list was built for this particle count.
  double max_displacement2(const Particles& p, std::size_t lo, std::size_t hi) const;
  double rebuild_limit2() const { return 0.25 * skin_ * skin_; }
  bool built_for(const Particles& p) const { return x0_.size() == p.size(); }
  // Removes the flagged particles, keeping the contact history of the others for the next update.
  std::size_t remove(Particles& p, const std::vector<std::uint8_t>& flags);

  // CSR half list: the neighbours of i are j[start[i] .. start[i+1]), all with index > i.
  std::vector<std::uint32_t> start, j;
  std::vector<std::uint32_t> first;  // i of each pair: loops over all pairs need no inner loop per i
  std::vector<double> history;  // history_per_pair values per pair, oriented from i to j
  // Per pair: 0 only if its history is all zero (set here at a rebuild, kept by the SIMD pair
  // loops), so that loop need not touch the history of pairs apart in this and the last step.
  std::vector<std::uint8_t> live;
  // Saves or restores the list as it is (pairs, history, the positions of the last build, the
  // re-sort count, history kept across a removal): a restored run rebuilds when this one would.
  void checkpoint(StateArchive& ar);
  int history_per_pair() const { return stride_; }
  double skin() const { return skin_; }
  std::size_t rebuilds() const { return rebuilds_; }
  std::size_t pairs() const { return j.size(); }

 private:
  bool needs_rebuild(const Particles& p) const;
  void sort_by_cell(Particles& p);
  void save_history(const Particles& p);
  int cell_of(double x, double y, double z) const;

  geometry::Aabb domain_;
  double skin_;
  int stride_;
  int sort_every_;
  std::size_t rebuilds_ = 0;
  double cell_ = 0;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  Particles::Array x0_, y0_, z0_;        // positions at the last build (line-aligned, as the particles)
  std::vector<int> cell_start_, cell_particles_, particle_cell_, fill_;
  std::vector<std::uint32_t> order_;
  // A pair in contact at the last save: its ids (lower, higher) and where its history starts in
  // saved_history_. Sized by the contacts, not the pairs (about 2 in 5 of the list touch).
  struct Saved {
    std::uint32_t lo, hi, offset;
    bool operator<(const Saved& o) const { return lo != o.lo ? lo < o.lo : hi < o.hi; }
  };
  std::vector<std::vector<std::uint32_t>> part_j_;  // rebuild_pairs(): each part's neighbours but the first's
  std::size_t room_ = 0;                            // and the room they keep: the list's capacity at the prepare
  std::vector<std::uint32_t> count_;                // and per particle how many
  int parts_ = 1;                                   // parts of the rebuild under way
  std::vector<Saved> saved_;
  std::vector<double> saved_history_;
  bool saved_pending_ = false;  // history saved by remove(), not yet restored
};

}  // namespace meltsim::solver::dem
