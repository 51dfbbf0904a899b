#pragma once
// The fluid phase of a run on its Cartesian grid: which part of each cell is open (not inside a
// wall part, in the part's current pose), where the particles are (void fraction), the melt and
// where it leaves (outlets). Exchanged with the DEM every coupling interval.
#include <meltsim/geometry/surface_query.hpp>
#include <meltsim/solver/dem/motion.hpp>
#include <meltsim/solver/dem/particles.hpp>
#include <meltsim/solver/fluid/drag.hpp>
#include <meltsim/solver/fluid/flow_coupling.hpp>
#include <meltsim/solver/fluid/fluid_energy.hpp>
#include <meltsim/solver/fluid/grid.hpp>
#include <meltsim/solver/fluid/melt_field.hpp>

#include <memory>
#include <string>
#include <vector>

namespace meltsim::solver {
class StateArchive;
}

namespace meltsim::solver::fluid {

struct FluidSettings {
  Grid grid;
  FluidProperties properties;
  double initial_temperature = 293.15;    // K, the gas at the start
  double reference_temperature = 293.15;  // K, of the energy books
  geometry::Vec3 gravity = geometry::Vec3::Zero();
  int subsamples = 2;       // per direction, for the open fraction of a cell
  struct Box {
    geometry::Aabb box;
    double alpha = 1;
  };
  std::vector<Box> initial_melt;         // melt there at the start (alpha_melt of the open room)
  std::vector<geometry::Aabb> outlets;   // cells whose centre lies in one remove the melt reaching them
  std::string drag = "gidaspow";         // physics.fluid.drag
  // physics.fluid.mode: "static" (air at rest, melt stays where it forms and spills into the lowest
  // connected cells) or "flow" (the melt/air flow is solved: FlowCoupling)
  std::string mode = "static";
  double surface_tension = 0;            // N/m, melt-air (flow mode)
};

// A wall part as the fluid sees it: its closed mesh (body frame), the motion that places it, and
// for plane walls the half space that is solid.
struct FluidSolid {
  const geometry::SurfaceQuery* query = nullptr;  // null for a plane
  const dem::RigidMotion* motion = nullptr;       // null: fixed
  // The closed mesh in its body frame: read only while the FluidSystem is built, for the cells a
  // turning part can change (swept_cells.hpp); null leaves every cell it covers to be recomputed.
  const geometry::TriangleMesh* mesh = nullptr;
  geometry::Aabb body_box;                        // the mesh's bounds in its body frame
  int axis = -1;                                  // a plane: coordinate `axis` beyond position is solid
  double position = 0;
  int sign = 1;                                   // +1: x[axis] < position is solid
  double temperature = 293.15;                    // K; NaN: adiabatic
  std::size_t wall = 0;                           // the DEM's wall index of the part (for messages)
};

// A sphere (centre x, radius r) whose centre lies inside a wall part deeper than r: no contact
// reaches it there to push it back out (a part's triangles are one-sided within the radius). The
// parts as the fluid sees them; a run without fluid keeps the same list for this test alone.
struct BuriedIn {
  int solid = -1;        // index of the part among `solids`; -1: none
  std::size_t wall = 0;  // its DEM wall index
  double depth = 0;      // m from the centre to the part's surface
};
BuriedIn find_buried(const std::vector<FluidSolid>& solids, const geometry::Vec3& x, double r);

class FluidSystem {
 public:
  FluidSystem(FluidSettings settings, std::vector<FluidSolid> solids);

  // One exchange with the DEM, `dt` since the last: the open fraction follows moving parts, the
  // void fraction the particles, the melt settles and drains (static) or flows (flow: the melt/air
  // flow over dt, then cells over-full by the solver's tolerance or a moved wall spill and outlets
  // drain), heat is conducted. Throws std::runtime_error when the melt has no room.
  void couple(const dem::Particles& p, double dt);
  // Melt (kg) formed at `where` (the particle's centre).
  void add_melt(const geometry::Vec3& where, double kg);
  // Heat (J) a particle at `where` gave to the fluid (convection), and the fluid temperature there.
  void add_heat(const geometry::Vec3& where, double joules);
  double temperature_at(const geometry::Vec3& where) const;
  // The gas temperature each particle should exchange with over the next thermal update: its
  // cell's temperature after an implicit (backward Euler) exchange with every particle in it,
  // (C T + sum G_i T_i) / (C + sum G_i), with G_i (J/K) the particle's convective conductance times
  // the interval. Between the cell's and the particles' temperatures however small the cell: an
  // explicit exchange with a cell nearly closed by walls or particles overshoots and grows.
  void exchange_temperatures(const dem::Particles& p, const std::vector<double>& conductance_dt,
                             std::vector<double>& gas_temperature);
  // The fluid's forces on the particles until the next coupling: the drag rate c / m of each
  // particle from its cell's mixture and void fraction (static: towards rest; flow: towards its
  // cell's fluid velocity, Particles::fluid_v*), and buoyancy (the hydrostatic pressure gradient
  // of the cell's mixture, -rho_f V_p g). Collects the heat of the drag since the last call
  // (Particles::drag_loss) into the particles (Particles::heat): the shear is in the film around
  // the granule, and a cell's gas and melt can be a thousandth of a granule's heat capacity where
  // walls and particles nearly close it (a source there would heat it by thousands of kelvin).
  void particle_forces(dem::Particles& p);
  // The drag heat of particle i now, into its cell's fluid (before it melts away).
  void collect_drag_heat(dem::Particles& p, std::size_t i);
  double drag_heat_to_particles() const { return drag_heat_particles_; }  // J so far

  // A sphere (centre x, radius r) whose centre lies inside one of the fluid's solids deeper than r
  // (find_buried, below).
  BuriedIn buried(const geometry::Vec3& x, double r) const { return find_buried(solids_, x, r); }

  const Grid& grid() const { return settings_.grid; }
  const std::vector<float>& open_fraction() const { return open_; }
  const std::vector<double>& void_fraction() const { return eps_; }
  const std::vector<std::uint8_t>& outlet() const { return outlet_; }
  const MeltField& melt() const { return melt_; }
  const FluidEnergy& energy() const { return energy_; }
  std::size_t open_cells() const;     // cells at least half open
  double open_volume() const;         // m^3 of the grid not inside walls
  std::size_t mask_updates() const { return mask_updates_; }
  const FlowCoupling* flow() const { return flow_.get(); }  // null in mode static

  // Saves or restores what this carries from one step to the next (checkpoints).
  void checkpoint(StateArchive& ar);

 private:
  bool update_open_fraction(bool all);  // true when it recomputed cells
  void couple_flow(const dem::Particles& p, double dt);
  // Melt beyond the room open x eps x V of a cell spills, outlets drain; the energy follows.
  // `rehome`: melt in the flow's solid cells first moves to the nearest fluid cell (it may have
  // no open neighbour to spill into).
  void settle_melt(const std::vector<float>& open, const std::vector<double>& eps, bool rehome = false);
  int solid_at(const geometry::Vec3& x) const;  // the solid there, -1 none
  std::size_t cell_at(const geometry::Vec3& x) const;  // nearest cell (clamped)
  std::size_t fluid_cell_near(const geometry::Vec3& x) const;  // that cell, or the nearest with fluid (Grid::nearest)
  void drag_heat_into_particle(dem::Particles& p, std::size_t i);
  double drag_heat_particles_ = 0;
  std::vector<double> exchange_g_, exchange_gt_;  // exchange_temperatures(): per cell sum G, sum G T
  std::vector<std::size_t> exchange_cell_;

  FluidSettings settings_;
  std::vector<FluidSolid> solids_;
  std::vector<float> open_;
  std::vector<double> solid_volume_, eps_;
  std::vector<std::uint8_t> outlet_;
  std::vector<int> wall_of_;             // per cell: the solid holding most of its closed part
  std::vector<double> wall_temperature_;  // per solid
  std::array<int, 6> boundary_wall_{-1, -1, -1, -1, -1, -1};  // the plane beyond each grid face
  std::vector<double> room_;             // scratch: open x eps x cell volume
  MeltField melt_;
  FluidEnergy energy_;
  std::unique_ptr<DragModel> drag_;
  // Per moving solid, where a few of its body points were when the open fraction was last computed.
  std::vector<std::array<geometry::Vec3, 8>> placed_;
  // Where a moved part can have changed cells: a box (old and new bounds), or for a rotating part
  // the cylinder its bounds sweep about the axis, or (its mesh known) the cells swept_cells found.
  struct Region {
    geometry::Aabb box;
    bool cylinder = false;
    geometry::Vec3 origin, axis;
    double radius = 0, t0 = 0, t1 = 0;
    const std::vector<std::uint8_t>* swept = nullptr;
    bool covers(const geometry::Vec3& cell_lo, double h, std::size_t cell) const;
  };
  std::vector<std::vector<std::uint8_t>> swept_;  // per solid: empty, or per cell swept_cells' answer
  std::vector<Region> regions_;  // scratch
  std::vector<double> placed_angle_;
  std::size_t mask_updates_ = 0;
  // mode flow
  std::unique_ptr<FlowCoupling> flow_;
  std::vector<float> flow_open_;               // 1 in the flow's fluid cells, 0 in its solid ones
  std::vector<std::uint8_t> flow_solid_;
  std::vector<geometry::Vec3> wall_velocity_;  // per solid cell, its part's velocity there
  std::vector<double> pending_kg_, flow_melt_; // melt formed since the last coupling; the flow's melt volume
  bool flow_started_ = false;
};

}  // namespace meltsim::solver::fluid
