#pragma once
// The files of `meltsim run` (shared/SCENE.md): scene.resolved.json, timeseries.csv (rewritten
// atomically at every row, so it can be read while the run goes on), particle snapshots for
// ParaView (vtk/particles_NNNNN.vtp + vtk/particles.pvd; with a fluid vtk/fluid_NNNNN.vti +
// vtk/fluid.pvd; with mesh parts vtk/geometry.vtp in the body frame and vtk/parts.pvd: per snapshot
// a multiblock vtk/parts_NNNNN.vtm of the parts in their pose, a part at rest written once, a
// moving one whenever its pose changed), run.h5 + run.xmf (the same snapshots for ParaView's XDMF
// reader), and at the end particles_final.csv and summary.json.
#include <meltsim/postprocess/run_h5.hpp>
#include <meltsim/solver/scene.hpp>
#include <meltsim/solver/simulation.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace meltsim::postprocess {

// A checkpoint's timeseries.csv under this version's header: each value under its column's name, a
// column the writing version did not have as 0 (the contract's value for columns that do not apply).
std::string timeseries_under_current_columns(const std::string& csv);

class RunWriter : public solver::RunObserver {
 public:
  // parts: the scene's mesh parts (Simulation::part_geometry()); they must outlive the writer.
  // `resume`: a checkpoint of a run in out_dir (loaded into the simulation too): the files go on
  // from where it was (timeseries.csv and the collections as they were then).
  RunWriter(const std::filesystem::path& out_dir, const solver::Scene& scene,
            const std::vector<solver::PartGeometry>& parts = {}, solver::StateArchive* resume = nullptr);
  void row(const solver::TimeseriesRow& row) override;
  void snapshot(const solver::Snapshot& s) override;
  // Adds the files' state to the simulation's and writes RUN/checkpoints/checkpoint_S.h5.
  void checkpoint(solver::StateArchive& state) override;
  std::vector<std::string> resume_warnings() const { return resume_warnings_; }
  // particles_final.csv and summary.json (with `extra` keys merged in).
  void finish(const solver::RunSummary& summary, const solver::Snapshot& final_state,
              const nlohmann::json& extra = nlohmann::json::object());
  // Only summary.json: for runs that fail before they start.
  static void write_failed_summary(const std::filesystem::path& out_dir, const std::string& reason);

 private:
  void write_collection(const std::string& name, const std::vector<std::pair<double, std::string>>& files);
  void write_parts(const solver::Snapshot& s);
  void state(solver::StateArchive& ar);
  std::vector<std::string> resume_warnings_;
  std::filesystem::path dir_;
  bool vtk_ = true;
  std::unique_ptr<RunH5> h5_;  // run.h5 + run.xmf (with output.vtk)
  std::string csv_;
  std::vector<std::pair<double, std::string>> snapshots_, fluid_snapshots_, part_snapshots_;  // time, file (in vtk/)
  const std::vector<solver::PartGeometry>& parts_;
  std::vector<std::string> part_file_;           // per part: its last written file (in vtk/)
  std::vector<Eigen::Matrix4d> part_pose_;       // and the pose it holds
};

// All mesh parts in their body frame, cell array `part` (index into field data `part_names`).
void write_parts_vtp(const std::filesystem::path& file, const std::vector<solver::PartGeometry>& parts);
// One part in pose T (body -> world), with field data `part_name` and `transform` (16, row-major).
void write_part_vtp(const std::filesystem::path& file, const solver::PartGeometry& part, const Eigen::Matrix4d& T);

// Writes a particle snapshot as VTK XML PolyData (position, velocity, diameter, temperature, id).
void write_particles_vtp(const std::filesystem::path& file, const solver::Snapshot& s);
// Writes the fluid grid as VTK XML ImageData, one value per cell (alpha_melt, melt_volume,
// void_fraction, open_fraction, outlet).
void write_fluid_vti(const std::filesystem::path& file, const solver::fluid::FluidSystem& fluid);

}  // namespace meltsim::postprocess
