#include <meltsim/solver/fluid/dam_break.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace meltsim::solver::fluid {

namespace {
// The front on the floor row: the last cell with alpha >= 1/2, interpolated towards the next one.
double floor_front(const FlowSolver& f) {
  const Grid& g = f.topology().grid();
  const auto& alpha = f.state.alpha;
  int last = -1;
  for (int i = 0; i < g.nx; ++i)
    if (alpha[g.index(i, 0, 0)] >= 0.5) last = i;
  if (last < 0) return 0;
  const double a0 = alpha[g.index(last, 0, 0)];
  const double a1 = last + 1 < g.nx ? alpha[g.index(last + 1, 0, 0)] : a0;
  const double frac = a0 > a1 ? (a0 - 0.5) / (a0 - a1) : 0.5;
  return (last + 0.5 + frac) * g.h;
}
}  // namespace

std::vector<FrontSample> dam_break_front(const DamBreakSettings& s) {
  const double a = s.column_width;
  if (!(a > 0 && a < s.tank_width && 2 * a <= s.tank_height && s.cell > 0 && s.cell < a))
    throw std::invalid_argument("dam break: the column (a wide, 2a high) must fit the tank and hold cells");
  if (!(s.end_tau > 0 && s.sample_tau > 0))
    throw std::invalid_argument("dam break: end_tau and sample_tau must be > 0");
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
  FlowSolver f(g, fs);
  // the column, cell fractions by 4 x 4 sub-samples (edges need not fall on faces)
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      int in = 0;
      for (int q = 0; q < 4; ++q)
        for (int p = 0; p < 4; ++p)
          in += ((i + (p + 0.5) / 4) * g.h < a) && ((j + (q + 0.5) / 4) * g.h < 2 * a);
      f.state.alpha[g.index(i, j, 0)] = in / 16.0;
    }
  f.initialize_pressure();

  const double time_scale = std::sqrt(a / (2 * s.gravity));  // t = tau * time_scale
  std::vector<FrontSample> out;
  double t = 0, next = 0;
  while (true) {
    if (t >= next * time_scale - 1e-12) {
      FrontSample fr;
      fr.t = t;
      fr.tau = t / time_scale;
      fr.front = floor_front(f);
      fr.z = fr.front / a;
      fr.volume = f.melt_volume();
      out.push_back(fr);
      next += s.sample_tau;
      if (next > s.end_tau + 1e-9) break;
    }
    // land on the sampling times exactly
    const double dt = std::min(f.max_time_step(), next * time_scale - t);
    f.step(dt);
    t += dt;
  }
  return out;
}

}  // namespace meltsim::solver::fluid
