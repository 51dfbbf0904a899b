#pragma once
// The fluid phase of a run on its Cartesian grid: which part of each cell is open (not inside a
// wall part, in the part's current pose), where the particles are (void fraction), the melt and
// where it leaves (outlets). Exchanged with the DEM every coupling interval.
#include <meltsim/geometry/surface_query.hpp>
#include <meltsim/solver/dem/motion.hpp>
#include <meltsim/solver/dem/particles.hpp>
#include <meltsim/solver/fluid/grid.hpp>
#include <meltsim/solver/fluid/melt_field.hpp>

#include <string>
#include <vector>

namespace meltsim::solver::fluid {

struct FluidSettings {
  Grid grid;
  double melt_density = 0;  // kg/m^3
  geometry::Vec3 gravity = geometry::Vec3::Zero();
  int subsamples = 2;       // per direction, for the open fraction of a cell
  struct Box {
    geometry::Aabb box;
    double alpha = 1;
  };
  std::vector<Box> initial_melt;         // melt there at the start (alpha_melt of the open room)
  std::vector<geometry::Aabb> outlets;   // cells whose centre lies in one remove the melt reaching them
};

// A wall part as the fluid sees it: its closed mesh (body frame), the motion that places it, and
// for plane walls the half space that is solid.
struct FluidSolid {
  const geometry::SurfaceQuery* query = nullptr;  // null for a plane
  const dem::RigidMotion* motion = nullptr;       // null: fixed
  geometry::Aabb body_box;                        // the mesh's bounds in its body frame
  int axis = -1;                                  // a plane: coordinate `axis` beyond position is solid
  double position = 0;
  int sign = 1;                                   // +1: x[axis] < position is solid
};

class FluidSystem {
 public:
  FluidSystem(FluidSettings settings, std::vector<FluidSolid> solids);

  // One exchange with the DEM: the open fraction follows moving parts, the void fraction the
  // particles, then the melt settles and drains. Throws std::runtime_error when the melt has no room.
  void couple(const dem::Particles& p);
  // Melt (kg) formed at `where` (the particle's centre).
  void add_melt(const geometry::Vec3& where, double kg);

  const Grid& grid() const { return settings_.grid; }
  const std::vector<float>& open_fraction() const { return open_; }
  const std::vector<double>& void_fraction() const { return eps_; }
  const std::vector<std::uint8_t>& outlet() const { return outlet_; }
  const MeltField& melt() const { return melt_; }
  std::size_t open_cells() const;     // cells at least half open
  double open_volume() const;         // m^3 of the grid not inside walls
  std::size_t mask_updates() const { return mask_updates_; }

 private:
  void update_open_fraction(bool all);
  bool solid_at(const geometry::Vec3& x) const;

  FluidSettings settings_;
  std::vector<FluidSolid> solids_;
  std::vector<float> open_;
  std::vector<double> solid_volume_, eps_;
  std::vector<std::uint8_t> outlet_;
  MeltField melt_;
  // Per moving solid, where a few of its body points were when the open fraction was last computed.
  std::vector<std::array<geometry::Vec3, 8>> placed_;
  std::vector<geometry::Aabb> regions_;  // scratch: what moved parts cover
  std::size_t mask_updates_ = 0;
};

}  // namespace meltsim::solver::fluid
