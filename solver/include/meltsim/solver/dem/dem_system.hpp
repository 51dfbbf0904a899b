#pragma once
// The solid phase: particles, walls, the neighbour list and the contact kernel, advanced with
// velocity Verlet (translation and rotation), as LIGGGHTS' nve/sphere.
#include <meltsim/geometry/types.hpp>
#include <meltsim/solver/dem/force_kernel.hpp>
#include <meltsim/solver/dem/neighbor_list.hpp>
#include <meltsim/solver/dem/particles.hpp>
#include <meltsim/solver/dem/team_choice.hpp>
#include <meltsim/solver/dem/walls.hpp>

#include <array>
#include <memory>
#include <new>

namespace meltsim::solver {
class StateArchive;
}

namespace meltsim::solver::dem {

struct DemSettings {
  std::string normal = "hertz", tangential = "history", rolling = "none";
  MaterialPair particle_particle, particle_wall;
  Vec3 gravity{0, 0, -9.81};
  double dt = 1e-5;
  double skin = 0;                 // 0: a quarter of the largest diameter
  ContactHeat heat;                // off by default
  geometry::Aabb domain;           // particles outside are removed and counted
};

// Rayleigh time of the smallest particle (shared/DESIGN.md): pi r sqrt(rho/G) / (0.1631 nu + 0.8766).
double rayleigh_time(double radius, double density, double youngs_modulus, double poisson_ratio);

class DemSystem {
 public:
  DemSystem(Particles particles, Walls walls, const DemSettings& settings);

  void step();                        // one time step
  // `steps` time steps, as many calls of step() but in one parallel region (cheaper on threads).
  void run(std::size_t steps);
  void set_walls_moving(bool moving) { walls_moving_ = moving, walls_.set_moving(moving); }  // off while a fill settles
  // Contact heat on or off (off while a fill settles; needs the kernel compiled with heat).
  void set_heat(bool conduction, bool friction) {
    settings_.heat.conduction = conduction && kernel_->heat();
    settings_.heat.friction = friction && kernel_->heat();
  }
  // The fluid's forces on the particles (Particles::drag_rate, fext_*) on or off; `moving`: the
  // drag relaxes towards Particles::fluid_v* (a flowing fluid) instead of towards rest.
  void set_fluid_forces(bool on, bool moving = false) { fluid_forces_ = on, fluid_moving_ = on && moving; }
  // Removes the flagged particles (melted away: not lost); returns how many.
  std::size_t remove(const std::vector<std::uint8_t>& flags);

  double time() const { return time_; }
  std::size_t steps() const { return steps_; }
  std::size_t particle_steps() const { return particle_steps_; }  // sum of the particle count over the steps
  double dt() const { return settings_.dt; }
  Particles& particles() { return p_; }
  const Particles& particles() const { return p_; }
  Walls& walls() { return walls_; }
  const Walls& walls() const { return walls_; }
  const std::vector<WallLoad>& wall_loads() const { return loads_; }
  const NeighborList& neighbors() const { return list_; }
  const ForceKernel& kernel() const { return *kernel_; }
  std::size_t lost() const { return lost_; }            // particles that left the domain
  // Slower than this a particle drifts out (a ring's grooves carry it under a wall); faster, it fell
  // through an opening or was shot out.
  static constexpr double kDriftSpeed = 1.0;  // m/s
  std::size_t lost_fast() const { return lost_fast_; }  // of lost(), those that left faster than kDriftSpeed
  double lost_mass() const { return lost_mass_; }       // kg
  // The fastest particle that left the domain so far (a blow-up leaves at high speed).
  struct LostParticle {
    std::uint32_t id = 0;
    double speed = 0, time = 0;
    Vec3 position = Vec3::Zero();
  };
  const LostParticle& fastest_lost() const { return fastest_lost_; }
  double dissipated() const { return dissipated_; }     // J, contacts so far
  double kinetic_energy() const;                        // J, translation + rotation
  double gravity_work() const { return gravity_work_; } // J, by gravity (and buoyancy) so far (energy book)
  double drag_work() const { return drag_work_; }       // J, by the fluid's drag so far (<= 0 in fluid at rest)
  double wall_work() const { return wall_work_; }       // J, by moving walls (ring, screw, stamp) so far
  // J, the kinetic energy of the particles at the start, and of those removed since (lost or melted)
  double initial_kinetic_energy() const { return initial_kinetic_; }
  double initial_elastic_energy() const { return initial_elastic_; }  // of contacts a particle list starts in
  double removed_kinetic_energy() const { return removed_kinetic_; }
  void add_removed_kinetic_energy(double e) { removed_kinetic_ += e; }  // mass that melted off a moving particle
  // The mechanical energy book (J): the kinetic and elastic energy at the start and what gravity,
  // walls and fluid put in since, less the kinetic energy
  // now and removed, less what contacts dissipated. For passive contacts this is the elastic energy
  // the contacts store now, >= 0, up to the time integration's error: a clearly negative value is
  // energy the integration created (a time step too long for the contacts' stiffness).
  double mechanical_residual() const;
  // N s, the drag impulse the particles received so far (a flowing fluid only; the fluid got its opposite)
  const Vec3& drag_impulse() const { return drag_impulse_; }
  // Heat books (J so far): conducted from walls into particles, frictional heat into particles and
  // into walls. Particle-particle conduction moves heat between particles and sums to zero.
  double heat_from_walls() const { return heat_walls_; }
  double friction_heat_particles() const { return friction_particles_; }
  double friction_heat_walls() const { return friction_walls_; }
  // The same per wall part w: conducted from it, and the particles' frictional heat at its contacts.
  double heat_from_wall(std::size_t w) const { return w < wall_heat_.size() ? wall_heat_[w][0] : 0.0; }
  double friction_heat_from_wall(std::size_t w) const { return w < wall_heat_.size() ? wall_heat_[w][1] : 0.0; }
  // Where each thread's time went so far (s), for performance work: the first half kick, the
  // barrier and the one-thread section (neighbour list, walls), the forces, the wait for the other
  // threads' forces, the ghost sums and the second half kick.
  struct PhaseTimes {
    double kick = 0, serial = 0, forces = 0, wait = 0, finish = 0;
    double walls = 0;  // of `forces`: the wall contacts (the rest: the pair forces)
    PhaseTimes& operator+=(const PhaseTimes& o) {
      kick += o.kick, serial += o.serial, forces += o.forces, wait += o.wait, finish += o.finish, walls += o.walls;
      return *this;
    }
  };
  std::vector<PhaseTimes> phase_times() const;
  // Time steps taken on one thread and on more (a bed of middling size times both, TeamChoice).
  std::array<std::size_t, 2> steps_by_team() const { return steps_by_team_; }
  // Saves or restores the whole solid phase: particles, walls, the neighbour list with its contact
  // history, the thread ranges, the books. A restored system steps on as this one would.
  void checkpoint(StateArchive& ar);
  // The thread balance from the pair counts alone, not from measured times (which differ from run
  // to run): a run on the same thread count then repeats bit for bit.
  void set_deterministic(bool on) { deterministic_ = on; }

 private:
  // What the weight accelerates the particles' masses by: gravity over the inertia factor
  // (numerics.density_scaling), so that a granule of scaled inertia weighs what the real one does
  // and a pressed bed's forces stay the real ones.
  Vec3 weight_acceleration() const { return settings_.gravity / p_.inertia_factor; }
  // One step (or, with integrate = false, only the forces of the current state) in one parallel
  // region: each thread owns a contiguous range of particles, balanced by neighbour count.
  void advance(bool integrate, std::size_t steps);
  struct ThreadState;
  // The integration passes over particles [lo, hi). first_kick: the first half kick, the drift, the
  // predicted end-of-step velocity and the forces reset to the weight; with `second` the last
  // step's second half kick before it, in the same pass (the forces are the same). second_kick:
  // the second half kick alone (the last step of advance()).
  void first_kick(std::size_t lo, std::size_t hi, bool second, ThreadState& ts);
  void second_kick(std::size_t lo, std::size_t hi, ThreadState& ts);
  void sum_loads(int threads);  // the team's wall loads of the last step into loads_
  void remove_lost();
  void balance(int threads);
  // Threads for the next advance(): one below kTeamTrialMin particles, all above kParallelMin,
  // timed in between (TeamChoice; fixed at one in a deterministic run).
  int team_size();
  double contact_elastic_energy();  // the normal springs' energy now (the tangential ones start empty)

  // Steps between two balances of the thread ranges on measured times (besides those at rebuilds).
  static constexpr std::size_t kRebalanceSteps = 128;
  // Wall contacts are found and applied for this many particles at a time, into a buffer with room
  // for kWallChunkContacts (4 a particle: faces, edges and corners of a groove; more grow it once).
  static constexpr std::size_t kWallChunk = 128, kWallChunkContacts = 4 * kWallChunk;
  struct ThreadState {  // what one thread accumulates in a step; padded against false sharing
    alignas(64) double worst = 0, work = 0, drag = 0;
    std::array<double, 3> impulse{0, 0, 0};  // drag impulse of this step (flowing fluid)
    ContactPower power;
    double busy = 0;  // s in the force phase since the last balance
    PhaseTimes phase;
    std::vector<WallContact> contacts;
    std::vector<WallLoad, CacheLines<WallLoad>> loads;
    std::vector<std::array<double, 2>, CacheLines<std::array<double, 2>>> wall_heat;  // J per wall part this advance(): conducted, friction
    std::vector<double> ghost;  // 7 n: forces and heat on particles of later threads' ranges
  };

  Particles p_;
  Walls walls_;
  DemSettings settings_;
  std::unique_ptr<ForceKernel> kernel_;
  NeighborList list_;
  std::vector<WallLoad> loads_;
  std::vector<ThreadState> threads_;
  // A team is the first threads of threads_, which keeps the states of threads that a smaller
  // team left out; its size is chosen by team_size().
  TeamChoice team_choice_;
  std::array<std::size_t, 2> steps_by_team_{0, 0};  // steps on one thread, on more
  std::vector<std::size_t> ranges_;     // thread t owns particles [ranges_[t], ranges_[t + 1])
  std::vector<std::size_t> ghost_end_;  // thread t's pairs reach particles below ghost_end_[t]
  std::vector<double> balance_weight_;
  std::vector<std::uint8_t> flags_;
  bool walls_moving_ = true;
  bool deterministic_ = false;
  bool fluid_forces_ = false, fluid_moving_ = false;
  Vec3 drag_impulse_ = Vec3::Zero();
  double time_ = 0;
  std::size_t steps_ = 0, lost_ = 0, lost_fast_ = 0, particle_steps_ = 0;
  double lost_mass_ = 0, dissipated_ = 0, gravity_work_ = 0, drag_work_ = 0, wall_work_ = 0;
  double initial_kinetic_ = 0, initial_elastic_ = 0, removed_kinetic_ = 0;
  double heat_walls_ = 0, friction_particles_ = 0, friction_walls_ = 0;
  std::vector<std::array<double, 2>> wall_heat_;  // J per wall part so far: conducted, friction
  std::vector<double> wall_temperature_;
  LostParticle fastest_lost_;
};

}  // namespace meltsim::solver::dem
