#pragma once
// The contact force loops. The combination of sub-models (normal x tangential x rolling) is chosen
// by name once per run; the loops are compiled for each combination, so there is no dispatch per
// contact (make_force_kernel is the only place that knows the names).
#include <meltsim/solver/dem/contact_models.hpp>
#include <meltsim/solver/dem/neighbor_list.hpp>
#include <meltsim/solver/dem/particles.hpp>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

namespace meltsim::solver::dem {

// Above this many particles a step runs on every thread. Smaller beds (down to kTeamTrialMin)
// time one thread against all and step on with the cheaper (team_choice.hpp): beds among mesh walls
// gain from a second thread sooner (1.26x with 139 granules, bench/README.md, session 17), but a
// fixed lower threshold made two such 2-thread runs side by side on two cores (ctest -j 2) spin in
// each other's barriers for over 2 min instead of 35 s.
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
  double heat = 0;                // W conducted from the wall into the particles
};

// Heat at contacts (shared/DESIGN.md, the paper's Eqs. 5-6 and 25-27). The conductance of a contact
// is H = 4 k1 k2 / (k1 + k2) sqrt(A), A the area of the circle where the undeformed spheres (or the
// sphere and the wall) intersect, as LIGGGHTS' heat/gran/conduction ("contact_area overlap"): about
// 2 pi R* overlap. A softened Young's modulus makes overlaps too large: the overlap is scaled back
// by (Y*/Y*_real)^(1/exponent) first (the area correction; exponent 3/2 Hertz, 1 Hooke). The
// dissipated power of a contact heats the two bodies in the ratio of their conductivities, all of
// it (the paper's Eqs. 26-27 give the bodies half of it in total; we keep the books closed by
// giving them all of it, shared k1 : k2).
struct ContactHeat {
  bool conduction = false, friction = false;
  double pp_conductivity = 0;       // 4 k1 k2 / (k1 + k2), particle-particle, W/(m K)
  double pw_conductivity = 0;       // the same with the wall's conductivity
  double pp_overlap_scale = 1;      // the area correction on the overlap, particle-particle
  double pw_overlap_scale = 1;      // and particle-wall
  double pw_particle_share = 1;     // k_p / (k_p + k_wall): the particle's part of a wall contact's heat
  bool on() const { return conduction || friction; }
};

// sqrt of the contact areas of the two cases above (r_i, r_j radii, d the overlap after scaling).
inline double sqrt_lens_area(double ri, double rj, double d) {
  // circle where spheres at distance rs - d intersect: pi/4 d (2ri - d)(2rj - d)(2rs - d) / (rs - d)^2
  const double rs = ri + rj, c = rs - d;
  return std::sqrt(0.7853981633974483 * d * (2 * ri - d) * (2 * rj - d) * (2 * rs - d)) / c;
}
inline double sqrt_cap_area(double r, double d) { return std::sqrt(3.141592653589793 * d * (2 * r - d)); }

// What the contacts of one thread did in a step, as power (W).
struct ContactPower {
  double dissipated = 0;            // mechanical power lost (all contacts)
  double wall_conduction = 0;       // conducted from walls into particles
  double friction_particles = 0;    // frictional heat into particles
  double friction_walls = 0;        // frictional heat into walls (their share of wall contacts)
  double wall_work = 0;             // mechanical power moving walls put into the particles
  ContactPower& operator+=(const ContactPower& o) {
    dissipated += o.dissipated, wall_conduction += o.wall_conduction, wall_work += o.wall_work;
    friction_particles += o.friction_particles, friction_walls += o.friction_walls;
    return *this;
  }
};

// Where a pair's forces, torques and heat go: i's to the particle arrays, and j's too when j is in
// this thread's range (ghost == nullptr), else to the thread's ghost arrays (7 n doubles: f, t, heat)
// that j's owner adds after the barrier.
struct PairTargets {
  double *fx, *fy, *fz, *tx, *ty, *tz, *q;
  double *gfx, *gfy, *gfz, *gtx, *gty, *gtz, *gq;
};
inline PairTargets pair_targets(Particles& p, double* ghost) {
  const std::size_t n = p.size();
  double *fx = p.fx.data(), *fy = p.fy.data(), *fz = p.fz.data(), *tx = p.tx.data(), *ty = p.ty.data(),
         *tz = p.tz.data(), *q = p.heat.data();
  if (!ghost) return {fx, fy, fz, tx, ty, tz, q, fx, fy, fz, tx, ty, tz, q};
  return {fx, fy, fz, tx, ty, tz, q, ghost, ghost + n, ghost + 2 * n, ghost + 3 * n, ghost + 4 * n, ghost + 5 * n, ghost + 6 * n};
}

class ForceKernel {
 public:
  virtual ~ForceKernel() = default;
  virtual int history() const = 0;          // doubles of history per contact
  virtual std::string name() const = 0;     // "hertz/history/none"
  virtual bool heat() const = 0;            // compiled with the heat part
  // Called by each thread of a parallel region for its range [lo, hi) of particles: adds the forces
  // and torques of the pairs (i in [lo, hi), j > i) of the half list, and with heat on their heat
  // (J, into p.heat). Pairs with j >= hi (another thread's range) add their j part into `ghost`
  // (7 arrays of p.size(): fx fy fz tx ty tz heat) instead; null when no j can be out of range (the
  // last thread).
  virtual ContactPower pairs(Particles& p, NeighborList& list, const MaterialPair& m, const ContactHeat& heat,
                             double dt, std::size_t lo, std::size_t hi, double* ghost) const = 0;
  // Adds the forces (and heat) of `count` particle-wall contacts, all of particles this thread owns,
  // and the reactions into `loads` (one per wall part). `wall_temperature`: K, per wall part.
  virtual ContactPower walls(Particles& p, const WallContact* contacts, std::size_t count, const MaterialPair& m,
                             const ContactHeat& heat, const double* wall_temperature, double dt,
                             WallLoad* loads) const = 0;
};

// Throws std::invalid_argument naming the valid choices for an unknown model name.
// `heat`: compile the heat part in (conduction and frictional heating at contacts).
// `vectorised`: the SIMD pair loop where one is built (hertz/history/none); false gives the scalar
// loop, the reference the SIMD one is tested against.
std::unique_ptr<ForceKernel> make_force_kernel(const std::string& normal, const std::string& tangential,
                                               const std::string& rolling, bool heat = false, bool vectorised = true);
// The SIMD pair loop this build has: "avx512", "avx2", or "" (none: the scalar loop runs).
const char* vectorised_pair_loop();

}  // namespace meltsim::solver::dem
