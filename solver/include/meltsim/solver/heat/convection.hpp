#pragma once
// Convective heat transfer between a particle and the gas around it (the paper's Eq. 8,
// q = h A (T_f - T_s)), one small class per correlation, chosen by name from the scene
// (physics.heat.convection.model): none, fixed (a given h), li_mason, gunn (Nusselt correlations).
#include <memory>
#include <string>

namespace meltsim::solver::heat {

// The gas a particle sees: its properties, the relative speed and the local voidfraction (1 where
// no fluid is solved: a particle alone in gas at rest).
struct ConvectionInput {
  double diameter = 0;        // m
  double speed = 0;           // |u_fluid - u_particle|, m/s
  double voidfraction = 1;    // eps, gas volume fraction around the particle
  double density = 1.2;       // kg/m^3
  double viscosity = 1.8e-5;  // Pa s
  double conductivity = 0.026;   // W/(m K)
  double heat_capacity = 1006;   // J/(kg K)
};

class ConvectionModel {
 public:
  virtual ~ConvectionModel() = default;
  virtual std::string name() const = 0;
  virtual double h(const ConvectionInput& in) const = 0;  // W/(m^2 K)
};

// Throws std::invalid_argument "Unknown convection model 'x'. Valid: fixed, gunn, li_mason, none".
// `fixed_h` is the coefficient of the fixed model (W/(m^2 K)).
std::unique_ptr<ConvectionModel> make_convection_model(const std::string& name, double fixed_h = 0);

// The correlations themselves, for tests: Nusselt number from Re, Pr and eps.
double li_mason_nusselt(double re, double pr, double eps);
double gunn_nusselt(double re, double pr, double eps);

}  // namespace meltsim::solver::heat
