#pragma once
// Axis-aligned boxes as exact surfaces (body frame): the apparatus' stamp is a solid box, its
// prechamber's inside a box cavity open at the top.
#include <meltsim/solver/dem/exact_surface.hpp>

namespace meltsim::solver::dem {

// A solid box [lo, hi]: a sphere touches its nearest point (a face, an edge or a corner: one
// contact), a centre inside is pushed out through the nearest face. Features: the 27 regions
// around the box (which side of each slab the centre is on).
class SolidBox final : public ExactSurface {
 public:
  SolidBox(const geometry::Vec3& lo, const geometry::Vec3& hi);
  bool covers(const geometry::Vec3&, double) const override { return true; }
  std::size_t contacts(const geometry::Vec3& p, double r, std::vector<MeshContact>& out) const override;
  std::uint32_t features() const override { return 27; }

 private:
  geometry::Vec3 lo_, hi_;
};

// The four side walls of the cavity |x - centre.x| <= half_x, |y - centre.y| <= half_y, for
// centres in it at least a radius above `floor` (the highest point of the walls' lower edges) and
// not above `top` (their rim): elsewhere the mesh answers. One contact per wall within reach (its
// corners are concave). Features: the four walls.
class BoxCavity final : public ExactSurface {
 public:
  BoxCavity(const geometry::Vec3& centre, double half_x, double half_y, double floor, double top);
  bool covers(const geometry::Vec3& p, double r) const override;
  std::size_t contacts(const geometry::Vec3& p, double r, std::vector<MeshContact>& out) const override;
  std::uint32_t features() const override { return 4; }

 private:
  geometry::Vec3 centre_;
  double half_x_, half_y_, floor_, top_;
};

}  // namespace meltsim::solver::dem
