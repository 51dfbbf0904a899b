#pragma once
// Checkpoint files: a StateArchive in HDF5, one dataset per entry (its name with '/' as '.'), in
// RUN/checkpoints/checkpoint_SSSSSSSSSS.h5 (S: the DEM step). Written to a temporary name, synced
// and renamed, so a checkpoint on disk is always whole; the newest `keep` are kept.
#include <meltsim/solver/state_archive.hpp>

#include <filesystem>
#include <vector>

namespace meltsim::postprocess {

// Writes the archive as checkpoint `step` of the run in `run_dir`; returns its path. Throws
// std::runtime_error naming the file (nothing partial is left behind).
std::filesystem::path write_checkpoint(const std::filesystem::path& run_dir, std::size_t step,
                                       const solver::StateArchive& state, int keep = 2);
// The run's checkpoints, newest first.
std::vector<std::filesystem::path> list_checkpoints(const std::filesystem::path& run_dir);
// Reads a checkpoint back into an archive to load from. Throws std::runtime_error naming the file.
solver::StateArchive read_checkpoint(const std::filesystem::path& file);

}  // namespace meltsim::postprocess
