#pragma once
// The apparatus ring's outer surface as the parameters define it (a cylinder with rectangular
// grooves swept along helices, or cut axially), for sphere contacts without its triangles: the
// pressed bed's contacts with the ring cost about a fifth of the meshed ring's (bench/README.md).
#include <meltsim/geometry/params.hpp>
#include <meltsim/solver/dem/exact_surface.hpp>

#include <cmath>
#include <cstdint>
#include <vector>

namespace meltsim::solver::dem {

// Body frame of the apparatus (geometry/params.hpp): the axis is x through (0, 0, -R), the ring
// spans |x| <= width / 2, groove k's centre line lies at angle 2 pi k / count + x / lead (from +z
// towards +y) at mid depth, lead = R / tan(helix angle). The groove's rectangular profile (width
// across, depth radially) lies in the plane normal to that centre line, as gmsh's Frenet sweep
// makes it (geometry/src/apparatus_gmsh.cpp).
//
// A sphere is looked at in the normal plane of the nearest groove's centre line that holds its
// centre: there the groove is the rectangle |v| < width / 2 above the floor u = -depth / 2, and
// the land the cylinder. The contacts follow MeshWall's rule: each face whose nearest point lies on
// it (the land, the floor, the two flanks; a sphere in the floor's corner touches floor and
// flank), each lip (the convex edge of land and flank) where it is the nearest point, and a
// centre inside the solid one contact, pushed out by the nearest face. The land's contacts are
// exact; the floor's and flanks' are taken in that plane and their normals from the swept
// surfaces' tangents, which leaves a distance error of order (depth x torsion)^2 x r (below 1e-9 m
// here; the 2 mm mesh departs from the cylinder by 3e-6 m).
class GroovedRing final : public ExactSurface {
 public:
  // Features (history keys): the land, then five per groove (floor, flank at -v and +v, lip at -v
  // and +v).
  GroovedRing(double radius, double width, const geometry::GrooveParams& grooves);

  // Whether the exact surface answers for a sphere at p (body frame): one that cannot reach the
  // ring's side faces (there the grooves run out, and the mesh answers).
  bool covers(const geometry::Vec3& p, double r) const override { return std::abs(p.x()) <= half_width_ - r; }
  std::size_t contacts(const geometry::Vec3& p, double r, std::vector<MeshContact>& out) const override;
  std::uint32_t features() const override { return 1 + 5 * std::uint32_t(grooves_); }

 private:
  double R_, half_width_;
  int grooves_ = 0;
  double pitch_ = 0;      // 2 pi / count
  double inv_lead_ = 0;   // 1 / lead (0: axial)
  double a_ = 0;          // the centre line's radius, R - depth / 2
  double half_w_ = 0;     // half the groove's width
  double floor_ = 0;      // u of the floor: -depth / 2
  double lip_ = 0;        // u of the lips
  double along_ = 1;      // lead / L, L = sqrt(lead^2 + a^2): the centre line's tangent's axial part
  double around_ = 0;     // a / L: its part around the axis
  double inv_L_ = 0;      // 1 / L (0: axial)
  double twist_ = 0;      // a / lead^2
};

}  // namespace meltsim::solver::dem
