#include <meltsim/solver/fluid/drag.hpp>

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace meltsim::solver::fluid {

namespace {
// beta / (1 - eps): both branches carry a factor (1 - eps), divided out so that a lone particle
// (eps -> 1) keeps its drag.
double per_solid(const DragInput& in) {
  const double e = in.eps, d = in.diameter, mu = in.viscosity, rho = in.density, u = in.slip;
  if (e <= 0.8) return 150 * (1 - e) * mu / (e * d * d) + 1.75 * rho * u / d;
  const double re = e * rho * u * d / mu;
  // Cd Re = 24 (1 + 0.15 Re^0.687): written so that Re -> 0 is exact (Stokes)
  const double cd_re = re < 1000 ? 24 * (1 + 0.15 * std::pow(re, 0.687)) : 0.44 * re;
  // 3/4 Cd e rho u / d e^-2.65 with Cd = cd_re / Re, Re = e rho u d / mu
  return 0.75 * cd_re * mu / (d * d) * std::pow(e, -2.65);
}
}  // namespace

double GidaspowDrag::beta(const DragInput& in) const { return per_solid(in) * (1 - in.eps); }

double GidaspowDrag::coefficient(const DragInput& in) const {
  const double volume = std::numbers::pi / 6 * in.diameter * in.diameter * in.diameter;
  return volume * per_solid(in);
}

std::unique_ptr<DragModel> make_drag_model(const std::string& name) {
  if (name == "gidaspow") return std::make_unique<GidaspowDrag>();
  if (name == "none") return std::make_unique<NoDrag>();
  throw std::invalid_argument("Unknown drag model '" + name + "'. Valid: gidaspow, none");
}

}  // namespace meltsim::solver::fluid
