#pragma once
// Transport of the melt fraction alpha (Eqs. 15 and 18) by given face volume fluxes: a flux-
// corrected (Zalesak FCT, the idea of OpenFOAM's MULES) finite-volume step. A bounded upwind flux
// plus the limited difference to a high-order flux (flux-limited Lax-Wendroff with van Leer, plus
// the interface compression flux c_alpha |phi| n alpha (1 - alpha) of Eq. 18) so that alpha stays
// within its neighbours' bounds (and in [0, 1]) and melt volume is conserved to round-off.
//
// The fluid occupies eps V of a cell (eps: void fraction of the particles and solid parts), so the
// transported quantity is the melt volume eps alpha V. The fluid volume after the step follows from
// the same fluxes, eps V - dt sum(phi) + dt s: when the fluxes satisfy the fluid's continuity with
// the new eps (the flow solver's projection does), this is the new eps V; alpha = melt / fluid.
#include <array>
#include <meltsim/solver/fluid/flow_topology.hpp>
#include <vector>

namespace meltsim::solver::fluid {

struct VofSettings {
  double compression = 1.0;  // c_alpha of the compression velocity (0: none)
  bool high_order = true;    // false: plain upwind (first order, diffusive)
};

class VofTransport {
 public:
  VofTransport(const FlowTopology& topology, VofSettings settings = {});

  // One step of length dt. alpha: per cell (updated); phi: face volume fluxes, m^3/s, positive
  // along +d (closed faces must carry 0); eps: the fluid fraction of each cell at the step's start
  // (cells with eps = 0 take no part); source: melt volume added per cell, m^3/s (empty: none).
  // Throws std::invalid_argument on size mismatches or dt <= 0.
  void advance(std::vector<double>& alpha, const std::array<std::vector<double>, 3>& phi,
               const std::vector<double>& eps, const std::vector<double>& source, double dt);

  // The largest dt for which no cell loses more than `courant` of its fluid volume in one step
  // (the upwind step is bounded for courant <= 1).
  double max_time_step(const std::array<std::vector<double>, 3>& phi, const std::vector<double>& eps,
                       double courant = 0.5) const;

  const VofSettings& settings() const { return settings_; }

 private:
  const FlowTopology& topo_;
  VofSettings settings_;
  std::array<std::vector<double>, 3> low_, anti_;  // upwind and antidiffusive face fluxes, m^3/s
  std::array<std::vector<double>, 3> grad_;        // cell-centred gradient of alpha (compression normals)
  std::vector<double> melt_low_, fluid_new_, alpha_low_, r_plus_, r_minus_;
};

}  // namespace meltsim::solver::fluid
