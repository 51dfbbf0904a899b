#pragma once
// run.h5 + run.xmf: every snapshot's particles and fluid cells in one HDF5 file, with an XDMF file
// that ParaView opens as a time series. Written to run.h5.part during the run and renamed at the
// end (with the .xmf written then), so run.h5 is never half-written.
#include <meltsim/solver/simulation.hpp>

#include <filesystem>
#include <memory>
#include <vector>

namespace meltsim::postprocess {

class RunH5 {
 public:
  explicit RunH5(const std::filesystem::path& out_dir);
  ~RunH5();
  void snapshot(const solver::Snapshot& s);  // throws std::runtime_error naming the file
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
  double origin_[3] = {0, 0, 0}, h_ = 0;
};

}  // namespace meltsim::postprocess
