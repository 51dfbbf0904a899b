// Analytic volumes of the single-screw extruder, exact for the solids build_extruder constructs.
//
// Helical parts (flights, helical feed-bush grooves) are Frenet sweeps of a rectangle along a helix
// x = c t, (y, z) = a (cos(t + phi0), sin(t + phi0)), the rectangle in the helix's normal plane with
// one side radial. With q the radial offset from the path and v the offset along the binormal, a
// point lies at distance rho = sqrt((a + q)^2 + (v cos b)^2) from the axis (cos b = c / L,
// L^2 = a^2 + c^2) and the volume element is (1 + kappa q) dq dv ds, kappa = a / L^2 the helix
// curvature. The sweep is invariant under the screw motion, so every axial section has the same
// area: the volume per unit axial length, i.e. the profile integral of (1 + kappa q) over the part
// of the rectangle inside a radial band, times ds/dx = 1 / cos b. An axial slot is the limit b = 0.
// Where a radius varies with x (the screw root in the compression zone) the band varies with x
// and the section area is integrated over x.
#include <meltsim/geometry/analytic.hpp>

#include "quadrature.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace meltsim::geometry::analytic {

namespace {
using detail::integrate;
constexpr double pi = std::numbers::pi;


// A helix of radius a advancing c per radian (c = inf: a straight line along the axis).
struct Helix {
  double a, c;
  bool axial() const { return std::isinf(c); }
  double cosb() const { return axial() ? 1.0 : c / std::hypot(a, c); }
  double kappa() const { return axial() ? 0.0 : a / (a * a + c * c); }
};

// Section area of the Frenet sweep of the profile |v| <= w/2, q_in(v) < q < q_out(v) along `h`:
// (1 / cos b) ∫ [G(q_out(v)) - G(q_in(v))] dv with G(q) = q + kappa q^2 / 2.
template <class In, class Out>
double swept_section_area(const Helix& h, double w, In q_in, Out q_out) {
  auto G = [k = h.kappa()](double q) { return q + 0.5 * k * q * q; };
  return integrate([&](double v) { return G(q_out(v)) - G(q_in(v)); }, -w / 2, w / 2) / h.cosb();
}
// q of the profile point at offset v that lies at distance rho from the axis.
auto on_cylinder(const Helix& h, double rho) {
  return [=, cb = h.cosb()](double v) { return std::sqrt(rho * rho - v * v * cb * cb) - h.a; };
}

Helix bore_groove_helix(double R, const GrooveParams& g) {
  const bool helical = g.pattern == GroovePattern::helical && g.helix_angle > 0;
  // As for the ring: the helix angle is taken at the cylinder surface (here the bore).
  return {R + g.depth / 2, helical ? R / std::tan(g.helix_angle) : std::numeric_limits<double>::infinity()};
}

double root_radius(const ExtruderParams& p, double x) {
  const auto& s = p.screw;
  const double R = p.barrel.diameter / 2;
  if (x <= s.zone_feed) return R - s.channel_depth_feed;
  if (x >= s.zone_feed + s.zone_compression) return R - s.channel_depth_metering;
  const double t = (x - s.zone_feed) / s.zone_compression;
  return R - (s.channel_depth_feed + t * (s.channel_depth_metering - s.channel_depth_feed));
}

// Volume common to the feed-bush grooves and the hopper opening (cut twice otherwise). At radius
// rho a groove's section is the set of angles phi_c(x) ± [phi(v*), phi(w/2)] of the profile
// points at that radius (v* > 0 beyond the groove bottom's centre), the hopper's the interval
// [acos(h/rho), pi - acos(h/rho)]; the overlap is ∫∫ rho |arc ∩ interval| drho dx.
double groove_hopper_overlap(const ExtruderParams& p) {
  const auto& b = p.barrel;
  const auto& g = b.grooves;
  const double x0 = std::max(0.0, p.hopper.position);
  const double x1 = std::min({p.hopper.position + p.hopper.length, b.grooves_length, b.length});
  if (!g.active() || x1 <= x0) return 0;
  const double R = b.diameter / 2, Rb = R + g.depth, hw = p.hopper.width / 2;
  const Helix h = bore_groove_helix(R, g);
  const double cb = h.cosb(), w2 = g.width / 2;
  // Angle of the profile point at offset v, radius rho, from the groove centre (in plane x).
  auto phi = [&](double rho, double v) {
    if (h.axial()) return std::asin(v / rho);
    const double L = std::hypot(h.a, h.c);
    return v * h.a / (L * h.c) + std::atan(v * cb / std::sqrt(rho * rho - v * v * cb * cb));
  };
  auto overlap_at = [&](double x) {
    double sum = 0;
    for (int k = 0; k < g.count; ++k) {
      const double centre = 2 * pi * k / g.count + (h.axial() ? 0.0 : x / h.c);
      const double d = std::remainder(centre - pi / 2, 2 * pi);  // relative to the hopper's axis
      auto arc = [&](double rho) {
        const double beta = pi / 2 - std::acos(hw / rho);  // hopper half-angle at rho
        const double v_lo = rho > Rb ? std::sqrt(rho * rho - Rb * Rb) / cb : 0.0;
        if (v_lo >= w2) return 0.0;
        const double lo = phi(rho, v_lo), hi = phi(rho, w2);
        auto seg = [&](double a0, double a1) { return std::max(0.0, std::min(a1, beta) - std::max(a0, -beta)); };
        return rho * (v_lo > 0 ? seg(d - hi, d - lo) + seg(d + lo, d + hi) : seg(d - hi, d + hi));
      };
      sum += integrate(arc, R, Rb) + integrate(arc, Rb, std::sqrt(Rb * Rb + w2 * w2 * cb * cb));
    }
    return sum;
  };
  return h.axial() ? overlap_at(x0) * (x1 - x0) : integrate(overlap_at, x0, x1);
}
}  // namespace

double bore_groove_section_area(double R, const GrooveParams& g) {
  if (!g.active()) return 0;
  // Between the bore and the profile's outer edge q = depth / 2 (flat in the profile).
  const Helix h = bore_groove_helix(R, g);
  return swept_section_area(h, g.width, on_cylinder(h, R), [&](double) { return g.depth / 2; });
}

double barrel_volume(const ExtruderParams& p) {
  const auto& b = p.barrel;
  const double R = b.diameter / 2, Ro = R + b.wall_thickness;
  const double hw = p.hopper.width / 2;
  // Hopper: the wall over |y| < w/2, z > 0: ∫ (sqrt(Ro^2 - y^2) - sqrt(R^2 - y^2)) dy per length.
  auto under_arc = [](double r, double y) { return y * std::sqrt(r * r - y * y) + r * r * std::asin(y / r); };
  const double hopper = p.hopper.length * (under_arc(Ro, hw) - under_arc(R, hw));
  const double grooves =
      b.grooves.count * bore_groove_section_area(R, b.grooves) * std::min(b.grooves_length, b.length);
  return pi * (Ro * Ro - R * R) * b.length - hopper - grooves + groove_hopper_overlap(p);
}

double screw_volume(const ExtruderParams& p) {
  const auto& s = p.screw;
  const double Rt = p.barrel.diameter / 2 - s.clearance;
  const double rf = root_radius(p, 0), rm = root_radius(p, s.length());
  const double root = pi * (rf * rf * s.zone_feed + rm * rm * s.zone_metering +
                            s.zone_compression * (rf * rf + rf * rm + rm * rm) / 3);
  // Flights: the path runs at the tip radius, so flight_width is the normal width at the tip.
  const Helix h{Rt, s.pitch / (2 * pi)};
  auto flight = [&](double x) {
    return swept_section_area(h, s.flight_width, on_cylinder(h, root_radius(p, x)), on_cylinder(h, Rt));
  };
  const double x1 = s.zone_feed, x2 = s.zone_feed + s.zone_compression;
  const double one = flight(0) * s.zone_feed + integrate(flight, x1, x2) + flight(x2) * s.zone_metering;
  return root + s.flights * one;
}

double screw_channel_volume(const ExtruderParams& p) {
  const auto& b = p.barrel;
  const double R = b.diameter / 2, Ls = p.screw.length();
  const double grooves = b.grooves.count * bore_groove_section_area(R, b.grooves) *
                         std::min(b.grooves_length, Ls);
  return pi * R * R * Ls + grooves - screw_volume(p);
}

}  // namespace meltsim::geometry::analytic
