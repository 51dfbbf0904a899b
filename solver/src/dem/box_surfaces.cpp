#include <meltsim/solver/dem/box_surfaces.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace meltsim::solver::dem {

using geometry::Vec3;

SolidBox::SolidBox(const Vec3& lo, const Vec3& hi) : lo_(lo), hi_(hi) {
  if (!((hi - lo).array() > 0).all()) throw std::invalid_argument("SolidBox: hi must exceed lo on every axis");
}

std::size_t SolidBox::contacts(const Vec3& p, double r, std::vector<MeshContact>& out) const {
  const Vec3 q = p.cwiseMax(lo_).cwiseMin(hi_);
  const Vec3 d = p - q;
  const double d2 = d.squaredNorm();
  if (d2 >= r * r) return 0;
  std::uint32_t region = 0;
  for (int a = 0; a < 3; ++a) region = 3 * region + (p[a] < lo_[a] ? 0 : p[a] > hi_[a] ? 2 : 1);
  if (d2 > 0) {
    const double dist = std::sqrt(d2);
    out.push_back({first_ + region, q, d / dist, r - dist});
    return 1;
  }
  // Inside: out through the nearest face.
  int axis = 0, side = 0;
  double depth = INFINITY;
  for (int a = 0; a < 3; ++a)
    for (int s = 0; s < 2; ++s) {
      const double to_face = s ? hi_[a] - p[a] : p[a] - lo_[a];
      if (to_face < depth) depth = to_face, axis = a, side = s;
    }
  Vec3 n = Vec3::Zero(), at = p;
  n[axis] = side ? 1 : -1;
  at[axis] = side ? hi_[axis] : lo_[axis];
  // the region of the face's outside, as a centre just out through it would be
  std::uint32_t face = 0;
  for (int a = 0; a < 3; ++a) face = 3 * face + (a == axis ? (side ? 2 : 0) : 1);
  out.push_back({first_ + face, at, n, r + depth});
  return 1;
}

BoxCavity::BoxCavity(const Vec3& centre, double half_x, double half_y, double floor, double top)
    : centre_(centre), half_x_(half_x), half_y_(half_y), floor_(floor), top_(top) {
  if (!(half_x > 0) || !(half_y > 0) || !(top > floor)) throw std::invalid_argument("BoxCavity: an empty cavity");
}

bool BoxCavity::covers(const Vec3& p, double r) const {
  const Vec3 d = p - centre_;
  return std::abs(d.x()) <= half_x_ && std::abs(d.y()) <= half_y_ && p.z() >= floor_ + r && p.z() <= top_;
}

std::size_t BoxCavity::contacts(const Vec3& p, double r, std::vector<MeshContact>& out) const {
  const Vec3 d = p - centre_;
  std::size_t n = 0;
  const double half[2] = {half_x_, half_y_};
  for (int a = 0; a < 2; ++a)
    for (int s = 0; s < 2; ++s) {
      const double gap = half[a] + (s ? -d[a] : d[a]);  // from the wall at -half (s = 0) or +half
      if (gap >= r) continue;
      Vec3 normal = Vec3::Zero(), at = p;
      normal[a] = s ? -1 : 1;
      at[a] = centre_[a] + (s ? half[a] : -half[a]);
      out.push_back({first_ + std::uint32_t(2 * a + s), at, normal, r - gap});
      ++n;
    }
  return n;
}

}  // namespace meltsim::solver::dem
