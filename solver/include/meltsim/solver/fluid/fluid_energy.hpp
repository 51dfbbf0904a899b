#pragma once
// The fluid's energy: one temperature per cell for the gas and the melt in it (they share it),
// explicit conduction between cells and to the walls they touch, heat exchanged with the particles
// (convection, computed on the particles' side), melt that arrives at the melting temperature and
// carries its heat when it spills or leaves. The books (J, relative to T_ref): stored = initial +
// walls + particles + drag + melt in - melt out + displaced (the gas a cell gains or loses when particles
// or melt take its room, at the cell's temperature: air at rest is pushed aside, not heated).
#include <meltsim/solver/fluid/grid.hpp>

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

namespace meltsim::solver {
class StateArchive;
}

namespace meltsim::solver::fluid {

struct FluidProperties {
  double gas_density = 0, gas_heat_capacity = 0, gas_conductivity = 0;      // SI
  double melt_density = 0, melt_heat_capacity = 0, melt_conductivity = 0;   // SI
  double melt_temperature = 0;  // K: melt arrives at it
  double gas_viscosity = 0, melt_viscosity = 0;  // Pa s (drag)
};

struct FluidEnergyBooks {
  double walls = 0;       // conducted from the walls into the fluid
  double particles = 0;   // from the particles (convection; negative: the particles took heat)
  double melt_in = 0;     // sensible heat of the melt that formed (c (Tm - T_ref) per kg)
  double melt_out = 0;    // carried out through outlets
  double displaced = 0;   // gas that came or went with the room (see above)
  double drag = 0;        // the particles' kinetic energy the drag took (viscous heating)
};

class FluidEnergy {
 public:
  FluidEnergy(const Grid& grid, const FluidProperties& props, double initial_temperature, double reference_temperature);

  // The room of each cell (m^3: open x void fraction x cell volume) and its melt volume changed:
  // the temperatures stay, the gas that came or went is booked.
  void set_contents(const std::vector<double>& room, const std::vector<double>& melt_volume);
  void add_melt(std::size_t cell, double volume);                      // melt formed, at Tm
  void move_melt(std::size_t from, std::size_t to, double volume);     // spilled, at T_from
  void remove_melt(std::size_t cell, double volume);                   // out through an outlet
  void add_heat(std::size_t cell, double joules);                      // from a particle (none in a closed cell)
  void add_drag_heat(std::size_t cell, double joules);                 // viscous heating by a particle's drag
  bool holds_fluid(std::size_t cell) const { return capacity(cell) > 0; }
  // Conduction over dt between open cells and from walls: `wall_of[c]` the wall of a closed cell
  // (-1: none), `wall_temperature[w]` (NaN: adiabatic), `boundary_wall[face]` the wall beyond each
  // of the grid's six faces (-x, +x, -y, +y, -z, +z; -1: adiabatic). Sub-steps if dt is above the
  // explicit limit of the smallest cell.
  void conduct(double dt, const std::vector<int>& wall_of, const std::vector<double>& wall_temperature,
               const std::array<int, 6>& boundary_wall);

  // Moves heat with the fluid (mode flow): `phi[d][f]` the volume flux (m^3/s, along +d) through
  // each face (Grid::face_index; faces on the grid's sides carry none: a closed domain), carrying
  // the upwind cell's mixture (its melt fraction `alpha`) at that cell's temperature over dt.
  // Explicit upwind and conservative: what leaves one cell enters the other, heat and contents
  // (melt and gas volume) alike, so the stored energy does not change. Stable while no cell loses
  // more than its fluid in one call (the flow's step keeps the outflow below half of it).
  void advect(const std::array<std::vector<double>, 3>& phi, const std::vector<double>& alpha, double dt);

  double temperature(std::size_t cell) const { return T_[cell]; }
  const std::vector<double>& temperature() const { return T_; }
  double heat_capacity(std::size_t c) const { return capacity(c); }  // J/K of the cell's gas and melt
  double stored() const;  // J relative to T_ref
  const FluidEnergyBooks& books() const { return books_; }
  // |stored - initial - sum of the books| / (|initial| + sum of |books| + tiny)
  double balance_error() const;

  // Saves or restores what this carries from one step to the next (checkpoints).
  void checkpoint(StateArchive& ar);

 private:
  double gas(std::size_t c) const { return std::max(0.0, room_[c] - melt_[c]); }  // m^3
  double capacity(std::size_t c) const {  // J/K
    return gas(c) * props_.gas_density * props_.gas_heat_capacity + melt_[c] * props_.melt_density * props_.melt_heat_capacity;
  }
  double conductivity(std::size_t c) const;
  // `volume` of melt (m^3, negative: leaves) with `heat` (J rel. T_ref) comes to cell c; the gas it
  // displaces (or makes room for) is booked at T_c.
  void change_melt(std::size_t c, double volume, double heat);

  Grid grid_;
  FluidProperties props_;
  double t_ref_;
  std::vector<double> T_, room_, melt_, dH_, dMelt_, dRoom_, dOut_;
  // conduct's conductances (W/K) per face to the +x, +y, +z neighbour and per cell to its walls
  // (sum G and sum G T_wall), 1 / capacity, the walls' heat per cell and the next temperatures
  std::array<std::vector<double>, 3> face_G_;
  std::vector<double> wall_G_, wall_GT_, inv_C_, wall_heat_, next_T_;
  double initial_ = 0;
  bool started_ = false;
  FluidEnergyBooks books_;
};

}  // namespace meltsim::solver::fluid
