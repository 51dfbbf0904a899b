#pragma once
// The contact force loops. The combination of sub-models (normal x tangential x rolling) is chosen
// by name once per run; the loops are compiled for each combination, so there is no dispatch per
// contact (make_force_kernel is the only place that knows the names).
#include <meltsim/solver/dem/contact_models.hpp>
#include <meltsim/solver/dem/neighbor_list.hpp>
#include <meltsim/solver/dem/particles.hpp>

#include <memory>
#include <string>
#include <vector>

namespace meltsim::solver::dem {

// Below this many particles a step runs on one thread: thread start-up would cost more than it saves.
constexpr std::size_t kParallelMin = 256;

// One particle-wall contact found this step by a wall module (planes or meshes).
struct WallContact {
  std::uint32_t particle;
  std::uint32_t wall;          // index of the wall part (force accounting, servo)
  std::uint32_t feature;       // the triangle of a mesh part (0 for a plane): keys the history
  double nx, ny, nz;           // unit normal from the wall to the particle
  double overlap;              // > 0
  double vx, vy, vz;           // wall surface velocity at the contact point
  double wx, wy, wz;           // wall angular velocity (rolling resistance acts on the relative rotation)
  double* history;             // the contact's history (Interaction::history values), owned by the wall module
};

// Force and dissipated power per wall part, summed over this step's contacts.
struct WallLoad {
  double fx = 0, fy = 0, fz = 0;  // force the particles exert on the wall, N
  double dissipation = 0;         // W
};

class ForceKernel {
 public:
  virtual ~ForceKernel() = default;
  virtual int history() const = 0;          // doubles of history per contact
  virtual std::string name() const = 0;     // "hertz/history/none"
  // Called by each thread of a parallel region for its range [lo, hi) of particles: adds the forces
  // and torques of the pairs (i in [lo, hi), j > i) of the half list. Pairs with j >= hi (another
  // thread's range) add their j part into `ghost` (6 arrays of p.size(): fx fy fz tx ty tz) instead;
  // null when no j can be out of range (the last thread). Returns the dissipated power (W).
  virtual double pairs(Particles& p, NeighborList& list, const MaterialPair& m, double dt, std::size_t lo, std::size_t hi, double* ghost) const = 0;
  // Adds the forces of `count` particle-wall contacts (all of particles this thread owns) and the
  // reactions into `loads` (one per wall part). Returns the dissipated power (W).
  virtual double walls(Particles& p, const WallContact* contacts, std::size_t count, const MaterialPair& m,
                       double dt, WallLoad* loads) const = 0;
};

// Throws std::invalid_argument naming the valid choices for an unknown model name.
std::unique_ptr<ForceKernel> make_force_kernel(const std::string& normal, const std::string& tangential,
                                               const std::string& rolling);

}  // namespace meltsim::solver::dem
