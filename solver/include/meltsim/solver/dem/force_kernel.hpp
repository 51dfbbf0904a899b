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
  // Sets p.f* to the weight (m g) and p.t* to zero, then adds the particle-particle contact forces
  // and torques; returns the dissipated power (W). One parallel region for all of it.
  virtual double pairs(Particles& p, NeighborList& list, const MaterialPair& m, double dt, const double gravity[3]) = 0;
  // Adds particle-wall forces; accumulates the reaction per wall into `loads` (sized by the caller).
  virtual void walls(Particles& p, const std::vector<WallContact>& contacts, const MaterialPair& m, double dt,
                     std::vector<WallLoad>& loads) = 0;
};

// Throws std::invalid_argument naming the valid choices for an unknown model name.
std::unique_ptr<ForceKernel> make_force_kernel(const std::string& normal, const std::string& tangential,
                                               const std::string& rolling);

}  // namespace meltsim::solver::dem
