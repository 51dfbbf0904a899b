#pragma once
// Volumes computed from the parameters alone (no mesh), to check the meshes against.
#include <meltsim/geometry/params.hpp>

namespace meltsim::geometry::analytic {

// Cross-section (perpendicular to the cylinder axis) of one groove cut into a cylinder of radius
// `radius` (outer surface; grooves cut inward) -- exact for the Frenet sweep of the rectangular
// groove profile along a helix, and for an axial slot. By helical symmetry every axial section of
// the groove has this area, so a groove of axial length W has volume area * W.
double groove_section_area(double radius, const GrooveParams& g);
// Same for grooves cut outward into a bore of radius `radius` (the extruder's feed bush).
double bore_groove_section_area(double radius, const GrooveParams& g);

double ring_volume(const ApparatusParams& p);
double prechamber_volume(const ApparatusParams& p);
double stamp_volume(const ApparatusParams& p);
double apparatus_fluid_volume_smooth(const ApparatusParams& p);  // exact only without grooves

// The extruder's parts as build_extruder constructs them (exact up to quadrature).
double barrel_volume(const ExtruderParams& p);         // tube - feed-bush grooves - hopper opening
double screw_volume(const ExtruderParams& p);          // root + flights, x in [0, screw length]
double screw_channel_volume(const ExtruderParams& p);  // the fluid: bore (+ grooves) - screw

}  // namespace meltsim::geometry::analytic
