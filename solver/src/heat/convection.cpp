#include <meltsim/solver/heat/convection.hpp>

#include <cmath>
#include <stdexcept>

namespace meltsim::solver::heat {

// Li & Mason (2000), as in shared/DESIGN.md: three Reynolds ranges.
double li_mason_nusselt(double re, double pr, double eps) {
  const double e35 = std::pow(eps, 3.5), pr3 = std::cbrt(pr);
  if (re < 200) return 2 + 0.6 * e35 * std::sqrt(re) * pr3;
  if (re < 1500) return 2 + (0.5 * std::sqrt(re) + 0.02 * std::pow(re, 0.8)) * e35 * pr3;
  return 2 + 4.5e-5 * e35 * std::pow(re, 1.8);
}

// Gunn (1978), for 0.35 <= eps <= 1 and Re up to 1e5.
double gunn_nusselt(double re, double pr, double eps) {
  const double pr3 = std::cbrt(pr);
  return (7 - 10 * eps + 5 * eps * eps) * (1 + 0.7 * std::pow(re, 0.2) * pr3) +
         (1.33 - 2.4 * eps + 1.2 * eps * eps) * std::pow(re, 0.7) * pr3;
}

namespace {

struct NoConvection final : ConvectionModel {
  std::string name() const override { return "none"; }
  double h(const ConvectionInput&) const override { return 0; }
};

struct FixedConvection final : ConvectionModel {
  explicit FixedConvection(double h) : h_(h) {}
  std::string name() const override { return "fixed"; }
  double h(const ConvectionInput&) const override { return h_; }
  double h_;
};

// Re and Pr of the particle in its gas; Re with the superficial-free (interstitial) velocity times eps,
// as the correlations are written (Re = eps rho |u| d / mu).
template <double (*Nusselt)(double, double, double)>
struct NusseltConvection final : ConvectionModel {
  explicit NusseltConvection(const char* name) : name_(name) {}
  std::string name() const override { return name_; }
  double h(const ConvectionInput& in) const override {
    const double re = in.voidfraction * in.density * in.speed * in.diameter / in.viscosity;
    const double pr = in.heat_capacity * in.viscosity / in.conductivity;
    return Nusselt(re, pr, in.voidfraction) * in.conductivity / in.diameter;
  }
  const char* name_;
};

}  // namespace

std::unique_ptr<ConvectionModel> make_convection_model(const std::string& name, double fixed_h) {
  if (name == "none") return std::make_unique<NoConvection>();
  if (name == "fixed") return std::make_unique<FixedConvection>(fixed_h);
  if (name == "li_mason") return std::make_unique<NusseltConvection<li_mason_nusselt>>("li_mason");
  if (name == "gunn") return std::make_unique<NusseltConvection<gunn_nusselt>>("gunn");
  throw std::invalid_argument("Unknown convection model '" + name + "'. Valid: fixed, gunn, li_mason, none");
}

}  // namespace meltsim::solver::heat
