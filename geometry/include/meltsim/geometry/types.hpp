#pragma once
// Small value types shared by the geometry module and everything above it.
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products
#include <array>
#include <cstdint>

namespace meltsim::geometry {

using Vec3 = Eigen::Vector3d;

struct Aabb {
  Vec3 lo{Vec3::Constant(1e300)};
  Vec3 hi{Vec3::Constant(-1e300)};
  void expand(const Vec3& p) { lo = lo.cwiseMin(p); hi = hi.cwiseMax(p); }
  bool empty() const { return (hi.array() < lo.array()).any(); }
  Vec3 size() const { return hi - lo; }
};

}  // namespace meltsim::geometry
