#pragma once
// Parameters of the parametric geometries, in SI units (m, rad). The scene loader fills these from
// the scene file; validate() checks what a schema cannot (one part against another) and throws
// ParameterError naming the offending key relative to `geometry.` (e.g. "ring.grooves.width").
#include <meltsim/geometry/types.hpp>

#include <stdexcept>
#include <string>
#include <vector>

namespace meltsim::geometry {

struct ParameterError : std::runtime_error {
  ParameterError(std::string key_path, const std::string& message)
      : std::runtime_error(message), key(std::move(key_path)) {}
  std::string key;  // path below `geometry`, e.g. "ring.grooves.depth"; what() is the message alone
};

enum class GroovePattern { none, axial, helical };

// Rectangular grooves, `count` of them evenly spaced around a cylinder.
// width: normal to the groove; depth: radial; helix_angle: between groove and axis (0 = axial).
struct GrooveParams {
  int count = 0;
  double width = 0;
  double depth = 0;
  GroovePattern pattern = GroovePattern::none;
  double helix_angle = 0;
  bool active() const { return pattern != GroovePattern::none && count > 0; }
};

// The melting apparatus of the paper (section 3). Frame: the ring's axis is x, at z = -ring radius,
// so the ring's top is the origin; the prechamber stands on it, z up.
struct ApparatusParams {
  struct Ring {
    double diameter = 0.300;
    double width = 0.040;            // along the axis
    double inner_diameter = 0.240;   // the bore (the ring is a rim on its hub)
    GrooveParams grooves;
  } ring;
  struct Prechamber {
    double width = 0.050;            // along y (the ring's circumferential direction)
    double depth = 0.030;            // along x (the ring's axis)
    double height = 0.120;           // above the ring's top
    double wall_thickness = 0.005;
    double gap = 0.0002;             // clearance between wall bottoms and the ring
  } prechamber;
  struct Stamp {
    double thickness = 0.010;
    double position = 0.120;         // height of the stamp's lower face above the ring's top
  } stamp;
  double mesh_size = 0.002;
};

// A single-screw extruder. Frame: the screw axis is x, from x = 0 (feed end) along +x; z up.
struct ExtruderParams {
  struct Barrel {
    double diameter = 0.030;         // bore
    double length = 0.600;
    double wall_thickness = 0.010;
    GrooveParams grooves;            // grooved feed bush in the bore, from x = 0
    double grooves_length = 0.100;
  } barrel;
  struct Screw {
    double pitch = 0.030;
    double flight_width = 0.003;     // normal to the flight
    double clearance = 0.0003;       // flight tip to barrel
    double channel_depth_feed = 0.0045;
    double channel_depth_metering = 0.0015;
    double zone_feed = 0.240;
    double zone_compression = 0.180;
    double zone_metering = 0.180;
    int flights = 1;
    double length() const { return zone_feed + zone_compression + zone_metering; }
  } screw;
  struct Hopper {
    double length = 0.045;           // opening along x
    double width = 0.025;            // opening across (y)
    double position = 0.010;         // x of the opening's upstream edge
  } hopper;
  double mesh_size = 0.002;
};

// An axis-aligned box of plane walls (verification scenes).
struct BoxParams {
  Vec3 size{0.1, 0.1, 0.1};
  Vec3 origin{0, 0, 0};
};

void validate(const ApparatusParams& p);
void validate(const ExtruderParams& p);
void validate(const BoxParams& p);

}  // namespace meltsim::geometry
