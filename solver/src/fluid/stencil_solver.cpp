#include <meltsim/solver/fluid/stencil_solver.hpp>

#include <algorithm>
#include <cmath>

namespace meltsim::solver::fluid {

void StencilMatrix::resize(std::size_t rows) {
  diag.assign(rows, 1.0);
  off.assign(rows, {0, 0, 0, 0, 0, 0});
  nbr.assign(rows, {-1, -1, -1, -1, -1, -1});
  active.clear();
  active.reserve(rows);
}

void StencilMatrix::multiply(const std::vector<double>& x, std::vector<double>& y) const {
  const long n = long(active.size());
#pragma omp parallel for schedule(static) if (n > 16384)
  for (long a = 0; a < n; ++a) {
    const int r = active[a];
    double s = diag[r] * x[r];
    for (int m = 0; m < 6; ++m)
      if (nbr[r][m] >= 0) s += off[r][m] * x[nbr[r][m]];
    y[r] = s;
  }
}

void ConjugateGradient::resize(std::size_t rows) {
  b_.assign(rows, 0.0);
  r_.assign(rows, 0.0);
  z_.assign(rows, 0.0);
  p_.assign(rows, 0.0);
  q_.assign(rows, 0.0);
  ic_diag_.assign(rows, 0.0);
}

// IC(0) of A = (D + L) D^-1 (D + L)^T with L the strictly lower part of A (lower = smaller row
// index, the rows' natural order) and d_r = a_rr - sum_{k < r} a_rk^2 / d_k.
void ConjugateGradient::factorize(const StencilMatrix& a) {
  for (int r : a.active) {
    double d = a.diag[r];
    for (int m = 0; m < 6; ++m) {
      const int k = a.nbr[r][m];
      if (k >= 0 && k < r) d -= a.off[r][m] * a.off[r][m] / ic_diag_[k];
    }
    ic_diag_[r] = d > 1e-12 * a.diag[r] ? d : a.diag[r];  // keep the pivot positive
  }
}

void ConjugateGradient::precondition(const StencilMatrix& a, const std::vector<double>& r,
                                     std::vector<double>& z) {
  const auto& rows = a.active;
  const long n = long(rows.size());
  if (preconditioner == Preconditioner::jacobi) {
#pragma omp parallel for schedule(static) if (n > 16384)
    for (long i = 0; i < n; ++i) z[rows[i]] = r[rows[i]] / a.diag[rows[i]];
    return;
  }
  if (use_multigrid_) {
    multigrid_.apply(a, r, z);
    return;
  }
  // (D + L) y = r, then (D + L^T) z = D y, in place in z
  for (long i = 0; i < n; ++i) {
    const int row = rows[i];
    double s = r[row];
    for (int m = 0; m < 6; ++m) {
      const int k = a.nbr[row][m];
      if (k >= 0 && k < row) s -= a.off[row][m] * z[k];
    }
    z[row] = s / ic_diag_[row];
  }
  for (long i = n - 1; i >= 0; --i) {
    const int row = rows[i];
    double s = 0;
    for (int m = 0; m < 6; ++m) {
      const int k = a.nbr[row][m];
      if (k > row) s += a.off[row][m] * z[k];
    }
    z[row] -= s / ic_diag_[row];
  }
}

namespace {
// In fixed blocks summed in order, not an OpenMP reduction (which adds the threads' parts in the
// order they finish): the same result on every run and every thread count.
double dot(const std::vector<int>& rows, const std::vector<double>& a, const std::vector<double>& b) {
  const long n = long(rows.size());
  constexpr long kBlock = 8192;
  constexpr int kMaxBlocks = 256;
  const long blocks = (n + kBlock - 1) / kBlock;
  if (blocks <= 2 || blocks > kMaxBlocks) {
    double s = 0;
    for (long i = 0; i < n; ++i) s += a[rows[i]] * b[rows[i]];
    return s;
  }
  double part[kMaxBlocks];
#pragma omp parallel for schedule(static)
  for (long k = 0; k < blocks; ++k) {
    double s = 0;
    for (long i = k * kBlock; i < std::min(n, (k + 1) * kBlock); ++i) s += a[rows[i]] * b[rows[i]];
    part[k] = s;
  }
  double s = 0;
  for (long k = 0; k < blocks; ++k) s += part[k];
  return s;
}

// max over the rows of sum |off| / diag: 1 for a Laplacian, << 1 for a nearly diagonal system.
double coupling(const StencilMatrix& a) {
  double most = 0;
  for (int r : a.active) {
    double s = 0;
    for (int m = 0; m < 6; ++m)
      if (a.nbr[r][m] >= 0) s += std::abs(a.off[r][m]);
    most = std::max(most, s / std::abs(a.diag[r]));
  }
  return most;
}

}  // namespace

void ConjugateGradient::remove_means(const std::vector<int>& rows, const NullSpace& ns, std::vector<double>& v) {
  if (!ns.singular || rows.empty()) return;
  if (!ns.group) {
    double s = 0;
    for (int r : rows) s += v[r];
    const double mean = s / double(rows.size());
    for (int r : rows) v[r] -= mean;
    return;
  }
  const auto& g = *ns.group;
  if (group_sum_.size() < std::size_t(ns.groups)) group_sum_.resize(ns.groups), group_count_.resize(ns.groups);
  std::fill(group_sum_.begin(), group_sum_.begin() + ns.groups, 0.0);
  std::fill(group_count_.begin(), group_count_.begin() + ns.groups, 0.0);
  for (int r : rows)
    if (g[r] >= 0) group_sum_[g[r]] += v[r], group_count_[g[r]] += 1;
  for (int k = 0; k < ns.groups; ++k)
    if (group_count_[k] > 0) group_sum_[k] /= group_count_[k];
  for (int r : rows)
    if (g[r] >= 0) v[r] -= group_sum_[g[r]];
}

SolveReport ConjugateGradient::solve(const StencilMatrix& a, const std::vector<double>& b,
                                     std::vector<double>& x, const NullSpace& null_space) {
  if (b_.size() < a.diag.size()) resize(a.diag.size());  // sized once for the largest system
  const auto& rows = a.active;
  const long n = long(rows.size());
  SolveReport rep;
  for (int r : rows) b_[r] = b[r];
  remove_means(rows, null_space, b_);
  const double bnorm = std::sqrt(dot(rows, b_, b_));
  if (bnorm == 0) {
    for (int r : rows) x[r] = 0;
    rep.converged = true;
    return rep;
  }
  a.multiply(x, q_);
  for (int r : rows) r_[r] = b_[r] - q_[r];
  remove_means(rows, null_space, r_);
  // A nearly diagonal system (inertia over weak viscosity: water's momentum) takes IC(0) a few
  // iterations at any size; a hierarchy would not pay there.
  use_multigrid_ = preconditioner == Preconditioner::multigrid && coupling(a) > 0.5 && multigrid_.setup(a);
  if (preconditioner != Preconditioner::jacobi && !use_multigrid_) factorize(a);
  precondition(a, r_, z_);
  for (int r : rows) p_[r] = z_[r];
  double rz = dot(rows, r_, z_);
  double rnorm = std::sqrt(dot(rows, r_, r_));
  while (rnorm > tolerance * bnorm && rep.iterations < max_iterations) {
    a.multiply(p_, q_);
    const double step = rz / dot(rows, p_, q_);
#pragma omp parallel for schedule(static) if (n > 16384)
    for (long i = 0; i < n; ++i) {
      const int r = rows[i];
      x[r] += step * p_[r];
      r_[r] -= step * q_[r];
    }
    remove_means(rows, null_space, r_);
    precondition(a, r_, z_);
    const double rz_new = dot(rows, r_, z_);
    const double beta = rz_new / rz;
    rz = rz_new;
#pragma omp parallel for schedule(static) if (n > 16384)
    for (long i = 0; i < n; ++i) p_[rows[i]] = z_[rows[i]] + beta * p_[rows[i]];
    rnorm = std::sqrt(dot(rows, r_, r_));
    ++rep.iterations;
  }
  rep.residual = rnorm / bnorm;
  rep.converged = rnorm <= tolerance * bnorm;
  return rep;
}

}  // namespace meltsim::solver::fluid
