#pragma once
// Particles as a structure of arrays: one vector per component, so per-particle loops vectorise and
// threads touch disjoint memory. Other modules (heat, shells) keep their own per-particle arrays and
// attach them, so that re-sorting and removal keep every array in step.
#include <meltsim/solver/dem/cache_lines.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace meltsim::solver {
class StateArchive;
}

namespace meltsim::solver::dem {

// A module with per-particle state of its own layout (the shells of the thermal model): told about
// every reorder and removal, before the particle arrays change (so it can still read them).
struct ParticleFollower {
  virtual ~ParticleFollower() = default;
  virtual void permute(const std::vector<std::uint32_t>& order) = 0;
  virtual void remove(const std::vector<std::uint8_t>& flags) = 0;
};

struct Particles {
  // Line-aligned (cache_lines.hpp): the threads' ranges share no cache line.
  using Array = LineVector<double>;
  Array x, y, z;     // position, m
  Array vx, vy, vz;  // velocity, m/s
  Array wx, wy, wz;  // angular velocity, rad/s
  Array fx, fy, fz;  // force, N (accumulated each step)
  Array tx, ty, tz;  // torque, N m
  // Velocities at the end of the step being computed, predicted from the last accelerations: the
  // contact damping uses them, which makes the restitution second-order accurate in dt (with the
  // half-step velocity, as in LIGGGHTS' nve/sphere, it is first order: 1 % off at e = 0.1).
  Array pvx, pvy, pvz, pwx, pwy, pwz;
  Array radius;      // m
  Array mass;        // kg, the inertial mass (the solid's, unless scaled: inertial_radius)
  Array inv_mass, inv_inertia;  // 1/m, 1/I: the integration multiplies, never divides
  // Heat: the surface temperature contacts see (K, set by the thermal model at each thermal update)
  // and the heat the contacts put in since then (J, the thermal model consumes it).
  Array temperature, heat;
  // The fluid's pull (set at each coupling, 0 without a fluid): the drag as a relaxation rate of the
  // velocity towards the fluid's (at rest: towards 0), c / m in 1/s, integrated implicitly (melt
  // makes it far faster than a time step), and other fluid forces (buoyancy), N.
  Array drag_rate, fext_x, fext_y, fext_z;
  // The fluid velocity the drag relaxes towards (m/s, the particle's cell; used when the fluid flows).
  Array fluid_vx, fluid_vy, fluid_vz;
  // The drag impulse since the fluid last reset it (N s; a flowing fluid): the fluid takes the
  // particle's mean velocity over the interval from it, v_mean = u_f - J / (c dt).
  Array drag_jx, drag_jy, drag_jz;
  Array drag_loss;  // J of kinetic energy the drag took since the fluid last collected it (its heat)
  std::vector<std::uint32_t> id;   // stable through re-sorting and removal
  double density = 0;              // kg/m^3, one material per scene
  // Mass scaling (numerics.mass_scaling; 0: off): a particle smaller than this radius (m) moves as
  // if its density were scaled by (inertial_radius / r)^2, so that it keeps that radius' Rayleigh
  // time (which scales with r) as it melts and the time step need not shrink with it. Its mass,
  // weight and moment of inertia are the scaled ones (the mechanics stay those of a real, denser
  // sphere, so the mechanical books balance); the mass books use solid_mass().
  double inertial_radius = 0;
  // Density scaling (numerics.density_scaling; 1: off): every particle's mass and moment of inertia
  // are this much larger, its weight is not (DemSystem divides gravity by the factor). For
  // quasi-static beds, whose inertia does not matter: the forces stay the real ones and the time
  // step grows with the square root of the factor.
  double inertia_factor = 1;

  std::size_t size() const { return x.size(); }
  void reserve(std::size_t n);
  // Returns the new particle's index.
  std::size_t add(double px, double py, double pz, double r, double ux = 0, double uy = 0, double uz = 0);
  void clear_forces();
  double inertia(std::size_t i) const { return 0.4 * mass[i] * radius[i] * radius[i]; }  // solid sphere
  // After a radius change (melting): mass and its inverses from the radius.
  void set_radius(std::size_t i, double r);
  // kg, the solid's own mass (what melts, is carried out or is left), whatever the inertia.
  double solid_mass(std::size_t i) const { return solid_mass_of(radius[i]); }
  double solid_mass_of(double r) const;
  double solid_mass_total() const;  // kg, of all particles

  // Per-particle arrays of other modules (`stride` values per particle) follow every reorder/removal.
  // Line-aligned as the particles' own, for the same reason (the walls' contact history).
  void attach(LineVector<double>* array, int stride = 1);
  void attach(LineVector<std::uint32_t>* array, int stride = 1);
  void detach(const void* array);
  void follow(ParticleFollower* f) { followers_.push_back(f); }
  void unfollow(ParticleFollower* f) { std::erase(followers_, f); }
  // New order: the particle now at `order[k]` moves to k. `order` must be a permutation.
  void permute(const std::vector<std::uint32_t>& order);
  // Removes the particles with remove[i] != 0, keeping the order of the rest; returns how many.
  std::size_t remove(const std::vector<std::uint8_t>& remove);
  // Saves or restores every built-in array (attached arrays belong to their modules' state).
  void checkpoint(StateArchive& ar);

 private:
  static constexpr int kDoubles = 38;
  std::array<Array*, kDoubles> doubles();  // every built-in per-particle double array
  struct Attached {
    LineVector<double>* doubles = nullptr;  // one of the two
    LineVector<std::uint32_t>* words = nullptr;
    int stride;
  };
  std::vector<Attached> attached_;
  std::vector<double> held_;            // permute(): one particle's values of an array
  std::vector<std::uint32_t> held_words_;
  std::vector<std::uint8_t> placed_;    // permute(): which particles of the cycle walk are done
  std::vector<ParticleFollower*> followers_;
  std::uint32_t next_id_ = 0;
};

}  // namespace meltsim::solver::dem
