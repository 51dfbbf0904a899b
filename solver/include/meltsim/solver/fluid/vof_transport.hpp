#pragma once
// Transport of the melt fraction alpha (Eqs. 15 and 18) by given face volume fluxes: a flux-
// corrected (Zalesak FCT, the idea of OpenFOAM's MULES) finite-volume step: a bounded upwind flux
// plus the limited difference to a high-order flux (VofScheme, optionally plus Eq. 18's interface
// compression flux c_alpha |phi| n alpha (1 - alpha)) so that alpha stays within its neighbours'
// bounds (and in [0, 1]) and the melt volume is conserved to round-off.
//
// The fluid occupies eps V of a cell (eps: void fraction of the particles and solid parts), so the
// transported quantity is the melt volume eps alpha V. The fluid volume after the step follows from
// the same fluxes, eps V - dt sum(phi) + dt s: when the fluxes satisfy the fluid's continuity with
// the new eps (the flow solver's projection does), this is the new eps V; alpha = melt / fluid.
#include <meltsim/solver/fluid/flow_topology.hpp>

#include <array>
#include <vector>

namespace meltsim::solver::fluid {

// The high-order face value that the limiter blends in.
enum class VofScheme {
  upwind,  // first order only: bounded but diffusive (smears an interface over many cells)
  tvd,     // flux-limited Lax-Wendroff with van Leer: second order where smooth
  cicsam,  // CICSAM (Ubbink 1997): compressive across the interface, QUICKEST along it
};

struct VofSettings {
  VofScheme scheme = VofScheme::cicsam;
  double compression = 0.0;  // c_alpha of Eq. 18's compression velocity c_alpha |u| n (0: none)
  // Largest cell Courant number (outflow volume / fluid volume) of one step or sub-step. CICSAM's
  // interface stays sharp at 0.1 and smears as it grows (the Zalesak disk's shape error doubles at 0.25).
  double courant = 0.1;
};

class VofTransport {
 public:
  VofTransport(const FlowTopology& topology, VofSettings settings = {});

  // One step of length dt. alpha: per cell (updated); phi: face volume fluxes, m^3/s, positive
  // along +d (closed faces must carry 0); eps: the fluid fraction of each cell at the step's start
  // (cells with eps = 0 take no part); source: melt volume added per cell, m^3/s (empty: none);
  // substeps: equal sub-steps of dt / substeps with the same fluxes (see max_time_step);
  // eps_new (optional): the fluid fraction after the step; alpha is then the melt volume over
  // eps_new V, so the melt volume sum(eps_new alpha V) is exact even where the fluxes satisfy
  // continuity only to a solver's tolerance (alpha then leaves [0, 1] by that much at most);
  // air_sink (optional): air volume leaving each cell, m^3/s (the fluid volume shrinks, the melt stays).
  // Throws std::invalid_argument on size mismatches, dt <= 0 or a step too long for the fluxes.
  void advance(std::vector<double>& alpha, const std::array<std::vector<double>, 3>& phi,
               const std::vector<double>& eps, const std::vector<double>& source, double dt, int substeps = 1,
               const std::vector<double>& eps_new = {}, const std::vector<double>& air_sink = {});

  // The largest dt for which no cell loses more than settings().courant of its fluid volume in one
  // step (the upwind step is bounded up to 1; the interface stays sharp at the default 0.1).
  double max_time_step(const std::array<std::vector<double>, 3>& phi, const std::vector<double>& eps) const;

  const VofSettings& settings() const { return settings_; }

 private:
  const FlowTopology& topo_;
  VofSettings settings_;
  std::array<std::vector<double>, 3> low_, anti_;  // upwind and antidiffusive face fluxes, m^3/s
  std::array<std::vector<double>, 3> grad_;        // cell-centred gradient of alpha (compression normals)
  std::vector<double> melt_low_, alpha_low_, r_plus_, r_minus_;
  std::vector<double> fluid_, fluid_next_;  // fluid volume of each cell during the sub-steps, m^3

  // One bounded forward-Euler step from (alpha, fluid volume) to (alpha_out, fluid_out).
  void stage(const std::vector<double>& alpha, const std::vector<double>& fluid,
             const std::array<std::vector<double>, 3>& phi, const std::vector<double>& source,
             const std::vector<double>& air_sink, double dt, std::vector<double>& alpha_out,
             std::vector<double>& fluid_out);
};

}  // namespace meltsim::solver::fluid
