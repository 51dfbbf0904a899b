#pragma once
// `meltsim study STUDY --out DIR --export slurm`: DIR/study.sbatch, a Slurm job array with one task
// per case still to run; task i runs `meltsim study STUDY --out DIR --case i` into the case's
// folder. `meltsim study STUDY --out DIR` afterwards finds them finished and only collects.
#include <meltsim/studies/study.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace meltsim::studies {

struct SlurmOptions {
  std::filesystem::path out, executable;  // absolute: the job runs elsewhere
  int threads = 1;                        // --cpus-per-task
  std::vector<std::string> sbatch;        // extra #SBATCH options, e.g. --time=02:00:00
};

// "0-3,5,7-9"
std::string index_ranges(const std::vector<std::size_t>& indices);

// Writes the job script (atomically) and returns its path. `indices`: the cases to run (non-empty).
std::filesystem::path write_slurm_script(const Study& study, const std::vector<std::size_t>& indices,
                                         const SlurmOptions& options);

}  // namespace meltsim::studies
