#pragma once
// The melt/air flow inside a coupled run (physics.fluid.mode = flow): the FlowSolver on the fluid
// system's grid and the per-cell inputs it takes from the walls and the particles at each coupling:
//   - solid cells (less than half open), moving with their part's surface velocity at the cell
//     centre; re-set only when the open fraction changed;
//   - eps, the particles' void fraction;
//   - K_sf = sum of the particles' drag coefficients c_i over the cell volume, and their mean
//     velocity <u_p> (volume-weighted); the particles relax towards their cell's fluid velocity
//     with the same c_i (Particles::drag_rate, fluid_vx/vy/vz);
//   - the melt source (kg formed over the coupling interval, at a constant rate).
// It sub-steps the flow to its stable step within the coupling interval, moves the fluid's heat
// with the flow's volume fluxes (FluidEnergy::advect), and books the momentum that the drag term
// K (<u_p> - u) gave the fluid, to set against the drag impulse the particles received (Newton's
// third law).
#include <meltsim/solver/dem/particles.hpp>
#include <meltsim/solver/fluid/drag.hpp>
#include <meltsim/solver/fluid/flow_solver.hpp>
#include <meltsim/solver/fluid/fluid_energy.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace meltsim::solver {
class StateArchive;
}

namespace meltsim::solver::fluid {

struct FlowStats {
  std::size_t steps = 0;              // flow steps (sub-steps of the couplings)
  std::size_t linear_iterations = 0;  // CG iterations of all solves
  double max_continuity_error = 0;    // worst FlowStepReport::continuity_error
  std::size_t solid_updates = 0;      // times the solid cells changed
  // N s: the momentum the drag term K (<u_p> - u) gave the fluid, summed over the flow steps, and
  // the part of K <u_p> that falls on closed faces (walls, solid cells: no flow there), which the
  // walls take. Newton's third law: particles + fluid + walls = 0 but for the lag of the
  // particles' fluid velocity (that of the last coupling) behind the flow's new one.
  geometry::Vec3 drag_to_fluid = geometry::Vec3::Zero(), drag_to_walls = geometry::Vec3::Zero();
};

class FlowCoupling {
 public:
  // Throws std::invalid_argument for bad settings (FlowSolver's checks).
  FlowCoupling(const Grid& grid, FlowSettings settings);

  // Solid cells (1) and the velocity of the part they belong to (m/s per cell); a cell that turns
  // fluid starts with void fraction eps[c] and no melt.
  void set_solids(const std::vector<std::uint8_t>& solid, const std::vector<geometry::Vec3>& wall_velocity,
                  const std::vector<double>& eps);
  // Sets the flow's void fraction directly (at the start: no change of eps for the projection).
  void set_void_fraction(const std::vector<double>& eps);
  bool solid(std::size_t c) const { return solver_.inputs.solid[c] != 0; }
  // The cell that takes what happens at x (a particle's drag, its melt): the cell holding x (clamped
  // to the grid) or, if that one is solid, the nearest fluid cell (Grid::nearest).
  std::size_t fluid_cell(const geometry::Vec3& x) const;
  // Fluid velocity at the cell centre (mean of its faces), m/s.
  geometry::Vec3 velocity(std::size_t c) const;
  double alpha(std::size_t c) const { return solver_.state.alpha[c]; }

  // Per particle: its drag coefficient c_i (kg/s) from the mixture (the flow's alpha), void
  // fraction `eps` and slip against the fluid velocity of the cells its volume lies in (the divided
  // model's sub-points, equal shares); sets drag_rate = c_i / m_i and the velocity the particle
  // relaxes towards (fluid_vx/vy/vz); resets the particles' drag impulses (drag_j*).
  void particle_drag(dem::Particles& p, const std::vector<double>& eps, const DragModel& drag) const;
  // The flow's drag inputs from the particles: K = sum of the shares of c_i (c_i = drag_rate m) in a
  // cell over its volume, <u_p> the volume-weighted velocity of those shares. With `interval` > 0 (the time since
  // particle_drag) each particle's velocity is its mean under the drag over that interval,
  // u_f - J / (c interval) from its drag impulse J (Particles::drag_j*): the fluid then
  // takes, in its implicit drag term, the momentum the particles gave up, but for the change of
  // its own velocity during its step. With 0: the particles' present velocity.
  void drag_inputs(const dem::Particles& p, double interval);

  // alpha = melt volume / (eps V) with the flow's present eps (0 in solid cells).
  void set_melt(const std::vector<double>& melt_volume);
  // The melt volume per cell, eps alpha V (0 in solid cells), m^3.
  void melt_volume(std::vector<double>& out) const;

  // Advances the flow by dt in sub-steps of at most FlowSolver::max_time_step(): eps goes linearly
  // from the flow's present one to `eps` over the sub-steps, `melt_kg` (per cell, fluid cells only)
  // appears at a constant rate, and `energy` (if given) moves its heat with the fluxes.
  void advance(const std::vector<double>& eps, const std::vector<double>& melt_kg, double dt, FluidEnergy* energy);

  const FlowSolver& solver() const { return solver_; }
  FlowSolver& solver() { return solver_; }
  const FlowStats& stats() const { return stats_; }

  // Saves or restores what this carries from one step to the next (checkpoints).
  void checkpoint(StateArchive& ar);

 private:
  template <class F>
  void for_each_share(const dem::Particles& p, std::size_t i, F&& f) const;  // f(cell) per sub-point

  Grid grid_;
  FlowSolver solver_;
  FlowStats stats_;
  std::vector<double> eps_start_, alpha_start_, weight_;  // per cell, sized once
  std::array<std::vector<double>, 3> phi_;                // face volume fluxes of a sub-step, m^3/s
};

}  // namespace meltsim::solver::fluid
