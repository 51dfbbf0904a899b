#include <meltsim/solver/melting_analysis.hpp>

#include <cmath>

namespace meltsim::solver {

namespace {
using History = std::vector<std::pair<double, double>>;

// Least-squares slope (kg/s) of rows [a, b); NaN for fewer than two distinct times.
double slope(const History& h, std::size_t a, std::size_t b) {
  double n = 0, st = 0, sm = 0, stt = 0, stm = 0;
  for (std::size_t i = a; i < b; ++i) {
    const auto [t, m] = h[i];
    n += 1, st += t, sm += m, stt += t * t, stm += t * m;
  }
  const double d = n * stt - st * st;
  return n >= 2 && d > 0 ? (n * stm - st * sm) / d : NAN;
}

void set_window(MeltingAnalysis& a, const History& h, std::size_t from, double s) {
  a.rate_g_per_min = std::isfinite(s) ? s * 1e3 * 60 : 0.0;
  a.window_s[0] = h[from].first, a.window_s[1] = h.back().first;
}
}  // namespace

MeltingAnalysis analyse_melting(const History& h, double initial_mass_kg) {
  MeltingAnalysis a;
  if (h.size() < 2) return a;
  const double threshold = kOnsetFraction * initial_mass_kg;
  std::size_t first = h.size();  // the first row at or past the onset
  for (std::size_t i = 0; i < h.size(); ++i)
    if (h[i].second >= threshold && threshold > 0) {
      first = i;
      break;
    }
  if (first == h.size()) {  // nothing (or next to nothing) melted: the slope of the last half
    std::size_t from = 0;
    while (from + 1 < h.size() && h[from].first < 0.5 * h.back().first) ++from;
    if (h.size() - from >= 2) set_window(a, h, from, slope(h, from, h.size()));
    return a;
  }
  if (first == 0) {
    a.onset_s = h[0].first;
  } else {
    const auto [t0, m0] = h[first - 1];
    const auto [t1, m1] = h[first];
    a.onset_s = t0 + (t1 - t0) * (threshold - m0) / (m1 - m0);
  }
  // The longest steady window: scan every start from the onset row on, keep the earliest that passes.
  const std::size_t n = h.size();
  for (std::size_t from = first; from + kMinRows <= n; ++from) {
    const std::size_t mid = from + (n - from) / 2;
    const double s = slope(h, from, n), s1 = slope(h, from, mid + 1), s2 = slope(h, mid, n);
    if (s > 0 && std::isfinite(s1) && std::isfinite(s2) && std::abs(s2 - s1) <= kSteadyTolerance * s) {
      set_window(a, h, from, s);
      a.steady = true;
      return a;
    }
  }
  if (n - first >= 2) set_window(a, h, first, slope(h, first, n));
  else set_window(a, h, n - 2, slope(h, n - 2, n));
  return a;
}

double rate_over(const History& h, double from_s, double to_s) {
  std::size_t a = 0, b = h.size();
  while (a < b && h[a].first < from_s) ++a;
  while (b > a && h[b - 1].first > to_s) --b;
  const double s = slope(h, a, b);
  return std::isfinite(s) ? s * 1e3 * 60 : 0.0;
}

}  // namespace meltsim::solver
