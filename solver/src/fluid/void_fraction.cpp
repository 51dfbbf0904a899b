#include <meltsim/solver/fluid/void_fraction.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace meltsim::solver::fluid {

const std::array<geometry::Vec3, DividedVoidFraction::kPoints>& DividedVoidFraction::offsets() {
  // A low-discrepancy set of equal-volume points: directions on the golden spiral, radii stratified
  // in volume (r^3 evenly spaced) and handed out in van der Corput (base 3) order, so that radius
  // and direction are not correlated. A cell face sweeping across the particle then passes the
  // points about as fast as the volume: within 0.07 of the spherical cap (0.5 for the centre model).
  static const auto points = [] {
    constexpr int n = kPoints;
    std::array<double, n> key;
    for (int k = 0; k < n; ++k) {
      double x = 0, f = 1.0 / 3;
      for (int m = k + 1; m; m /= 3, f /= 3) x += f * (m % 3);
      key[k] = x;
    }
    std::array<geometry::Vec3, n> o;
    const double golden = std::numbers::pi * (3 - std::sqrt(5.0));
    for (int k = 0; k < n; ++k) {
      const int rank = int(std::count_if(key.begin(), key.end(), [&](double v) { return v < key[k]; }));
      const double r = std::cbrt((rank + 0.5) / n);
      const double z = 1 - 2 * (k + 0.5) / n, rho = std::sqrt(1 - z * z);
      o[k] = r * geometry::Vec3(rho * std::cos(k * golden), rho * std::sin(k * golden), z);
    }
    return o;
  }();
  return points;
}

void DividedVoidFraction::solid_volume(const dem::Particles& p, const Grid& grid, std::vector<double>& out) {
  out.assign(grid.cells(), 0.0);
  const auto& o = offsets();
  const double inv_h = 1.0 / grid.h;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r = p.radius[i], v = 4.0 / 3.0 * std::numbers::pi * r * r * r / kPoints;
    for (const auto& d : o) {
      const auto cell = [&](double x, double lo, int n) { return std::clamp(int(std::floor((x - lo) * inv_h)), 0, n - 1); };
      const int ci = cell(p.x[i] + r * d.x(), grid.origin.x(), grid.nx);
      const int cj = cell(p.y[i] + r * d.y(), grid.origin.y(), grid.ny);
      const int ck = cell(p.z[i] + r * d.z(), grid.origin.z(), grid.nz);
      out[grid.index(ci, cj, ck)] += v;
    }
  }
}

void DividedVoidFraction::void_fraction(const std::vector<double>& solid_volume, const std::vector<float>& open_fraction,
                                        const Grid& grid, std::vector<double>& eps) {
  eps.resize(grid.cells());
  const double vc = grid.cell_volume();
  for (std::size_t c = 0; c < eps.size(); ++c) {
    const double open = open_fraction[c] * vc;
    eps[c] = open > 0 ? std::clamp(1.0 - solid_volume[c] / open, kMinimum, 1.0) : 1.0;
  }
}

}  // namespace meltsim::solver::fluid
