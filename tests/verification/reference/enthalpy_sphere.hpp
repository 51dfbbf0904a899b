#pragma once
// An independent fine reference for a melting sphere: the explicit enthalpy method on a fixed grid
// of M equal cells in r (own code; shares nothing with solver/heat). A solid sphere at T0 < Tm in a
// medium at T_inf > Tm with a surface coefficient h; the melt leaves at once, so the surface is the
// melting front and convection acts on the shrinking solid sphere.
//   Cell j (faces j D, (j+1) D, D = R0 / M) holds its specific enthalpy E relative to the solid at
//   Tm: E < 0 solid, T = Tm + E / c; 0 <= E < L melting, T = Tm, solid fraction 1 - E / L; at E >= L
//   it is gone and its excess enthalpy passes to the cell below.
//   Conduction between cell centres, G = 4 pi k r_face^2 / D; explicit Euler at 0.8 of the stability
//   limit (dt <= m c / sum G for every cell).
//   Surface: a melting outer cell has the surface at Tm, q = h 4 pi R^2 (T_inf - Tm), R from its
//   solid volume; a solid outer cell exchanges through its half cell and the film:
//   q = (T_inf - T) / (1 / (h A) + (D / 2) / (k A)), A = 4 pi (outer face)^2.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace meltsim::test {

struct EnthalpySphere {
  double radius = 0, density = 0, conductivity = 0, heat_capacity = 0;
  double melting_temperature = 0, latent_heat = 0, initial_temperature = 0;
  double h = 0, fluid_temperature = 0;
  int cells = 1000;
  double r_min = 0.1;            // fraction of the radius: the melting time is when R falls below it
  double sample_interval = 0.01;  // s
  double t_max = 1000;            // s

  struct Result {
    std::vector<double> time, radius;  // samples at k sample_interval while R >= r_min R0
    double melt_time = -1;             // s, R crosses r_min R0 (interpolated in the step)
    double onset_time = -1;            // s, first step with a melting outer cell
    double heat_in = 0;                // J, surface heat up to the melting time
    double energy_residual = 0;        // J, heat_in - (enthalpy change + melted mass L) at the melting time
    double dt = 0;                     // s
  };

  Result run() const {
    const double pi = std::numbers::pi, c = heat_capacity, tm = melting_temperature, lat = latent_heat;
    const int m = cells;
    const double dr = radius / m;
    std::vector<double> mass(m), g(m, 0.0), e(m, c * (initial_temperature - tm)), t(m), flux(m);
    for (int j = 0; j < m; ++j) {
      const double a = j * dr, b = (j + 1) * dr;
      mass[j] = density * 4.0 / 3.0 * pi * (b * b * b - a * a * a);
      if (j + 1 < m) g[j] = 4 * pi * conductivity * b * b / dr;  // between j and j + 1
    }
    const double surface_g_max = 4 * pi * radius * radius / (1 / h + 0.5 * dr / conductivity);
    double dt = 1e30;
    for (int j = 0; j < m; ++j) {
      const double sum_g = (j > 0 ? g[j - 1] : 0.0) + g[j] + (j == m - 1 ? surface_g_max : 0.0);
      dt = std::min(dt, mass[j] * c / sum_g);
    }
    dt *= 0.8;
    std::vector<double> dt_over_m(m);
    for (int j = 0; j < m; ++j) dt_over_m[j] = dt / mass[j];

    auto solid_radius = [&](int top) {
      if (top == 0) return 0.0;
      const int o = top - 1;
      const double a = o * dr, b = (o + 1) * dr, solid = e[o] >= 0 ? 1 - e[o] / lat : 1.0;
      return std::cbrt(a * a * a + solid * (b * b * b - a * a * a));
    };
    auto enthalpy = [&](int top) {  // J, relative to the solid at Tm, solid cells and the melting one
      double s = 0;
      for (int j = 0; j < top; ++j) s += mass[j] * e[j];
      return s;
    };

    Result res;
    res.dt = dt;
    const double e0 = enthalpy(m);
    double melted_latent = 0;  // J: L times the melted mass, whole cells when they go
    int top = m;
    double time = 0, r_prev = radius, next_sample = 0;
    const double r_stop = r_min * radius;
    while (time < t_max) {
      if (time >= next_sample - 1e-12) {
        res.time.push_back(time), res.radius.push_back(r_prev);
        next_sample += sample_interval;
      }
      for (int j = 0; j < top; ++j) t[j] = tm + std::min(e[j], 0.0) / c;
      for (int j = 0; j + 1 < top; ++j) flux[j] = g[j] * (t[j + 1] - t[j]);  // into j from j + 1
      const int o = top - 1;
      double q;
      if (e[o] >= 0) {
        if (res.onset_time < 0) res.onset_time = time;
        const double r = solid_radius(top);
        q = h * 4 * pi * r * r * (fluid_temperature - tm);
      } else {
        const double area = 4 * pi * (o + 1) * dr * (o + 1) * dr;
        q = (fluid_temperature - t[o]) / (1 / (h * area) + 0.5 * dr / (conductivity * area));
      }
      flux[o] = q;
      res.heat_in += q * dt;
      e[0] += dt_over_m[0] * flux[0];  // with one cell left, flux[0] is the surface heat
      for (int j = 1; j < top; ++j) e[j] += dt_over_m[j] * (flux[j] - flux[j - 1]);
      while (top > 0 && e[top - 1] >= lat) {  // cell gone: its excess enthalpy goes on inwards
        const double excess = (e[top - 1] - lat) * mass[top - 1];
        melted_latent += lat * mass[top - 1];
        --top;
        if (top > 0) e[top - 1] += excess / mass[top - 1];
        else melted_latent += excess;  // nothing left to take it: book it with the melt
      }
      time += dt;
      const double r = solid_radius(top);
      if (r < r_stop) {
        res.melt_time = time - dt * (r_stop - r) / (r_prev - r);
        // Books at the end of this step: the melting outer cell's melted part is E / L of it.
        const double partial = top > 0 && e[top - 1] > 0 ? mass[top - 1] * e[top - 1] : 0.0;
        const double change = enthalpy(top) - partial - e0;  // solid enthalpy change
        res.energy_residual = res.heat_in - (change + melted_latent + partial);
        break;
      }
      r_prev = r;
    }
    return res;
  }
};

}  // namespace meltsim::test
