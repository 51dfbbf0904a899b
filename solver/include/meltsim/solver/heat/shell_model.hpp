#pragma once
// The temperature field inside every particle and its melting: the multi-shell model of the paper
// (Eqs. 19-24), docs/heat.md. Each particle is N concentric shells of equal thickness dr = R0 / N
// (Eq. 24 with the current radius: R / (N - k) stays R0 / N); shell 0 is the centre sphere.
//
// Conduction (Eqs. 19-21): conservative finite volumes in r, backward Euler, one tridiagonal
// (Thomas) solve per particle and step. Each shell holds its mean temperature. Neighbours exchange
// G (T_{k+1} - T_k) through the face r_f, with the conductance that is exact for a profile
// T = A + B r^2: G = 4 pi k 2 r_f^3 / (<r^2>_{k+1} - <r^2>_k), <r^2> the shell's volume mean of r^2
// (near the centre the profile is this symmetric parabola; far from it G is the usual k A / distance).
//
// Surface: the heat Q_in (contacts, walls, friction; W) arrives at the surface r = R, and
// convection h A (T_fluid - T_surface), A = 4 pi R^2, acts there too, implicitly (Robin). The surface
// is joined to the outer shell's mean by the half-shell conductance of the same rule,
// a = 4 pi k 2 R^3 / (R^2 - <r^2>_outer), so T_surface = T_outer + (Q_in + h A (T_fluid - T_surface)) / a;
// this is what makes a Biot number of 10 accurate. With N = 1 the particle is lumped (no internal
// resistance, the paper's "no discretisation": one temperature, which is also the surface temperature).
//
// Melting (Stefan condition, Eq. 22; melt leaves at once): when the surface would exceed Tm in a
// step, the step is solved again with the surface held at Tm (the melting front is the surface; the
// outer shell's mean stays below Tm while it melts, as in the real profile). The heat that arrives at
// the surface, Q_in + h A (T_fluid - Tm), minus what is conducted into the solid, is the surplus S
// (J). It melts the outer shell from outside, continuously: a mass dm costs L + c (Tm - T_outer)
// (taken at the shell's mean temperature, brought to Tm, then melted); the outer radius follows from
// the remaining volume, R = cbrt(r_in^3 + 3 V_outer / (4 pi)). When the outer shell is gone, the
// rest of S goes on to the next shell in the same step. So R(t) is smooth, not a staircase of R0 / N.
// The area of the step's start is used for the whole step (first order in dt). With N = 1 the
// whole particle is first brought to Tm and only then melts (its one temperature is the surface's).
// Particles are added solid (T0 <= Tm); with heat entering only through the surface no shell then
// rises above Tm (the implicit scheme keeps every shell between its old value and the surface
// value). A heat source inside a particle would need its own rule (not modelled).
//
// Below r_min (R < r_min R0 after a step) the particle counts as completely molten. Convention:
// its remaining mass m_rest is booked as melted at Tm, and the heat this needs,
// sum_k m_k (c (Tm - T_k) + L), is reported as `removal_heat` (also booked in `sensible` and
// `latent`), a heat the model adds so that the books close; the caller takes it from the melt it
// puts into the fluid cell (or just reports it). If a step melts the whole particle and heat is left
// over, `removal_heat` is that surplus, negative (it leaves with the melt). Afterwards the particle
// has no shells, zero radius and mass; `advance` leaves it alone until the caller removes it.
//
// Energy (exact to round-off): for every step
//   heat_in + removal_heat = sensible + latent,   heat_in = Q_in dt + convective,  latent = L melted_mass,
// where `sensible` is the heat that raised the temperature of the particle's material, the melted
// mass counted up to Tm. In terms of enthalpy(i, T_ref) (sensible, relative to T_ref, no latent):
//   sum(heat_in + removal_heat) = enthalpy_now - enthalpy_start + sum(melted_mass) (c (Tm - T_ref) + L),
// i.e. the melt leaves with c (Tm - T_ref) + L per kg.
//
// Threads: advance(i, ...) reads the material and writes only particle i's entries (stack scratch of
// kMaxShells), so particles can be advanced from an OpenMP loop. add/permute/remove are not thread-safe.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace meltsim::solver {
class StateArchive;
}

namespace meltsim::solver::heat {

struct ShellMaterial {
  double density = 0;              // rho, kg/m^3 (solid)
  double conductivity = 0;         // k, W/(m K)
  double heat_capacity = 0;        // c, J/(kg K)
  double melting_temperature = 0;  // Tm, K
  double latent_heat = 0;          // L, J/kg
  double r_min = 0.1;              // fraction of the initial radius below which a particle is molten, (0, 1)
};

// What one advance() did to one particle. Identity: heat_in + removal_heat == sensible + latent.
struct ShellStep {
  double heat_in = 0;       // J: Q_in dt + convective
  double convective = 0;    // J: h A (T_fluid - T_surface) dt, T_surface at the end of the step (implicit)
  double sensible = 0;      // J: heat that raised temperatures (the melted mass counted up to Tm)
  double latent = 0;        // J: L melted_mass
  double melted_mass = 0;   // kg: goes to the melt (the whole rest when removed)
  double removal_heat = 0;  // J: nonzero only in the step that removes the particle (see the header)
  double radius = 0;        // m: after the step's melting; when removed, the radius it reached (< r_min R0)
  bool melting = false;     // the surface was held at Tm in this step
  bool removed = false;     // fell below r_min R0 (or melted completely) in this step
};

class ShellModel {
 public:
  static constexpr int kMaxShells = 200;

  // Throws std::invalid_argument for non-positive properties, r_min outside (0, 1) or
  // shells outside 1..kMaxShells.
  ShellModel(const ShellMaterial& material, int shells);

  const ShellMaterial& material() const { return m_; }
  int shells() const { return n_; }  // N, the shells of a new particle
  std::size_t size() const { return r0_.size(); }
  void reserve(std::size_t particles);
  // A solid particle of radius r0 (m) at uniform temperature t0 (K, <= Tm); returns its index.
  std::size_t add(double r0, double t0);

  // One backward-Euler step of particle i: q_in (W) into the surface, convection with h_conv
  // (W/(m^2 K), >= 0) to a fluid at t_fluid (K). Touches only particle i. dt > 0.
  ShellStep advance(std::size_t i, double dt, double q_in, double h_conv, double t_fluid);

  // The lumped step (N = 1) of particles [lo, hi), with advance()'s arithmetic, in one loop that
  // vectorises: heat[i] J over dt into the surface, convection h_conv[i] to t_fluid[i] (nullptr:
  // t_fluid_all). For the particles that stay below Tm (the common case) it writes the new
  // temperature to temperature_out[i] and the convective J to convective_out[i] (if given) and
  // returns the sums; the others (melting or molten) it leaves untouched with rest[i] = 1, for
  // advance(). Only when shells() == 1.
  struct LumpedSums {
    double convective = 0, sensible = 0;  // J
  };
  LumpedSums advance_lumped(std::size_t lo, std::size_t hi, double dt, const double* heat, const double* h_conv,
                            const double* t_fluid, double t_fluid_all, double* temperature_out,
                            double* convective_out, std::uint8_t* rest);

  // Same order convention as dem::Particles: the particle now at order[k] moves to k.
  void permute(const std::vector<std::uint32_t>& order);
  // Removes the particles with flags[i] != 0, keeping the order of the rest; returns how many.
  std::size_t remove(const std::vector<std::uint8_t>& flags);
  // Saves or restores every particle's shells (radii, temperatures, shells left).
  void checkpoint(StateArchive& ar);

  double initial_radius(std::size_t i) const { return r0_[i]; }
  double radius(std::size_t i) const { return radius_[i]; }
  int shells_left(std::size_t i) const { return left_[i]; }
  double mass(std::size_t i) const;                  // kg, current solid mass
  double mean_temperature(std::size_t i) const;      // K, mass-weighted over the shells left (Tm once removed)
  // K: the centre value of the parabola T_c + B r^2 whose means over the two innermost shells are
  // theirs (the innermost shell's mean when it is the only one left).
  double centre_temperature(std::size_t i) const;
  // K: the surface value of the last step (the Robin extrapolation from the outer shell; Tm while
  // melting; the initial temperature before the first step). Contacts use it as the particle's
  // temperature. With N = 1 it is the particle's temperature.
  double surface_temperature(std::size_t i) const { return surface_[i]; }
  double shell_temperature(std::size_t i, int k) const { return temp_[i * n_ + k]; }  // K, k < shells_left(i)
  // J: sum over the shells left of m_k c (T_k - t_ref); no latent part. 0 once removed.
  double enthalpy(std::size_t i, double t_ref) const;

 private:
  double shell_mass(std::size_t i, int k) const;  // current mass of shell k (the outer one partial)

  ShellMaterial m_;
  int n_;
  double four_thirds_pi_rho_;
  std::vector<double> unit_volume_, unit_r2_, unit_g_;  // full shells in units of dr (see the .cpp)
  std::vector<double> r0_, radius_, surface_;
  std::vector<std::int32_t> left_;
  std::vector<double> temp_;  // n_ per particle, centre first; only the first left_[i] are live
  // permute(): one particle's values, and which are in place (no copy of an array: 24 B a particle saved)
  std::vector<double> held_;
  std::vector<std::int32_t> held_int_;
  std::vector<std::uint8_t> placed_;
};

}  // namespace meltsim::solver::heat
