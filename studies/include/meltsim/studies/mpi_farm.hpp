#pragma once
// The study as an MPI task farm (`mpirun -n N meltsim study ...`): rank 0 hands out case indices
// on request and runs cases itself between requests, every rank runs its cases as child
// processes, and the results come back to rank 0. MPI is touched only when the process was started
// by mpirun, so plain `meltsim study` and every other command never initialise it.
#include <meltsim/studies/runner.hpp>

namespace meltsim::studies {

// True when an MPI launcher started this process (OMPI_COMM_WORLD_SIZE, PMIX_RANK or PMI_RANK set).
bool launched_by_mpirun();
// False when this build has no MPI (not found at configure time).
bool built_with_mpi();
// Ranks on this node as the launcher says (OMPI_COMM_WORLD_LOCAL_SIZE), else 1: for threads per case.
int local_ranks();

// MPI_Init / MPI_Finalize (MPI_Abort when left by an exception, so that no rank waits forever).
// Throws std::runtime_error in a build without MPI.
class MpiSession {
 public:
  MpiSession();
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }
  // The largest of every rank's `value` (collective): e.g. one exit code for all ranks.
  int max(int value) const;

 private:
  int rank_ = 0, size_ = 1;
};

// Runs plan.to_run over all ranks. On rank 0 plan.results is complete afterwards; other ranks
// only run cases. `threads` per case.
void run_farm(const Study& study, const RunOptions& options, Plan& plan, Progress& progress, const MpiSession& mpi,
              int threads);

}  // namespace meltsim::studies
