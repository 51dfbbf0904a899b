#pragma once
// Private to postprocess: what a run folder holds for the images (no VTK here).
#include <filesystem>
#include <string>
#include <vector>

namespace meltsim::postprocess::detail {

// Columns of RUNDIR/timeseries.csv by name (throws RenderInputError naming the file or column).
struct Series {
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;
  const std::vector<double>& column(const std::string& name, const std::filesystem::path& file) const;
};
Series read_timeseries(const std::filesystem::path& run_dir);

// The last particle snapshot (RUNDIR/vtk/particles_*.vtp) and its time from particles.pvd (NaN
// when the pvd does not list it). Throws RenderInputError when there is none.
struct Snapshot {
  std::filesystem::path file;
  double time = 0;
};
Snapshot last_particle_snapshot(const std::filesystem::path& run_dir);
// All of them, in file order (the run's order).
std::vector<Snapshot> particle_snapshots(const std::filesystem::path& run_dir);

// The snapshot files of another kind ("parts" .vtm, "fluid" .vti) in RUNDIR/vtk, in order; empty
// when the run wrote none.
std::vector<std::filesystem::path> snapshot_files(const std::filesystem::path& run_dir, const std::string& kind);
// The file of `kind` written with a particle snapshot (same number), if there is one.
std::filesystem::path companion(const std::filesystem::path& particle_file, const std::string& kind);

}  // namespace meltsim::postprocess::detail
