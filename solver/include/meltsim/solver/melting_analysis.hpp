#pragma once
// The numbers a process engineer reads off a molten-mass curve: when melting starts, and the
// melting rate over the steady part of the curve (detected, not a fixed window).
//   onset   the first time the molten mass reaches kOnsetFraction of the initial solid mass
//           (linear between rows)
//   rate    the least-squares slope of the molten mass over the steady window
//   window  the longest stretch from some row after the onset to the end whose two halves'
//           slopes differ by at most kSteadyTolerance of its slope (at least kMinRows rows);
//           a curve still speeding up (m ~ t^2) passes only over its last third
// Without a window that qualifies (too few rows after the onset, or a rate that never settles) the
// rate is the slope after the onset (or over the last half when nothing melted) and steady is false.
#include <optional>
#include <utility>
#include <vector>

namespace meltsim::solver {

struct MeltingAnalysis {
  std::optional<double> onset_s;    // empty: nothing melted
  double rate_g_per_min = 0;
  double window_s[2] = {0, 0};      // the rate's window; equal ends: none
  bool steady = false;              // the window passed the steadiness test
};

inline constexpr double kOnsetFraction = 1e-3;   // 0.1 % of the initial solid mass
inline constexpr double kSteadyTolerance = 0.2;  // the halves' slopes within 20 %
inline constexpr int kMinRows = 4;

// history: (time s, molten mass kg) in time order; initial_mass_kg: the solid mass at t = 0.
MeltingAnalysis analyse_melting(const std::vector<std::pair<double, double>>& history, double initial_mass_kg);

// The least-squares slope in g/min of the rows with from_s <= time <= to_s (0 for fewer than two):
// the rate of another mass over the melting rate's window (the solid lost under the walls).
double rate_over(const std::vector<std::pair<double, double>>& history, double from_s, double to_s);

}  // namespace meltsim::solver
