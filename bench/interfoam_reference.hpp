#pragma once
// Reference run of the dam-break benchmark in OpenFOAM's interFoam (Debian package `openfoam`,
// v1912), driven through its command line: the case of meltsim's dam_break_front (same tank, cells,
// fluids and initial column) written as an adaptation of the laminar damBreak tutorial, meshed by
// blockMesh and run serially. The surge front on the floor is sampled by a `sets` function object
// every sample_tau (or every step) and measured with solver::fluid::row_front, meltsim's definition.
#include <meltsim/solver/fluid/dam_break.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace meltsim::bench {

struct InterFoamCase {
  solver::fluid::DamBreakSettings dam;  // geometry, cells, fluids, end_tau and sample_tau
  // The tutorial's time-step control and interface compression.
  double max_courant = 1, max_alpha_courant = 1, c_alpha = 1;
  // meltsim's tank is closed (no outlet): the top is a no-slip wall. false: the tutorial's
  // atmosphere (totalPressure, inletOutlet).
  bool closed_top = true;
};

struct InterFoamResult {
  bool ok = false;
  std::string error;
  double wall_seconds = 0;   // of the interFoam process, measured here
  double cpu_seconds = 0;    // user + system time of that process
  double clock_seconds = 0;  // interFoam's own last ClockTime
  long steps = 0;            // time steps ("Time = " lines in the log)
  long cells = 0;
  std::vector<solver::fluid::FrontSample> front;  // t, tau, front, z (from the sampled floor row)
  double final_field_front = 0;  // m, from the ASCII alpha.water written at end_tau (a check of the sampling)
};

// How to reach interFoam: "" when it is on PATH with WM_PROJECT_DIR set, else the OpenFOAM bashrc
// to source (Debian: /usr/share/openfoam/etc/bashrc). Empty optional when OpenFOAM is not found.
std::optional<std::filesystem::path> openfoam_environment();

// Writes the case into work_dir (replacing an earlier one), runs blockMesh and interFoam there
// (logs log.blockMesh, log.interFoam) and reads the sampled front. Never throws for a failed run:
// ok is false and error says why.
InterFoamResult run_interfoam(const InterFoamCase&, const std::filesystem::path& work_dir);

}  // namespace meltsim::bench
