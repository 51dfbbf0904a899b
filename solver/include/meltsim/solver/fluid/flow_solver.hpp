#pragma once
// The melt/air flow (Eqs. 15-18 of the paper): incompressible two-phase flow on the Grid with MAC
// staggered face velocities and cell-centred melt fraction alpha and pressure. One step:
//   1. mixture density and viscosity from alpha: rho = alpha rho_l + (1 - alpha) rho_g, mu alike;
//      the static pressure that balances gravity and surface tension for this alpha
//      (FlowSettings::static_pressure; p = p_static + p_dynamic);
//   2. momentum predictor (Eq. 17 per cell volume, eps the fluid fraction):
//      (eps rho / dt + K) u* - div(eps mu grad u*) = eps rho u / dt + K <u_p>
//                                 + eps (-rho u.grad u + rho g - grad p + sigma kappa grad alpha),
//      viscosity and the drag K implicit (melt is ~1e3 Pa s), advection explicit (TVD or upwind);
//   3. projection: a variable-coefficient Poisson equation for the (dynamic) pressure increment makes the
//      fluid volume fluxes phi = eps u h^2 satisfy continuity, sum(phi) = s/rho_l - V d(eps)/dt;
//   4. VOF transport of alpha with these fluxes (VofTransport).
// Solid cells (a flag per cell) are masked: faces touching them carry no flow, and they act as
// no-slip walls moving with the cell's wall velocity. The domain sides are no-slip walls unless
// the boundary says otherwise. No coupling to particles here: eps, K, <u_p> and the melt source
// are inputs that the caller fills (FlowInputs).
//
// Simplifications (stated, not hidden): the viscous term is div(eps mu grad u) per component (the
// transposed-gradient part of the stress, which vanishes for uniform mu, is left out); the
// pressure is determined up to a constant (closed domain, no outlet); a net volume source in a
// closed domain is removed (its mean) before the Poisson solve.
#include <meltsim/solver/fluid/flow_topology.hpp>
#include <meltsim/solver/fluid/stencil_solver.hpp>
#include <meltsim/solver/fluid/vof_transport.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace meltsim::solver {
class StateArchive;
}

namespace meltsim::solver::fluid {

// The two phases of the flow (FluidEnergy has its own FluidProperties with the thermal ones).
struct FlowProperties {
  double melt_density = 900;      // kg/m^3
  double melt_viscosity = 1e3;    // Pa s
  double air_density = 1.2;       // kg/m^3
  double air_viscosity = 1.8e-5;  // Pa s
  double surface_tension = 0;     // N/m (0: no CSF force)
};

// The advection term rho u.grad u of the momentum predictor (explicit, per face component).
enum class MomentumAdvection {
  upwind,  // first order: robust, but a numerical viscosity ~ |u| h / 2
  tvd,     // second-order upwind with van Leer's limiter (first order next to walls)
};

struct FlowSettings {
  FlowProperties fluid;
  geometry::Vec3 gravity{0, 0, -9.81};  // m/s^2 (also a uniform body force, e.g. a pressure gradient / rho)
  DomainBoundary boundary;              // default: six no-slip walls at rest
  VofSettings vof;
  MomentumAdvection advection = MomentumAdvection::tvd;
  double courant = 0.5;        // for max_time_step
  double tolerance = 1e-12;    // of the linear solves, relative residual
  int max_iterations = 10000;  // of each linear solve
  Preconditioner preconditioner = Preconditioner::multigrid;  // of the linear solves (cells and faces)
  // Split p into a static part (balancing gravity and surface tension for the present alpha, one
  // more Poisson solve per step) and the dynamic part the projection steps: a viscous melt then
  // finds its hydrostatic pressure at once instead of over many steps.
  bool static_pressure = true;
  // A closed domain cannot take a net volume source (melt less dense than the solid it came from,
  // particles leaving the grid). false: its mean is removed (a continuity error in every cell);
  // true: the air takes it up, in proportion to each cell's air volume (compressed, or escaping
  // through gaps the grid does not resolve), so continuity holds to the solver's tolerance.
  bool air_takes_net_source = false;
  // Throws std::invalid_argument with the offending setting.
  void validate() const;
};

// Per-cell inputs from the rest of the simulation. Sized by FlowSolver; defaults: no particles
// (eps = 1), no solid cells, no drag, no melt source.
struct FlowInputs {
  std::vector<double> eps;                        // fluid volume fraction of the cell, (0, 1]
  std::vector<std::uint8_t> solid;                // 1: cell inside a solid part (masked)
  std::vector<geometry::Vec3> wall_velocity;      // m/s, velocity of the part in solid cells
  std::vector<double> drag;                       // K_sf, kg/(m^3 s): force K (<u_p> - u) per cell volume
  std::vector<geometry::Vec3> particle_velocity;  // <u_p>, m/s
  std::vector<double> melt_source;                // kg/s of melt appearing in the cell
};

struct FlowState {
  std::vector<double> alpha;             // melt fraction of the fluid in each cell, [0, 1]
  std::vector<double> p;                 // pressure, Pa (up to a constant)
  std::array<std::vector<double>, 3> u;  // face-normal velocities, m/s (Grid::face_index)
};

struct FlowStepReport {
  std::array<SolveReport, 3> viscous;  // momentum predictor per direction
  SolveReport pressure;                // the projection (pressure increment)
  SolveReport static_pressure;         // the part balancing gravity and surface tension
  int vof_substeps = 1;
  double continuity_error = 0;  // max over cells |sum(phi) dt - source dt| / (eps V) after projection
};

class FlowSolver {
 public:
  // Sizes all fields and buffers once. Throws std::invalid_argument for bad settings or grid.
  FlowSolver(const Grid& grid, FlowSettings settings);

  FlowState state;    // alpha = 0, p = 0, u = 0 at the start: set as needed
  FlowInputs inputs;  // write into these between steps (sizes must stay)

  // Advances by dt. Throws std::invalid_argument for dt <= 0, inputs of the wrong size or
  // eps outside (0, 1] in a fluid cell, and std::runtime_error when a linear solve fails.
  void step(double dt);
  // The largest stable step for the present state: advective Courant limits (the VOF is sub-stepped
  // to its own, smaller Courant number), capillary
  // limit sqrt(rho_avg h^3 / (2 pi sigma)), and sqrt(2 courant h / |g|) for a fluid at rest.
  double max_time_step() const;

  // Sets the pressure that balances gravity and surface tension for the present alpha (a fluid at
  // rest then stays at rest): the least-squares fit of grad p to the face forces,
  // div(eps / rho (grad p - f)) = 0. For initial conditions; step() finds its pressure anyway.
  void initialize_pressure();

  double melt_volume() const;                               // sum of eps alpha V over fluid cells, m^3
  geometry::Vec3 cell_velocity(int i, int j, int k) const;  // mean of the cell's faces, m/s
  const FlowTopology& topology() const { return topo_; }
  const FlowSettings& settings() const { return settings_; }
  const FlowStepReport& last_step() const { return report_; }

  // Saves or restores what this carries from one step to the next (checkpoints).
  void checkpoint(StateArchive& ar);

 private:
  void check_inputs(double dt);
  void update_properties();                            // rho, eps mu, eps in cells (flow_solver.cpp)
  void compute_curvature();                            // surface_tension.cpp
  void predict_momentum(int d, double dt);             // flow_momentum.cpp
  double body_force(int d, long lo, long hi) const;    // gravity + CSF on a d-face, N/m^3
  void project(double dt);                             // flow_projection.cpp
  void solve_static_pressure(std::vector<double>& p);  // div(eps / rho (grad p - f)) = 0
  // The pressure matrix over the fluid cells from each open face's coefficient and volume flux,
  // face(d, f, lo, hi) -> {coef, flux}: row c gets sum over its faces of coef (dp_c - dp_nb) and
  // rhs_cell_[c] = rhs(c) - (net outward flux); sets null_group_ (flow_projection.cpp)
  template <class Face, class Rhs>
  void assemble_poisson(Face&& face, Rhs&& rhs);
  double continuity_error(double dt) const;
  // A tangential neighbour of the d-face at ijk one step along e (!= d): an open face, a wall
  // (value: the wall's velocity component d, half a cell away) or a slip side.
  struct Tangential {
    long face = -1;     // open neighbour, else -1
    bool wall = false;  // no-slip wall half a cell away (else, if face < 0: slip)
    double value = 0;   // the wall's velocity component d
  };
  Tangential tangential(int d, const std::array<int, 3>& ijk, int e, int s) const;

  Grid grid_;
  FlowSettings settings_;
  FlowTopology topo_;
  VofTransport vof_;
  ConjugateGradient cg_;
  FlowStepReport report_;
  bool first_step_ = true;

  // cell buffers
  std::vector<double> rho_, mu_eps_, eps_, eps_old_, kappa_, dp_, p_static_, rhs_cell_, melt_volume_source_;
  std::vector<double> air_sink_;  // m^3/s of air leaving each cell (air_takes_net_source)
  std::vector<double> region_net_, region_air_;  // per connected region (sized to the cells)
  std::vector<int> null_group_;  // per cell: its region in the pressure's null space, -1 if cut off from all
  std::array<std::vector<double>, 3> grad_alpha_;
  // face buffers
  std::array<std::vector<double>, 3> u_star_, beta_, phi_, rhs_face_;
  std::array<StencilMatrix, 3> viscous_;
  StencilMatrix poisson_;
};

}  // namespace meltsim::solver::fluid
