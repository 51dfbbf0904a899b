#pragma once
// One case's folder, OUT/<case name>/: scene.json (the case's scene, runnable by hand), log.txt
// (the child's stdout and stderr) and what `meltsim run` writes, summary.json last.
// A case runs as a child process of the meltsim binary, so that a crash (or gmsh's global state)
// stays in that case.
#include <meltsim/studies/study.hpp>

#include <sys/types.h>

#include <filesystem>
#include <optional>
#include <string>

namespace meltsim::studies {

// What a case's summary.json says (or that it has none).
struct CaseResult {
  std::string status = "missing";  // ok | failed (summary.json), crashed (the run ended without one), missing (not run)
  std::string reason;
  std::optional<double> melting_rate_g_per_min, melting_onset_s, molten_mass_percent, wall_time_s;
  std::optional<double> melted_rate_g_per_min, lost_rate_g_per_min;  // absent in an older meltsim's summary
  bool skipped = false;  // finished before this study run
};

std::filesystem::path case_dir(const std::filesystem::path& out, const Case& c);

// The case's result if its folder holds a finished run (summary.json) of the scene it would run
// now; nullopt when it must run: no folder, a crashed run, or a scene.json that differs.
std::optional<CaseResult> finished_result(const Study& study, const Case& c, const std::filesystem::path& out);

// Empties the case folder, writes scene.json and starts `EXECUTABLE run scene.json --out DIR
// --threads T --quiet` with stdout and stderr to log.txt. Throws std::runtime_error.
pid_t start_case(const Study& study, const Case& c, const std::filesystem::path& out, int threads,
                 const std::filesystem::path& executable);

// Waits for a child of start_case: its wait status (blocking), or nullopt while it runs (`block`
// false). A child that ended is no longer stopped by stop_running_cases.
std::optional<int> wait_case(pid_t pid, bool block = true);

// SIGTERM to every case child still running (async-signal-safe): so that a study that is
// stopped (a signal, an MPI abort) does not leave its cases running on.
void stop_running_cases();
// Installs handlers for SIGTERM, SIGINT and SIGHUP that stop the running cases, then end the
// process by the same signal.
void stop_cases_on_signals();

// The result after the child ended with `wait_status` (from wait_case).
CaseResult finish_case(const std::filesystem::path& dir, int wait_status);

// The result as summary.json says (status missing without one).
CaseResult read_result(const std::filesystem::path& dir);

}  // namespace meltsim::studies
