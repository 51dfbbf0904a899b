#pragma once
// A scene turned into a running simulation: geometry -> walls with their motions, particles,
// time step, the time loop, and what it reports. Writers are not known here: the run hands rows,
// snapshots and the summary to a RunObserver (postprocess plugs its writers in).
#include <meltsim/geometry/surface_query.hpp>
#include <meltsim/solver/dem/dem_system.hpp>
#include <meltsim/solver/fluid/fluid_system.hpp>
#include <meltsim/solver/heat/thermal_system.hpp>
#include <meltsim/solver/scene.hpp>
#include <meltsim/solver/state_archive.hpp>

#include <nlohmann/json.hpp>

#include <memory>
#include <array>
#include <optional>
#include <string>
#include <vector>

namespace meltsim::solver {

// One row of timeseries.csv (shared/SCENE.md); columns that do not apply yet stay 0.
struct TimeseriesRow {
  double time_s = 0;
  std::size_t particles = 0;
  // molten_mass_percent (1 - m / m_total) 100 counts the solid lost out of the domain (SCENE.md);
  // melted_mass_percent only what melted, of the same m_total. Rates: between this row and the last.
  double solid_mass_kg = 0, molten_mass_percent = 0, melting_rate_g_per_min = 0, zeta_eq28_percent = 0;
  double melted_mass_percent = 0, melted_rate_g_per_min = 0;
  double mean_temperature_K = 0, max_temperature_K = 0, kinetic_energy_J = 0;
  double stamp_force_N = 0, stamp_position_m = 0;
  double heat_walls_J = 0, heat_friction_J = 0, heat_convection_J = 0, latent_heat_J = 0;
  double melt_volume_m3 = 0, melt_out_kg = 0;
  double dissipated_J = 0;  // contact dissipation so far (mechanical energy book)
  double sensible_heat_J = 0;        // raised the particles' temperatures (melt counted up to Tm)
  double heat_friction_walls_J = 0;  // frictional heat into the walls (their share of wall contacts)
  double drag_work_J = 0;            // work of the fluid's drag on the particles so far (<= 0 in fluid at rest)
  double energy_balance_relative_error = 0;  // as in summary.json, at this row
  double wall_work_J = 0;            // work of the moving walls on the particles so far
  double mechanical_residual_J = 0;  // the mechanical energy book's remainder (DemSystem::mechanical_residual)
  double lost_mass_kg = 0;           // of the particles that left the domain so far (not molten, not solid left)
  static std::vector<std::string> columns();
  std::vector<double> values() const;
};

struct Snapshot {
  double time_s = 0;
  int index = 0;
  const dem::Particles* particles = nullptr;  // particles->temperature: the surface temperatures
  const fluid::FluidSystem* fluid = nullptr;  // null when no fluid runs
  // Per particle, in the particles' order: mean and centre temperature (K), shells left.
  std::vector<double> temperature_mean_K, temperature_center_K;
  std::vector<int> shells;
  struct PartPose {
    std::string name;
    Eigen::Matrix4d transform;  // body -> world
    bool moving = false;        // its motion is not `fixed` (the pose can change)
  };
  std::vector<PartPose> parts;
};

// A mesh part's surface in its body frame (= the world at t = 0); Snapshot::parts has its pose.
struct PartGeometry {
  std::string name;
  geometry::TriangleMesh mesh;
  std::size_t wall = 0;  // its index in the DEM walls
};

struct RunSummary {
  std::string status = "ok";  // ok | failed | interrupted
  std::string reason;
  double wall_time_s = 0, simulated_time_s = 0, settle_time_s = 0, dt_s = 0, rayleigh_fraction = 0;
  std::size_t steps = 0, particles_initial = 0, particles_final = 0, particles_lost = 0;
  double particle_steps_per_s = 0;
  double lost_mass_kg = 0;     // of the particles that left the domain
  double lost_rate_g_per_min = 0;  // the slope of the lost mass over the melting rate's window (whole run without one)
  double peak_memory_mb = 0;  // the process' peak resident memory (the geometry build included)
  // Wall contact-steps without friction history: all of a particle's history slots were taken
  // (dem::Walls::kSlots wall contacts at once), so the contact had no tangential spring then.
  std::size_t wall_contacts_without_history = 0;
  // m/s: the fastest particle seen in the domain beyond 50 m/s, squeezed out between a moving part
  // and a wall (0: none); faster than its contacts could throw it, the run stops instead.
  double fastest_squeezed_m_per_s = 0;
  double solid_mass_initial_kg = 0, solid_mass_final_kg = 0, molten_mass_percent = 0;
  double melting_rate_g_per_min = 0, energy_balance_relative_error = 0;
  // What melted (not lost): % of the initial solid, and its rate over the melting rate's window;
  // melting_rate_g_per_min = melted_rate_g_per_min + lost_rate_g_per_min.
  double melted_mass_percent = 0, melted_rate_g_per_min = 0;
  double melting_rate_window_s[2] = {0, 0};  // the window the rate is the slope over
  bool melting_rate_steady = false;           // the window passed the steadiness test (melting_analysis.hpp)
  std::optional<double> melting_onset_s;      // empty: nothing melted
  nlohmann::json mechanical_energy;            // the mechanical energy book, J (DemSystem::mechanical_residual)
  nlohmann::json wall_time_breakdown;          // s: where the wall time went (the DEM's phases per thread)
  // Per wall part: heat conducted into the particles (J) and the frictional heat the particles got
  // at its contacts (J); they sum to heat_walls_J and heat_friction_J's wall share.
  std::vector<std::pair<std::string, std::array<double, 2>>> heat_by_part_J;
  std::vector<std::string> modules;
  std::vector<std::string> not_run;  // physics the scene asks for that this version does not have
  int threads = 1;
  std::string contact_model;
  // When the fluid ran: its grid, the melt books (kg) and the largest alpha_melt seen.
  nlohmann::json fluid;
  nlohmann::json to_json() const;
};

class RunObserver {
 public:
  virtual ~RunObserver() = default;
  virtual void row(const TimeseriesRow&) {}
  virtual void snapshot(const Snapshot&) {}
  // Progress: phase ("settling" | "running"), simulated time, end time, particle-steps per second.
  virtual void progress(const std::string& /*phase*/, double /*t*/, double /*end*/, double /*rate*/) {}
  virtual void warning(const std::string&) {}
  // A checkpoint is due: `state` holds the simulation's; the observer adds its own and stores it.
  virtual void checkpoint(StateArchive& /*state*/) {}
  // Polled between chunks of steps: true stops the run after a last checkpoint (status interrupted).
  virtual bool stop_requested() { return false; }
};

// A numerical blow-up or an impossible state found during a run: stops it with a diagnostic.
struct RunFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Simulation {
 public:
  // Builds everything the scene needs; throws SceneError for bad input (exit 2).
  Simulation(const Scene& scene, int threads);
  ~Simulation();

  // Runs settle + end_time (or, after a restore, the rest of it); never throws for numerical
  // failures (the summary says failed).
  RunSummary run(RunObserver& observer);
  // Saves the whole state, or restores it (before run()) from a checkpoint of the same scene: the
  // run then continues as the saved one would have, bit for bit on the same thread count.
  void checkpoint(StateArchive& ar);
  bool restored() const { return restored_; }

  const dem::DemSystem& dem() const { return *dem_; }
  const fluid::FluidSystem* fluid() const { return fluid_.get(); }
  Snapshot snapshot() const { return make_snapshot(-1); }  // the current state
  double dt() const { return dt_; }
  const std::vector<PartGeometry>& part_geometry() const { return part_geometry_; }
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  TimeseriesRow make_row() const;
  double molten_mass() const;  // kg melted so far
  Snapshot make_snapshot(int index) const;
  void check_health();
  void check_energy_created() const;  // the mechanical energy book (DemSystem::mechanical_residual)
  void check_buried() const;          // no granule pressed into a wall part past its radius (at outputs)
  // The largest share of the mechanical energy turnover a run may create before it stops. Measured
  // (docs/stress.md): settling on plane or mesh walls -0.2 to -1.2 %, pressed and turning beds >= 0,
  // but a paddle stirring granules that melt into static melt -21 % (-25 % in the ASan build; not
  // understood yet); a time step too long for a pressed bed -36 to -92 % and growing.
  static constexpr double kEnergyCreatedLimit = 0.5;

  const Scene& scene_;
  std::unique_ptr<dem::DemSystem> dem_;
  std::unique_ptr<heat::ThermalSystem> thermal_;  // null when heat is off
  std::vector<geometry::SurfaceQuery> solids_;    // the wall parts' inside tests, for the fluid's open cells
  std::unique_ptr<fluid::FluidSystem> fluid_;     // null when physics.fluid is off
  std::vector<fluid::FluidSolid> buried_solids_;  // without fluid: the parts, for check_buried alone
  int coupling_interval_ = 1;
  double max_alpha_ = 0;
  double fluid_seconds_ = 0;                      // wall time in the couplings
  // Wall time in the DEM chunks, the thermal updates (shells, melting, the melt's hand-over),
  // the output (rows, snapshots, checkpoints); and the DEM's phases per thread before a resume.
  double dem_seconds_ = 0, thermal_seconds_ = 0, output_seconds_ = 0;
  std::vector<double> dem_phases_before_;
  // Each thread's DEM phases in this process, 6 a thread: pair forces, wall contacts, integration,
  // rebuild and first barrier, waiting, ghost sums and kick (s).
  std::vector<double> dem_phases() const;
  std::vector<double> melted_, convective_;       // per particle in the last thermal update: kg melted, J from the gas
  std::vector<double> gas_temperature_;           // K, the fluid around each particle
  std::vector<double> conductance_;               // J/K per particle: h A times the thermal interval
  bool conduction_ = false, friction_heating_ = false;
  int thermal_interval_ = 1;
  std::vector<std::uint8_t> molten_;
  std::vector<std::pair<double, double>> molten_history_;  // (time, melted mass kg) per row
  std::vector<std::pair<double, double>> molten_and_lost_history() const;  // (time, melted + lost kg)
  std::vector<std::pair<double, double>> lost_history_;    // (time, lost mass kg) per row
  bool warned_lost_ = false;                               // the 10 % lost warning was given
  int threads_ = 1;
  double dt_ = 0, rayleigh_ = 0, settle_ = 0, end_ = 0, interval_ = 0;
  double youngs_modulus_ = 0;  // Pa, the contacts' (softened or not), for diagnostics
  double temperature_ = 293.15;
  double temperature_limit_ = 0;  // K: the hottest wall, granule, gas or melt plus 1000 K (check_health)
  // m/s: a particle faster than this, in the domain or leaving it, is named in a warning; beyond
  // squeeze_speed_limit_ it is a blow-up (check_health)
  static constexpr double kSpeedLimit = 50.0;
  double squeeze_speed_limit_ = 0;  // m/s: the fastest contacts can throw a granule (sqrt(Y* / rho))
  // The fastest particle seen in the domain beyond kSpeedLimit (a granule squeezed out between the
  // ring and a wall's edge): speed 0 if none; what it touched then.
  dem::DemSystem::LostParticle fastest_squeezed_;
  std::string squeezed_touching_;
  double initial_mass_ = 0;
  std::size_t initial_count_ = 0;
  int stamp_ = -1;               // wall index of the servo stamp, if any
  double stamp_face0_ = 0;       // initial height of the stamp's face
  double time0_ = 0;             // DEM time when end_time starts counting (after settling)
  std::vector<std::string> warnings_;
  std::vector<std::string> modules_, not_run_;
  std::vector<PartGeometry> part_geometry_;
  // Where the time loop is (a checkpoint carries it): past settling, steps into end_time, the
  // next snapshot's number and time; the wall time and particle steps of earlier sessions.
  bool running_ = false, restored_ = false;
  std::size_t k_ = 0;
  int snapshot_ = 0;
  double next_output_ = 0;
  std::size_t checkpoint_steps_ = 0;  // DEM steps between checkpoints (0: none)
  double wall_before_ = 0;
  std::size_t particle_steps_before_ = 0;
  std::string scene_text_;  // the resolved scene, to refuse a checkpoint of another one
};

}  // namespace meltsim::solver
