#include <meltsim/geometry/params.hpp>

#include "format.hpp"

#include <cmath>
#include <numbers>

namespace meltsim::geometry {

using fmt_detail::deg;
using fmt_detail::mm;

namespace {
void require_positive(double v, const std::string& key) {
  if (!(v > 0) || !std::isfinite(v))
    throw ParameterError(key, "expected a length > 0, got " + mm(v));
}
}  // namespace

void validate(const ApparatusParams& p) {
  const auto& r = p.ring;
  const auto& g = r.grooves;
  const auto& c = p.prechamber;
  require_positive(r.diameter, "ring.diameter");
  require_positive(r.width, "ring.width");
  require_positive(r.inner_diameter, "ring.inner_diameter");
  if (r.inner_diameter >= r.diameter)
    throw ParameterError("ring.inner_diameter", "the bore (" + mm(r.inner_diameter) +
                                                    ") must be smaller than the ring diameter (" +
                                                    mm(r.diameter) + ")");
  if (g.count < 0)
    throw ParameterError("ring.grooves.count", "expected a count >= 0, got " +
                                                   std::to_string(g.count));
  if (g.active()) {
    require_positive(g.width, "ring.grooves.width");
    require_positive(g.depth, "ring.grooves.depth");
    const double R = r.diameter / 2, rim = R - r.inner_diameter / 2;
    if (g.depth >= R)
      throw ParameterError("ring.grooves.depth", mm(g.depth) +
                                                     " is not smaller than the ring radius (" + mm(R) + ")");
    if (g.depth >= rim)
      throw ParameterError("ring.grooves.depth", mm(g.depth) +
                                                     " cuts through the rim (ring radius - bore radius = " +
                                                     mm(rim) + ")");
    if (g.pattern == GroovePattern::helical &&
        (!(g.helix_angle >= 0) || g.helix_angle > 80 * std::numbers::pi / 180))
      throw ParameterError("ring.grooves.helix_angle", "expected an angle in [0, 80 deg], got " + deg(g.helix_angle));
    const double along_circumference = g.count * g.width / std::cos(g.pattern == GroovePattern::helical ? g.helix_angle : 0.0);
    const double circumference = std::numbers::pi * r.diameter;
    if (along_circumference >= circumference)
      throw ParameterError("ring.grooves.width",
                           "" + std::to_string(g.count) + " grooves " + mm(g.width) +
                               " wide take " + mm(along_circumference) +
                               " of the ring's circumference, which is only " + mm(circumference));
  }
  require_positive(c.width, "prechamber.width");
  require_positive(c.depth, "prechamber.depth");
  require_positive(c.height, "prechamber.height");
  require_positive(c.wall_thickness, "prechamber.wall_thickness");
  if (!(c.gap >= 0))
    throw ParameterError("prechamber.gap", "expected a length >= 0, got " + mm(c.gap));
  if (c.depth > r.width)
    throw ParameterError("prechamber.depth", "the channel (" + mm(c.depth) +
                                                 " along the ring's axis) is wider than the ring (" +
                                                 mm(r.width) + "), granules would fall past it");
  if (c.width + 2 * c.wall_thickness >= r.diameter)
    throw ParameterError("prechamber.width", "the channel with its walls (" +
                                                 mm(c.width + 2 * c.wall_thickness) +
                                                 ") does not fit on the ring (diameter " + mm(r.diameter) + ")");
  require_positive(p.stamp.thickness, "stamp.thickness");
  if (!(p.stamp.position > 0) || p.stamp.position > c.height)
    throw ParameterError("stamp.position", "expected a height in (0, " + mm(c.height) +
                                               "] (the prechamber's height), got " + mm(p.stamp.position));
  require_positive(p.mesh_size, "mesh.size");
  if (p.mesh_size > c.depth / 2)
    throw ParameterError("mesh.size", mm(p.mesh_size) +
                                          " is too coarse for the prechamber (at most half its depth, " +
                                          mm(c.depth / 2) + ")");
}

void validate(const BoxParams& p) {
  const char* axis[3] = {"size[0]", "size[1]", "size[2]"};
  for (int i = 0; i < 3; ++i)
    if (!(p.size[i] > 0) || !std::isfinite(p.size[i]))
      throw ParameterError(axis[i], "expected a length > 0, got " + mm(p.size[i]));
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(p.origin[i]))
      throw ParameterError("origin", "expected finite coordinates");
}

}  // namespace meltsim::geometry
