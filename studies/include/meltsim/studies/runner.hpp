#pragma once
// Running a study's cases: which to run, progress lines, the local runner (N child processes at a
// time). The MPI farm (mpi_farm.hpp) shares all of it but the scheduling.
#include <meltsim/studies/case_folder.hpp>
#include <meltsim/studies/study.hpp>

#include <cstdio>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

namespace meltsim::studies {

struct RunOptions {
  std::filesystem::path out;
  int jobs = 1;                  // cases at a time (local runner)
  int threads = 0;               // per case; 0: max(1, cores / jobs)
  bool rerun_failed = false;     // also rerun cases whose summary says failed
  std::vector<std::size_t> only; // case indices to consider (empty: all)
  std::filesystem::path executable = "/proc/self/exe";
};

// max(1, cores / jobs), or `threads` when it is given.
int threads_per_case(int threads, int jobs, unsigned cores);

// Results of the cases already finished (skipped = true) and the indices still to run, in case order.
struct Plan {
  std::vector<CaseResult> results;  // one per case; `missing` for those to run
  std::vector<std::size_t> to_run;
};
Plan plan_study(const Study& study, const RunOptions& options);

// One line per case on stderr: "[3/12] grooves-8_rpm-2: ok, 1.84 g/min, 42 s". Thread-safe.
class Progress {
 public:
  explicit Progress(std::size_t total, std::FILE* out = stderr) : total_(total), out_(out) {}
  void started(const Case& c, int threads, const std::string& where = "");
  void finished(const Case& c, const CaseResult& r, const std::string& where = "");
  void skipped(const Case& c, const CaseResult& r);

 private:
  void line(const std::string& text);
  std::size_t total_, done_ = 0;
  std::FILE* out_;
  std::mutex mutex_;
};

// Runs plan.to_run, options.jobs at a time (threads per case from the jobs that run: fewer cases
// than jobs get more threads each), and fills their results into plan.results.
void run_local(const Study& study, const RunOptions& options, Plan& plan, Progress& progress);

}  // namespace meltsim::studies
