// Checks of ExtruderParams that a schema cannot express (one size against another). Keys follow the
// scene file below `geometry` (the scene loader prefixes "geometry." and the key to the message).
#include <meltsim/geometry/params.hpp>

#include "format.hpp"

#include <cmath>
#include <numbers>
#include <string>
#include <utility>

namespace meltsim::geometry {

namespace {
using fmt_detail::deg;
using fmt_detail::mm;

void require_positive(double v, const std::string& key) {
  if (!(v > 0) || !std::isfinite(v)) throw ParameterError(key, "expected a length > 0, got " + mm(v));
}
}  // namespace

void validate(const ExtruderParams& p) {
  const auto& b = p.barrel;
  const auto& s = p.screw;
  const auto& g = b.grooves;
  const auto& h = p.hopper;
  constexpr double pi = std::numbers::pi;

  require_positive(b.diameter, "barrel.diameter");
  require_positive(b.length, "barrel.length");
  require_positive(b.wall_thickness, "barrel.wall_thickness");
  require_positive(s.pitch, "screw.pitch");
  require_positive(s.flight_width, "screw.flight_width");
  require_positive(s.clearance, "screw.clearance");
  require_positive(s.channel_depth_feed, "screw.channel_depth.feed");
  require_positive(s.channel_depth_metering, "screw.channel_depth.metering");
  require_positive(s.zone_feed, "screw.zones.feed");
  require_positive(s.zone_compression, "screw.zones.compression");
  require_positive(s.zone_metering, "screw.zones.metering");
  require_positive(h.length, "hopper.length");
  require_positive(h.width, "hopper.width");
  require_positive(p.mesh_size, "mesh.size");

  const double R = b.diameter / 2;
  if (s.flights < 1)
    throw ParameterError("screw.flights", "expected at least one flight, got " + std::to_string(s.flights));
  for (auto [depth, key] : {std::pair{s.channel_depth_feed, "screw.channel_depth.feed"},
                            {s.channel_depth_metering, "screw.channel_depth.metering"}})
    if (depth >= R)
      throw ParameterError(key, "the channel depth (" + mm(depth) + ") must be smaller than the bore radius (" +
                                    mm(R) + ")");
  if (s.clearance >= s.channel_depth_metering)
    throw ParameterError("screw.clearance", "the flight clearance (" + mm(s.clearance) +
                                                ") must be smaller than the metering channel depth (" +
                                                mm(s.channel_depth_metering) + ")");
  if (s.clearance >= s.channel_depth_feed)
    throw ParameterError("screw.clearance", "the flight clearance (" + mm(s.clearance) +
                                                ") must be smaller than the feed channel depth (" +
                                                mm(s.channel_depth_feed) + ")");
  if (s.flight_width >= s.pitch / s.flights)
    throw ParameterError("screw.flight_width", "the flight width (" + mm(s.flight_width) +
                                                   ") must be smaller than pitch / flights (" +
                                                   mm(s.pitch / s.flights) + ")");
  if (s.length() > b.length)
    throw ParameterError("screw.zones", "the zones (feed + compression + metering = " + mm(s.length()) +
                                            ") are longer than the barrel (" + mm(b.length) + ")");

  if (g.count < 0)
    throw ParameterError("barrel.grooves.count", "expected a count >= 0, got " + std::to_string(g.count));
  if (g.active()) {
    require_positive(g.width, "barrel.grooves.width");
    require_positive(g.depth, "barrel.grooves.depth");
    require_positive(b.grooves_length, "barrel.grooves.length");
    const bool helical = g.pattern == GroovePattern::helical;
    if (helical && (!(g.helix_angle >= 0) || g.helix_angle > 80 * pi / 180))
      throw ParameterError("barrel.grooves.helix_angle", "expected an angle in [0, 80 deg], got " + deg(g.helix_angle));
    // The groove bottom's outer corners must stay inside the wall.
    if (std::hypot(R + g.depth, g.width / 2) >= R + b.wall_thickness)
      throw ParameterError("barrel.grooves.depth", "grooves " + mm(g.depth) + " deep and " + mm(g.width) +
                                                       " wide cut through the barrel wall (" +
                                                       mm(b.wall_thickness) + ")");
    const double along_circumference = g.count * g.width / std::cos(helical ? g.helix_angle : 0.0);
    if (along_circumference >= pi * b.diameter)
      throw ParameterError("barrel.grooves.width", std::to_string(g.count) + " grooves " + mm(g.width) +
                                                       " wide take " + mm(along_circumference) +
                                                       " of the bore's circumference, which is only " +
                                                       mm(pi * b.diameter));
    if (b.grooves_length > b.length)
      throw ParameterError("barrel.grooves.length", "the grooved length (" + mm(b.grooves_length) +
                                                        ") is longer than the barrel (" + mm(b.length) + ")");
  }

  if (!(h.position >= 0))
    throw ParameterError("hopper.position", "the hopper opening starts before the barrel (at " + mm(h.position) + ")");
  if (h.position + h.length > b.length)
    throw ParameterError("hopper.length", "the hopper opening (" + mm(h.position) + " + " + mm(h.length) +
                                              ") reaches beyond the barrel's end (" + mm(b.length) + ")");
  if (h.width >= b.diameter)
    throw ParameterError("hopper.width", "the hopper opening (" + mm(h.width) +
                                             " wide) must be narrower than the bore (" + mm(b.diameter) + ")");
}

}  // namespace meltsim::geometry
