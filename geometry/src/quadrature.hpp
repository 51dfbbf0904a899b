#pragma once
// Private: Gauss-Legendre quadrature for the analytic volumes (smooth integrands, few kinks).
namespace meltsim::geometry::analytic::detail {

// ∫_a^b f, 64 panels of 4 points; 0 for an empty interval.
template <class F>
double integrate(F f, double a, double b) {
  static constexpr double x[4] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563,
                                  0.8611363115940526};
  static constexpr double w[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461,
                                  0.3478548451374538};
  if (!(b > a)) return 0;
  const int panels = 64;
  const double h = (b - a) / panels;
  double s = 0;
  for (int p = 0; p < panels; ++p) {
    const double c = a + (p + 0.5) * h;
    for (int i = 0; i < 4; ++i) s += w[i] * f(c + 0.5 * h * x[i]);
  }
  return s * 0.5 * h;
}

}  // namespace meltsim::geometry::analytic::detail
