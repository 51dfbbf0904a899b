#pragma once
// Momentum exchange between the fluid and a particle (Eq. 17's K_sf), chosen by name from the scene
// (physics.fluid.drag). A model gives beta (kg/(m^3 s)), the exchange per unit volume of the
// mixture; the force on one particle is F = V_p beta / (1 - eps) (u_f - u_p), on the fluid -F.
#include <memory>
#include <string>

namespace meltsim::solver::fluid {

struct DragInput {
  double eps;       // void fraction of the particle's cell, (0, 1]
  double density;   // fluid (mixture) density, kg/m^3
  double viscosity; // fluid (mixture) dynamic viscosity, Pa s
  double diameter;  // particle, m
  double slip;      // |u_f - u_p|, m/s
};

class DragModel {
 public:
  virtual ~DragModel() = default;
  virtual std::string name() const = 0;
  virtual double beta(const DragInput& in) const = 0;
  // The force per slip velocity on one particle (kg/s): V_p beta / (1 - eps), finite as eps -> 1.
  virtual double coefficient(const DragInput& in) const = 0;
};

// Gidaspow (1994): Ergun for eps <= 0.8, Wen & Yu above (the paper's choice, Kloss et al. 2012):
//   Ergun:  beta = 150 (1 - eps)^2 mu / (eps d^2) + 1.75 (1 - eps) rho |u| / d
//   Wen-Yu: beta = 3/4 Cd eps (1 - eps) rho |u| / d eps^-2.65,
//           Cd = 24 / Re (1 + 0.15 Re^0.687) (Re < 1000), 0.44 above, Re = eps rho |u| d / mu
// In the Stokes limit (eps -> 1, Re -> 0) the force is 3 pi mu d |u| eps^-2.65.
class GidaspowDrag final : public DragModel {
 public:
  std::string name() const override { return "gidaspow"; }
  double beta(const DragInput& in) const override;
  double coefficient(const DragInput& in) const override;
};

class NoDrag final : public DragModel {
 public:
  std::string name() const override { return "none"; }
  double beta(const DragInput&) const override { return 0; }
  double coefficient(const DragInput&) const override { return 0; }
};

// Throws std::invalid_argument "Unknown drag model 'x'. Valid: gidaspow, none".
std::unique_ptr<DragModel> make_drag_model(const std::string& name);

}  // namespace meltsim::solver::fluid
