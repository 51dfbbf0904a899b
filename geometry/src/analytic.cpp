#include <meltsim/geometry/analytic.hpp>

#include "quadrature.hpp"

#include <cmath>
#include <numbers>

namespace meltsim::geometry::analytic {

namespace {
using detail::integrate;
constexpr double pi = std::numbers::pi;

// ∫_{-r}^{r} sqrt(R^2 - s^2) ds, the area under a circle's arc (|r| <= R).
double arc_integral(double R, double r) {
  return r * std::sqrt(R * R - r * r) + R * R * std::asin(r / R);
}
}  // namespace

// The groove is the sweep of a w x (depth + overshoot) rectangle along a helix of radius a (the
// groove's mid depth), the rectangle in the helix's normal plane (Frenet frame: one side radial).
// With q the outward offset from the path along the radius and v the offset along the binormal, a
// point lies at distance sqrt((a+q)^2 + (v cos b)^2) from the axis, b the helix angle at radius a,
// and the volume element is (1 + kappa q) dq dv ds (kappa = a / L^2 the helix curvature).
// Per unit axial length the path is 1 / cos b long, hence the section area below.
double groove_section_area(double R, const GrooveParams& g) {
  if (!g.active()) return 0;
  const double a = R - g.depth / 2;
  const double half = g.width / 2;
  if (g.pattern == GroovePattern::axial || g.helix_angle == 0) {
    // Flat-bottomed slot: ∫ (sqrt(R^2 - v^2) - (R - d)) dv
    return arc_integral(R, half) - g.width * (R - g.depth);
  }
  const double lead = R / std::tan(g.helix_angle);  // axial advance per radian
  const double L2 = a * a + lead * lead;
  const double cosb = lead / std::sqrt(L2);
  const double kappa = a / L2;
  const double qb = (R - g.depth) - a;
  auto column = [&](double v) {
    const double qt = std::sqrt(R * R - v * v * cosb * cosb) - a;
    return (qt - qb) + 0.5 * kappa * (qt * qt - qb * qb);
  };
  return integrate(column, -half, half) / cosb;
}

double ring_volume(const ApparatusParams& p) {
  const double R = p.ring.diameter / 2, Ri = p.ring.inner_diameter / 2;
  return pi * (R * R - Ri * Ri) * p.ring.width -
         p.ring.grooves.count * groove_section_area(R, p.ring.grooves) * p.ring.width;
}

// Walls of a rectangular tube whose bottom edge follows the cylinder of radius R + gap
// (the ring's axis at z = -R): z_bottom(y) = sqrt((R+gap)^2 - y^2) - R.
double prechamber_volume(const ApparatusParams& p) {
  const auto& c = p.prechamber;
  const double R = p.ring.diameter / 2, Rg = R + c.gap, H = c.height, t = c.wall_thickness;
  // Volume of a full rectangular column [-X/2, X/2] x [-Y/2, Y/2] between z_bottom(y) and H.
  auto column = [&](double X, double Y) {
    const double below = arc_integral(Rg, Y / 2) - R * Y;  // ∫ z_bottom dy
    return X * (H * Y - below);
  };
  return column(c.depth + 2 * t, c.width + 2 * t) - column(c.depth, c.width);
}

double stamp_volume(const ApparatusParams& p) {
  return p.prechamber.width * p.prechamber.depth * p.stamp.thickness;
}

// The prechamber's inside, from the ring surface up to the top of the channel (the stamp moves
// through it and is masked by the solver).
double apparatus_fluid_volume_smooth(const ApparatusParams& p) {
  const auto& c = p.prechamber;
  const double R = p.ring.diameter / 2, Y = c.width;
  const double below = arc_integral(R, Y / 2) - R * Y;  // ∫ (sqrt(R^2-y^2) - R) dy
  return c.depth * (c.height * Y - below);
}

}  // namespace meltsim::geometry::analytic
