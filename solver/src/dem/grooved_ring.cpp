#include <meltsim/solver/dem/grooved_ring.hpp>

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace meltsim::solver::dem {

using geometry::Vec3;

GroovedRing::GroovedRing(double radius, double width, const geometry::GrooveParams& g)
    : R_(radius), half_width_(width / 2) {
  if (!(radius > 0) || !(width > 0)) throw std::invalid_argument("GroovedRing: radius and width must be positive");
  if (!g.active()) return;
  if (!(g.width > 0) || !(g.depth > 0) || g.depth >= radius)
    throw std::invalid_argument("GroovedRing: a groove needs a positive width and a depth below the radius");
  grooves_ = g.count;
  pitch_ = 2 * std::numbers::pi / g.count;
  a_ = R_ - g.depth / 2;
  half_w_ = g.width / 2;
  floor_ = -g.depth / 2;
  if (g.pattern == geometry::GroovePattern::helical && g.helix_angle != 0) {
    const double lead = R_ / std::tan(g.helix_angle);
    const double L = std::hypot(lead, a_);
    inv_lead_ = 1 / lead;
    along_ = lead / L, around_ = a_ / L, inv_L_ = 1 / L;
    twist_ = a_ / (lead * lead);
  }
  lip_ = std::sqrt(R_ * R_ - half_w_ * half_w_ * along_ * along_) - a_;
}

namespace {

// sin and cos of |e| <= 0.3 by their Taylor series (to e^11 and e^12: errors below 1e-14), a few
// times faster than the library's.
void sin_cos_small(double e, double& s, double& c) {
  const double e2 = e * e;
  s = e * (1 + e2 * (-1.0 / 6 + e2 * (1.0 / 120 + e2 * (-1.0 / 5040 + e2 * (1.0 / 362880 + e2 * (-1.0 / 39916800))))));
  c = 1 + e2 * (-0.5 + e2 * (1.0 / 24 + e2 * (-1.0 / 720 + e2 * (1.0 / 40320 + e2 * (-1.0 / 3628800 +
      e2 * (1.0 / 479001600))))));
}

// The angle eps between a point at radius rho and the foot of its normal plane on the centre line,
// (eps - delta) + k sin eps = 0 with k = twist rho (delta: its angle from the centre line at the
// same x; |eps| <= |delta|). The linearised root delta / (1 + k) is within k |delta|^3 / 6 of it;
// three Newton steps from there reach round-off for any helix angle up to 80 deg. Returns sin eps
// and cos eps.
void section_angle(double delta, double k, double& s, double& c) {
  const bool small = std::abs(delta) <= 0.3;  // else (few grooves round a ring) the library's
  double eps = delta / (1 + k);
  for (int n = 0; n <= 3; ++n) {
    if (small) sin_cos_small(eps, s, c);
    else s = std::sin(eps), c = std::cos(eps);
    if (n == 3) break;
    eps -= (eps - delta + k * s) / (1 + k * c);
  }
}

}  // namespace

std::size_t GroovedRing::contacts(const Vec3& p, double r, std::vector<MeshContact>& out) const {
  const double Y = p.y(), Z = p.z() + R_;
  const double rho2 = Y * Y + Z * Z;
  if (rho2 >= (R_ + r) * (R_ + r)) return 0;
  const double rho = std::sqrt(rho2);
  const Vec3 radial(0, Y / rho, Z / rho);
  const Vec3 on_land(p.x(), R_ * radial.y(), R_ * radial.z() - R_);
  const std::size_t before = out.size();
  if (grooves_ == 0) {  // the cylinder alone; a centre inside is pushed out the same way
    out.push_back({first_, on_land, radial, r - (rho - R_)});
    return 1;
  }
  const double theta = std::atan2(Y, Z);
  const double psi = theta - p.x() * inv_lead_;
  const double k = std::round(psi / pitch_);
  const double delta = psi - k * pitch_;
  const int groove = int(((long long)k % grooves_ + grooves_) % grooves_);
  const std::uint32_t base = first_ + 1 + 5 * std::uint32_t(groove);

  // Most contacts are on the land away from the grooves: there a bound on |v| (below) from the
  // linearised root, without the sines, says that no groove is within reach.
  const double k_rho = twist_ * rho;
  const double low = std::abs(delta) / (1 + k_rho) - k_rho * std::abs(delta * delta * delta) / 6;  // <= |eps|
  if (low > 0 && rho * (low - low * low * low / 6) / along_ >= half_w_ + r && rho >= R_ - r) {
    out.push_back({first_, on_land, radial, r - (rho - R_)});
    return 1;
  }
  // p in the normal plane of the centre line at angle phi = theta - eps: p = c + u rad + v B.
  double se, ce;
  section_angle(delta, k_rho, se, ce);
  const double st = Y / rho, ct = Z / rho;
  const double s = st * ce - ct * se, c = ct * ce + st * se;  // sin phi, cos phi
  const Vec3 rad(0, s, c), around(0, c, -s);
  const Vec3 tangent(along_, around_ * c, -around_ * s);
  const Vec3 B(around_, -along_ * c, along_ * s);
  const double u = rho * ce - a_;
  const double v = -rho * se / along_;
  // Beyond a radius of the groove's edges only the land can touch (the centre outside the solid or
  // in it).
  if (std::abs(v) >= half_w_ + r && rho >= R_ - r) {
    out.push_back({first_, on_land, radial, r - (rho - R_)});
    return 1;
  }
  // Where the land's nearest point (straight out or in from p) lies across the groove.
  double se_land, ce_land;
  section_angle(delta, twist_ * R_, se_land, ce_land);
  const double v_land = -R_ * se_land / along_;

  const bool in_groove = std::abs(v) < half_w_ && u >= floor_;
  if (rho < R_ && !in_groove) {
    // The centre is inside the solid: one contact, out through the nearest face.
    const double to_land = R_ - rho;
    const double beyond = std::abs(v) - half_w_;  // how far past a flank's plane
    if (std::abs(v) < half_w_) {                   // under the floor
      out.push_back({base, p + (floor_ - u) * rad, rad, r + (floor_ - u)});
    } else if (u >= floor_ && beyond < to_land) {
      const double j = v > 0 ? 1 : -1;
      out.push_back({base + (j > 0 ? 2u : 1u), p - beyond * j * B, -j * B, r + beyond});
    } else {
      out.push_back({first_, on_land, radial, r + to_land});
    }
    return 1;
  }
  // The land, where the nearest point of the cylinder is on it.
  if (rho >= R_ && rho - R_ < r && std::abs(v_land) >= half_w_) out.push_back({first_, on_land, radial, r - (rho - R_)});
  if (in_groove) {
    // The floor.
    const double height = u - floor_;
    if (height < r) {
      const Vec3 t = tangent + inv_L_ * (floor_ * around + v * along_ * rad);
      Vec3 n = t.cross(B).normalized();
      if (n.dot(rad) < 0) n = -n;
      out.push_back({base, p - height * rad, n, r - height});
    }
    // The flanks, up to the lips.
    if (u <= lip_) {
      for (double j : {-1.0, 1.0}) {
        const double gap = half_w_ - j * v;
        if (gap >= r) continue;
        const Vec3 t = tangent + inv_L_ * (u * around + j * half_w_ * along_ * rad);
        Vec3 n = t.cross(rad).normalized();
        if (n.dot(B) * j > 0) n = -n;  // into the groove
        out.push_back({base + (j > 0 ? 2u : 1u), p + gap * j * B, n, r - gap});
      }
    }
  }
  // The lips, where they are the nearest point: above the lip's height, on the groove's side of the
  // flank's plane (below the land) or of the land's normal through the lip (above it).
  if (u > lip_) {
    for (double j : {-1.0, 1.0}) {
      if (!(rho >= R_ ? j * v_land < half_w_ : j * v < half_w_)) continue;
      const double du = u - lip_, dv = v - j * half_w_;
      if (du * du + dv * dv >= r * r) continue;
      // The lip's point in this plane is not quite the nearest: the lip runs along the centre line
      // but also climbs and turns with it (by half the width and the lip's height over L). One
      // Newton step along the lip takes the offset square to it.
      const Vec3 along_lip = (tangent + inv_L_ * (lip_ * around + j * half_w_ * along_ * rad)).normalized();
      Vec3 offset = du * rad + dv * B;
      offset -= offset.dot(along_lip) * along_lip;
      const double d = offset.norm();
      if (!(d < r)) continue;
      out.push_back({base + (j > 0 ? 4u : 3u), p - offset, offset / d, r - d});
    }
  }
  return out.size() - before;
}

}  // namespace meltsim::solver::dem
