#pragma once
// The melt on the fluid grid: the melt volume of every cell (the conserved quantity; alpha_melt =
// volume / room, Eqs. 10-14) and its books. Melt arrives where particles melt (Eq. 15's source) and
// leaves through outlet cells. Without a flow solve (physics.fluid.mode = static) melt stays where
// it forms; a cell that has more melt than room (particles moved in, or it kept melting) spills the
// surplus into the lowest cells it is connected to that have room: a pool filling from the bottom.
#include <meltsim/solver/fluid/grid.hpp>

#include <cstdint>
#include <vector>

namespace meltsim::solver {
class StateArchive;
}

namespace meltsim::solver::fluid {

class MeltField {
 public:
  // `open_fraction`: per cell, the part not inside walls; `outlet`: per cell, 1 where melt leaves;
  // `down`: the direction of gravity (zero: surplus spreads to the nearest cells instead).
  MeltField(const Grid& grid, double melt_density, const geometry::Vec3& down);

  // Melt (kg) formed in cell c.
  void add(std::size_t cell, double kg);
  // Sets melt volume directly (initial melt boxes): counted as melt that was there at the start.
  void set_initial(std::size_t cell, double volume);
  // The melt volume of every cell as the flow moved it (mode flow; no change to the books: the
  // flow conserves the melt).
  void assign(const std::vector<double>& volume) { volume_ = volume; }
  // Moves melt from one cell to another (mode flow: out of a cell that turned solid).
  void move(std::size_t from, std::size_t to, double volume) {
    volume_[from] -= volume, volume_[to] += volume, moved_ += volume * density_;
  }
  // Room per cell (m^3): open fraction x void fraction x cell volume. Spills surplus, then removes
  // what reached an outlet. Throws std::runtime_error when the fluid domain has no room left.
  // `through` (optional, mode flow): the melt may also run through cells with through[c] > 0 that
  // have no room of their own (partly open cells the flow counts as solid).
  void settle(const std::vector<float>& open_fraction, const std::vector<double>& eps,
              const std::vector<std::uint8_t>& outlet, const std::vector<float>* through = nullptr);

  const std::vector<double>& volume() const { return volume_; }  // m^3 per cell
  double alpha(std::size_t cell) const { return room_[cell] > 0 ? volume_[cell] / room_[cell] : 0.0; }
  double total_volume() const;                 // m^3 in the grid
  double mass() const { return total_volume() * density_; }  // kg in the grid
  double melted_in() const { return melted_in_; }    // kg added by melting so far
  double initial() const { return initial_ * density_; }  // kg there at the start
  double out() const { return out_; }                // kg that left through outlets (and out_of_reach())
  // kg that formed in a pocket cut off from the fluid domain (a granule that got under a wall, a
  // gap the walls close) and overflowed it: counted as out, it leaves the books as through an outlet.
  double out_of_reach() const { return out_of_reach_; }
  // kg moved from one cell to another so far (spilled, pushed out by particles or walls): the
  // melt's transport in mode static.
  double moved() const { return moved_; }
  // |initial + melted - in the grid - out| / max(initial + melted, tiny): the melt book.
  double balance_error() const;
  double max_alpha() const;
  // What the last settle() moved: `volume` m^3 from cell `from` to cell `to` (kOut: out through the
  // outlet `from`), in order, so the fluid's energy can move the melt's heat with it.
  static constexpr std::uint32_t kOut = 0xffffffffu;
  struct Transfer {
    std::uint32_t from, to;
    double volume;
  };
  const std::vector<Transfer>& transfers() const { return transfers_; }

  // Saves or restores what this carries from one step to the next (checkpoints).
  void checkpoint(StateArchive& ar);

 private:
  void spill(std::size_t from, double surplus, const std::vector<std::uint8_t>& outlet, const std::vector<float>* through);

  Grid grid_;
  double density_;
  geometry::Vec3 down_;
  std::vector<double> volume_, room_;
  double melted_in_ = 0, initial_ = 0, out_ = 0, out_of_reach_ = 0, moved_ = 0;
  // The spill's search, kept between calls (no allocation per step): visit stamps and a heap.
  std::vector<std::uint32_t> stamp_;
  std::uint32_t visit_ = 0;
  struct Entry {
    double height;
    std::uint32_t order, cell;
  };
  std::vector<Entry> heap_;
  std::vector<Transfer> transfers_;
};

}  // namespace meltsim::solver::fluid
