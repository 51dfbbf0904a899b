#include <meltsim/solver/fluid/dam_break.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace meltsim::solver::fluid {

namespace {
double floor_front(const FlowSolver& f) {
  const Grid& g = f.topology().grid();
  return row_front(std::span(f.state.alpha).subspan(g.index(0, 0, 0), g.nx), g.h);
}
}  // namespace

double row_front(std::span<const double> alpha, double cell) {
  int last = -1;
  for (std::size_t i = 0; i < alpha.size(); ++i)
    if (alpha[i] >= 0.5) last = int(i);
  if (last < 0) return 0;
  const double a0 = alpha[last];
  const double a1 = std::size_t(last + 1) < alpha.size() ? alpha[last + 1] : a0;
  const double frac = a0 > a1 ? (a0 - 0.5) / (a0 - a1) : 0.5;
  return (last + 0.5 + frac) * cell;
}

std::vector<double> dam_break_initial_alpha(const DamBreakSettings& s) {
  const int nx = int(std::lround(s.tank_width / s.cell)), ny = int(std::lround(s.tank_height / s.cell));
  const double a = s.column_width, h = s.cell;
  std::vector<double> alpha(std::size_t(nx) * ny);
  // cell fractions by 4 x 4 sub-samples (the column's edges need not fall on faces)
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      int in = 0;
      for (int q = 0; q < 4; ++q)
        for (int p = 0; p < 4; ++p) in += ((i + (p + 0.5) / 4) * h < a) && ((j + (q + 0.5) / 4) * h < 2 * a);
      alpha[std::size_t(j) * nx + i] = in / 16.0;
    }
  return alpha;
}

std::vector<FrontSample> dam_break_front(const DamBreakSettings& s) {
  const double a = s.column_width;
  if (!(a > 0 && a < s.tank_width && 2 * a <= s.tank_height && s.cell > 0 && s.cell < a))
    throw std::invalid_argument("dam break: the column (a wide, 2a high) must fit the tank and hold cells");
  if (!(s.end_tau > 0 && s.sample_tau >= 0))
    throw std::invalid_argument("dam break: end_tau must be > 0 and sample_tau >= 0");
  Grid g;
  g.h = s.cell;
  g.nx = int(std::lround(s.tank_width / s.cell));
  g.ny = int(std::lround(s.tank_height / s.cell));
  g.nz = 1;
  FlowSettings fs;
  fs.fluid = s.fluid;
  fs.gravity = geometry::Vec3(0, -s.gravity, 0);
  fs.boundary.sides[4].kind = fs.boundary.sides[5].kind = SideKind::slip;
  fs.vof = s.vof;
  fs.courant = s.courant;
  fs.advection = s.advection;
  fs.static_pressure = s.static_pressure;
  fs.tolerance = s.tolerance;
  FlowSolver f(g, fs);
  f.state.alpha = dam_break_initial_alpha(s);
  f.initialize_pressure();

  const double time_scale = std::sqrt(a / (2 * s.gravity));  // t = tau * time_scale
  std::vector<FrontSample> out;
  const double end = s.end_tau * time_scale;
  auto sample = [&](double t, long steps) {
    FrontSample fr;
    fr.t = t;
    fr.tau = t / time_scale;
    fr.front = floor_front(f);
    fr.z = fr.front / a;
    fr.volume = f.melt_volume();
    fr.steps = steps;
    out.push_back(fr);
  };
  // sample_tau > 0: land on the sampling times exactly; 0: the solver's own steps, each sampled
  double t = 0, next = 0;
  long steps = 0;
  sample(0, 0);
  while (t < end * (1 - 1e-12)) {
    next = s.sample_tau > 0 ? std::min(end, (std::floor(t / time_scale / s.sample_tau + 1e-9) + 1) * s.sample_tau * time_scale) : end;
    const double dt = std::min(f.max_time_step(), next - t);
    f.step(dt);
    t = dt < next - t ? t + dt : next;
    ++steps;
    if (s.sample_tau == 0 || t >= next) sample(t, steps);
  }
  return out;
}

}  // namespace meltsim::solver::fluid
