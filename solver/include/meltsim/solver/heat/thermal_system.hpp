#pragma once
// The particles' thermal side: every particle's shells (ShellModel), fed every thermal update with
// the heat its contacts collected (dem::Particles::heat: conduction and friction, J) and with
// convection from the gas; writes back the surface temperature contacts see and shrinks melting
// particles. Keeps the energy books (docs/heat.md): what came in, what is stored, what left.
#include <meltsim/solver/dem/particles.hpp>
#include <meltsim/solver/heat/convection.hpp>
#include <meltsim/solver/heat/shell_model.hpp>

#include <memory>
#include <vector>

namespace meltsim::solver::heat {

struct ThermalSettings {
  ShellMaterial material;
  int shells = 3;
  bool melting = true;                       // false: no phase change (Tm out of reach)
  std::unique_ptr<ConvectionModel> convection;  // null: none
  ConvectionInput gas;                       // the gas properties (diameter, speed filled per particle)
  double gas_temperature = 293.15;           // K, where no fluid is solved
};

// Energy books, J (kg for masses), since the start.
struct ThermalBooks {
  double contact_heat = 0;    // taken from the contacts (conduction from walls and friction; J)
  double convection = 0;      // from the gas (negative: the particles lost heat to it)
  double sensible = 0;        // raised the particles' temperatures (melt counted up to Tm)
  double latent = 0;          // melted solid
  double removal = 0;         // booked when a particle fell below r_min (ShellModel convention)
  double melted_mass = 0;     // kg
  double lost_enthalpy = 0;   // enthalpy (and pending contact heat) of particles that left the domain
  std::size_t melted_particles = 0;
};

// With a fluid solved: the gas temperature each particle sees (K, instead of the settings'
// constant) in, and per particle the mass it lost to the melt (kg) and the heat it took from the
// gas (J, negative: it gave heat to the gas) in an update, out.
struct FluidExchange {
  const std::vector<double>* gas_temperature = nullptr;
  std::vector<double>* melted = nullptr;
  std::vector<double>* convective = nullptr;
};

class ThermalSystem final : public dem::ParticleFollower {
 public:
  // Shells for every particle of `p` at its radius and temperature; follows p's reorders/removals.
  // Throws std::invalid_argument if a particle starts above the melting temperature.
  ThermalSystem(dem::Particles& p, ThermalSettings settings);
  ~ThermalSystem() override;
  ThermalSystem(const ThermalSystem&) = delete;
  ThermalSystem& operator=(const ThermalSystem&) = delete;

  // Advances every particle by dt (the time since the last update), consuming p.heat; sets
  // p.temperature to the surface temperatures and the radii of melting particles. Particles that
  // melted away are flagged in `molten` (sized p.size()); returns how many.
  // `fluid`: what the particles exchange with a solved fluid (none by default).
  std::size_t update(dem::Particles& p, double dt, std::vector<std::uint8_t>& molten,
                     const FluidExchange& fluid = FluidExchange());

  // Per particle its convective conductance h A (W/K) at the current state, as update() uses it.
  void convective_conductances(const dem::Particles& p, std::vector<double>& out) const;

  const ShellModel& shells() const { return model_; }
  const ThermalBooks& books() const { return books_; }
  // Energy balance: stored now (enthalpy + contact heat not yet consumed + what left) minus stored
  // at the start, against the heat that came in (`heat_from_contacts`: the DEM's books of wall
  // conduction and frictional heat into particles), relative to the sum of the books' magnitudes.
  double balance_error(const dem::Particles& p, double heat_from_contacts) const;
  double reference_temperature() const { return t_ref_; }
  double mean_temperature() const;  // K, mass-weighted over the solid particles
  double max_temperature() const;   // K, the hottest surface

  // Saves or restores the shells and the heat books.
  void checkpoint(StateArchive& ar);

  void permute(const std::vector<std::uint32_t>& order) override;
  void remove(const std::vector<std::uint8_t>& flags) override;

 private:
  double h(const dem::Particles& p, std::size_t i) const;  // W/(m^2 K), the convection model's
  dem::Particles& p_;
  ThermalSettings s_;
  ShellModel model_;
  ThermalBooks books_;
  double t_ref_ = 0, enthalpy0_ = 0;
  std::vector<double> heat_, h_;  // update(): the step's contact heat (J) and convection h per particle
  std::vector<std::uint8_t> rest_;  // update(): lumped particles left to ShellModel::advance
};

}  // namespace meltsim::solver::heat
