#pragma once
// Crank, The Mathematics of Diffusion, eq. 6.40 (shared/reference/benchmarks.md, "Heat"): a sphere
// of radius R at uniform T0 exchanging heat with a surface coefficient h with a medium at T_inf.
//   theta = (T - T_inf) / (T0 - T_inf),  Bi = h R / k,  Fo = alpha t / R^2,
//   eigenvalues z_n: 1 - z cot z = Bi, one in each ((n-1) pi, n pi),
//   centre theta = sum C_n exp(-z_n^2 Fo),  C_n = 4 (sin z_n - z_n cos z_n) / (2 z_n - sin 2 z_n),
//   mean theta   = sum 6 Bi^2 exp(-z_n^2 Fo) / (z_n^2 (z_n^2 + Bi (Bi - 1))).
// Fixed surface temperature (Bi -> inf): z_n = n pi, mean theta = sum 6 / (n pi)^2 exp(-(n pi)^2 Fo),
// centre theta = sum 2 (-1)^(n+1) exp(-(n pi)^2 Fo).
#include <cmath>
#include <numbers>
#include <vector>

namespace meltsim::test {

class CrankSphere {
 public:
  // bi <= 0 means the fixed-surface-temperature limit.
  explicit CrankSphere(double bi, int terms = 200) : bi_(bi) {
    const double pi = std::numbers::pi;
    for (int n = 1; n <= terms; ++n) z_.push_back(bi > 0 ? root(bi, (n - 1) * pi, n * pi) : n * pi);
  }

  double eigenvalue(int n) const { return z_[n - 1]; }  // n >= 1

  double mean(double fo) const {
    double s = 0;
    for (double z : z_) {
      const double w = bi_ > 0 ? 6 * bi_ * bi_ / (z * z * (z * z + bi_ * (bi_ - 1))) : 6 / (z * z);
      s += w * std::exp(-z * z * fo);
    }
    return s;
  }

  double centre(double fo) const {
    double s = 0;
    for (double z : z_) {
      const double cn = 4 * (std::sin(z) - z * std::cos(z)) / (2 * z - std::sin(2 * z));
      s += cn * std::exp(-z * z * fo);
    }
    return s;
  }

 private:
  // 1 - z cot z = Bi  <=>  F(z) = (1 - Bi) sin z - z cos z = 0 (smooth, no poles); F changes sign
  // across each bracket ((n-1) pi, n pi) (for n = 1, F ~ -Bi z < 0 just above 0). Bisection to the
  // last bit: each root costs ~60 evaluations, done once.
  static double root(double bi, double lo, double hi) {
    auto f = [bi](double z) { return (1 - bi) * std::sin(z) - z * std::cos(z); };
    lo = lo > 0 ? lo : 1e-9 * hi;
    double flo = f(lo);
    for (int it = 0; it < 200; ++it) {
      const double mid = 0.5 * (lo + hi);
      if (mid <= lo || mid >= hi) break;
      const double fm = f(mid);
      if ((fm < 0) == (flo < 0)) lo = mid, flo = fm;
      else hi = mid;
    }
    return 0.5 * (lo + hi);
  }

  double bi_;
  std::vector<double> z_;
};

}  // namespace meltsim::test
