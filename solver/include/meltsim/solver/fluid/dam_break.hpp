#pragma once
// The dam-break case of Martin & Moyce (1952) on the flow solver, for a benchmark against their
// experiment (shared/reference/benchmarks.md) and against OpenFOAM's interFoam: a water column a
// wide and 2a high at the left wall of a tank, released at t = 0; quasi-2D (one cell thick, slip
// front and back). Returns the surge front on the floor over time.
#include <meltsim/solver/fluid/flow_solver.hpp>

#include <span>
#include <vector>

namespace meltsim::solver::fluid {

struct DamBreakSettings {
  double column_width = 0.05715;               // a, m (Martin & Moyce's 2.25 in column), 2a high
  double tank_width = 0.4, tank_height = 0.2;  // m
  double cell = 2.5e-3;                        // m
  double end_tau = 3.0;                        // last sample, in tau = t sqrt(2 g / a)
  double sample_tau = 0.1;                     // sampling interval in tau; 0: after every step
  // water and air as in OpenFOAM's damBreak tutorial
  FlowProperties fluid{1000, 1e-3, 1, 1.48e-5, 0.07};
  double gravity = 9.81;
  VofSettings vof;
  double courant = 0.5;
  MomentumAdvection advection = MomentumAdvection::tvd;
  // Water needs no static/dynamic pressure split (it is for viscous melt: the front is the same to
  // 0.1 %), and 1e-8 is the class of interFoam's p_rgh tolerance (1e-7); FlowSettings' defaults
  // (split, 1e-12) take ~1.6x the time.
  bool static_pressure = false;
  double tolerance = 1e-8;  // relative, of the linear solves
};

struct FrontSample {
  double t = 0;       // s
  double tau = 0;     // t sqrt(2 g / a)
  double front = 0;   // m from the left wall: where the water in the floor row falls through 1/2
  double z = 0;       // front / a
  double volume = 0;  // water volume, m^3 (per cell-thick slab)
  long steps = 0;     // flow steps taken up to t
};

// The front in a floor row of cells of size `cell` from the left wall (alpha of cell i at
// (i + 1/2) cell): the last cell with alpha >= 1/2, linearly interpolated towards the next one; 0
// when no cell reaches 1/2. Shared with the interFoam benchmark so both use one definition.
double row_front(std::span<const double> alpha, double cell);

// The water fraction at the start in the nx x ny cells of the tank (x fastest, nx = tank_width /
// cell rounded), the column's edges resolved by 4 x 4 sub-samples per cell: what dam_break_front
// starts from, for handing the same initial state to another code.
std::vector<double> dam_break_initial_alpha(const DamBreakSettings& settings);

// Runs the case; throws std::invalid_argument for a column that does not fit the tank.
std::vector<FrontSample> dam_break_front(const DamBreakSettings& settings);

}  // namespace meltsim::solver::fluid
