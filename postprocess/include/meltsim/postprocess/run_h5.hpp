#pragma once
// run.h5 + run.xmf: every snapshot's particles and fluid cells in one HDF5 file, with an XDMF file
// that ParaView opens as a time series. Also in run.h5: the mesh parts in their body frame
// (/parts/NAME/vertices, /parts/NAME/triangles), their poses per snapshot (/poses/NNNNN: parts x 4 x 4,
// body -> world, attribute `parts` the names in order) and the time series (/timeseries/COLUMN,
// the columns of timeseries.csv). Written to run.h5.part during the run and renamed at the
// end (with the .xmf written then), so run.h5 is never half-written.
#include <meltsim/solver/simulation.hpp>

#include <array>
#include <filesystem>
#include <memory>
#include <vector>

namespace meltsim::postprocess {

class RunH5 {
 public:
  RunH5(const std::filesystem::path& out_dir, const std::vector<solver::PartGeometry>& parts = {});
  // Resuming: reopens run.h5.part of the interrupted run, keeps the snapshots the checkpoint
  // knows and drops later ones. If the file is missing (removed after a failed write) or
  // unreadable (the process was killed while writing it), starts it anew: `lost()` is then true.
  RunH5(const std::filesystem::path& out_dir, const std::vector<solver::PartGeometry>& parts,
        solver::StateArchive& resume);
  bool lost() const { return lost_; }
  // Saves (and flushes the file) or restores what the file has so far.
  void checkpoint(solver::StateArchive& ar);
  ~RunH5();
  // A failed write throws OutputError naming the file and removes run.h5.part (see discard()).
  void snapshot(const solver::Snapshot& s);
  void row(const std::vector<double>& values);  // one row of timeseries.csv, written at finish()
  void finish();                              // closes, renames, writes run.xmf

 private:
  struct File;
  std::unique_ptr<File> file_;
  std::filesystem::path dir_;
  struct Entry {
    double time;
    int index;
    std::size_t particles;
    bool fluid;
  };
  std::vector<Entry> entries_;
  std::array<int, 3> cells_{0, 0, 0};
  std::vector<std::vector<double>> columns_;  // the time series, per column
  double origin_[3] = {0, 0, 0}, h_ = 0;
  bool lost_ = false;
  void create(const std::vector<solver::PartGeometry>& parts);
  void write_snapshot(const solver::Snapshot& s);
  void discard();
};

}  // namespace meltsim::postprocess
