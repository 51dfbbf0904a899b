// Checks of ExtruderParams that a schema cannot express (one size against another).
#include <meltsim/geometry/params.hpp>

#include <cmath>
#include <cstdio>
#include <numbers>

namespace meltsim::geometry {

namespace {
std::string mm(double metres) {
  char b[48];
  std::snprintf(b, sizeof b, "%g mm", metres * 1e3);
  return b;
}
std::string deg(double radians) {
  char b[48];
  std::snprintf(b, sizeof b, "%g deg", radians * 180 / std::numbers::pi);
  return b;
}
[[noreturn]] void fail(const std::string& key, const std::string& message) {
  throw ParameterError(key, key + ": " + message);
}
void require_positive(double v, const std::string& key, const char* what) {
  if (!(v > 0)) fail(key, std::string(what) + " must be positive (got " + mm(v) + ")");
}
}  // namespace

void validate(const ExtruderParams& p) {
  const auto& b = p.barrel;
  const auto& s = p.screw;
  const auto& g = b.grooves;
  const auto& h = p.hopper;

  require_positive(b.diameter, "barrel.diameter", "the bore diameter");
  require_positive(b.length, "barrel.length", "the barrel length");
  require_positive(b.wall_thickness, "barrel.wall_thickness", "the barrel wall thickness");
  require_positive(s.pitch, "screw.pitch", "the flight pitch");
  require_positive(s.flight_width, "screw.flight_width", "the flight width");
  require_positive(s.clearance, "screw.clearance", "the flight clearance");
  require_positive(s.channel_depth_feed, "screw.channel_depth_feed", "the feed channel depth");
  require_positive(s.channel_depth_metering, "screw.channel_depth_metering", "the metering channel depth");
  require_positive(s.zone_feed, "screw.zone_feed", "the feed zone length");
  require_positive(s.zone_compression, "screw.zone_compression", "the compression zone length");
  require_positive(s.zone_metering, "screw.zone_metering", "the metering zone length");
  require_positive(h.length, "hopper.length", "the hopper opening length");
  require_positive(h.width, "hopper.width", "the hopper opening width");
  require_positive(p.mesh_size, "mesh_size", "the mesh size");

  const double R = b.diameter / 2;
  if (s.flights < 1)
    fail("screw.flights", "the screw needs at least one flight (got " + std::to_string(s.flights) + ")");
  if (s.channel_depth_feed >= R)
    fail("screw.channel_depth_feed", "the feed channel depth (" + mm(s.channel_depth_feed) +
                                         ") must be smaller than the bore radius (" + mm(R) + ")");
  if (s.channel_depth_metering >= R)
    fail("screw.channel_depth_metering", "the metering channel depth (" + mm(s.channel_depth_metering) +
                                             ") must be smaller than the bore radius (" + mm(R) + ")");
  if (s.clearance >= s.channel_depth_metering)
    fail("screw.clearance", "the flight clearance (" + mm(s.clearance) +
                                ") must be smaller than the metering channel depth (" +
                                mm(s.channel_depth_metering) + ")");
  if (s.clearance >= s.channel_depth_feed)
    fail("screw.clearance", "the flight clearance (" + mm(s.clearance) +
                                ") must be smaller than the feed channel depth (" + mm(s.channel_depth_feed) + ")");
  if (s.flight_width >= s.pitch / s.flights)
    fail("screw.flight_width", "the flight width (" + mm(s.flight_width) + ") must be smaller than pitch / flights (" +
                                   mm(s.pitch / s.flights) + ")");
  if (s.length() > b.length)
    fail("screw.zones", "the zones (feed + compression + metering = " + mm(s.length()) +
                            ") are longer than the barrel (" + mm(b.length) + ")");

  if (g.count < 0) fail("barrel.grooves.count", "the groove count must not be negative (got " + std::to_string(g.count) + ")");
  if (!(g.helix_angle >= 0 && g.helix_angle <= 80 * std::numbers::pi / 180))
    fail("barrel.grooves.helix_angle", "the groove helix angle (" + deg(g.helix_angle) + ") must lie in [0, 80 deg]");
  if (g.count > 0) {
    require_positive(g.depth, "barrel.grooves.depth", "the groove depth");
    require_positive(g.width, "barrel.grooves.width", "the groove width");
    require_positive(b.grooves_length, "barrel.grooves_length", "the grooved length");
    // The groove's outer corners (at the bottom's edges) must stay inside the wall.
    const double corner = std::hypot(R + g.depth, g.width / 2);
    if (corner >= R + b.wall_thickness)
      fail("barrel.grooves.depth", "the grooves (depth " + mm(g.depth) + ", width " + mm(g.width) +
                                       ") cut through the barrel wall (" + mm(b.wall_thickness) + ")");
    const double angle = g.pattern == GroovePattern::helical ? g.helix_angle : 0.0;
    const double occupied = g.count * g.width / std::cos(angle);
    if (occupied >= std::numbers::pi * b.diameter)
      fail("barrel.grooves.width", std::to_string(g.count) + " grooves of width " + mm(g.width) +
                                       " do not fit around the bore (they need " + mm(occupied) +
                                       " of its " + mm(std::numbers::pi * b.diameter) + " circumference)");
    if (b.grooves_length > b.length)
      fail("barrel.grooves_length", "the grooved length (" + mm(b.grooves_length) +
                                        ") is longer than the barrel (" + mm(b.length) + ")");
  }

  if (h.position < 0)
    fail("hopper.position", "the hopper opening starts before the barrel (position " + mm(h.position) + ")");
  if (h.position + h.length > b.length)
    fail("hopper.length", "the hopper opening (" + mm(h.position) + " + " + mm(h.length) +
                              ") reaches beyond the barrel end (" + mm(b.length) + ")");
  if (h.width >= b.diameter)
    fail("hopper.width", "the hopper opening width (" + mm(h.width) + ") must be smaller than the bore diameter (" +
                             mm(b.diameter) + ")");
}

}  // namespace meltsim::geometry
