#include <meltsim/solver/fluid/stencil_solver.hpp>

#include <algorithm>
#include <cmath>

namespace meltsim::solver::fluid {

namespace {
// One Gauss-Seidel sweep in row order (forward) or reversed. The neighbour updated just before
// (slot 0, -x, going forward; slot 1, +x, going back) is subtracted last and the diagonal is
// inverted beforehand: the chain from row to row is then one multiply-add and one multiply.
template <bool forward>
void gauss_seidel(const StencilMatrix& a, const std::vector<double>& inv, const std::vector<double>& b,
                  std::vector<double>& x) {
  constexpr int last = forward ? 0 : 1;
  const long n = long(a.active.size());
  for (long q = 0; q < n; ++q) {
    const int r = a.active[forward ? q : n - 1 - q];
    const auto& nb = a.nbr[r];
    const auto& off = a.off[r];
    double s = b[r];
    for (int m = 0; m < 6; ++m)
      if (m != last && nb[m] >= 0) s -= off[m] * x[nb[m]];
    if (nb[last] >= 0) s -= off[last] * x[nb[last]];
    x[r] = s * inv[r];
  }
}

void invert_diagonal(const StencilMatrix& a, std::vector<double>& inv) {
  if (inv.size() < a.diag.size()) inv.assign(a.diag.size(), 0.0);
  for (int r : a.active) inv[r] = a.diag[r] > 0 ? 1 / a.diag[r] : 0.0;  // 0: a null row (see setup)
}
}  // namespace

bool StencilMultigrid::setup(const StencilMatrix& a) {
  if (a.dims[0] <= 0 || a.dims[1] <= 0 || a.dims[2] <= 0) return false;
  levels_.reserve(32);  // `fine` points into it: no reallocation (32 halvings is beyond any grid)
  const StencilMatrix* fine = &a;
  std::size_t used = 0;
  while (fine->active.size() > coarsest) {
    const auto fd = fine->dims;
    if (fd[0] == 1 && fd[1] == 1 && fd[2] == 1) break;
    if (levels_.size() <= used) levels_.emplace_back();
    Level& L = levels_[used];
    const std::array<int, 3> cd{(fd[0] + 1) / 2, (fd[1] + 1) / 2, (fd[2] + 1) / 2};
    const std::size_t nc = std::size_t(cd[0]) * cd[1] * cd[2];
    if (L.a.diag.size() != nc) {
      L.a.resize(nc);
      L.x.assign(nc, 0.0);
      L.b.assign(nc, 0.0);
      L.res.assign(nc, 0.0);
      L.seen.assign(nc, 0);
    }
    std::fill(L.a.diag.begin(), L.a.diag.end(), 0.0);
    std::fill(L.a.off.begin(), L.a.off.end(), std::array<double, 6>{0, 0, 0, 0, 0, 0});
    std::fill(L.a.nbr.begin(), L.a.nbr.end(), std::array<int, 6>{-1, -1, -1, -1, -1, -1});
    std::fill(L.seen.begin(), L.seen.end(), 0);
    L.a.dims = cd;
    L.parent.resize(fine->diag.size());
    // the aggregates: fine cell (i, j, k) -> coarse cell (i/2, j/2, k/2)
    L.a.active.clear();
    for (int r : fine->active) {
      const int i = r % fd[0], j = (r / fd[0]) % fd[1], k = r / (fd[0] * fd[1]);
      const int c = ((k / 2) * cd[1] + j / 2) * cd[0] + i / 2;
      L.parent[r] = c;
      if (!L.seen[c]) L.a.active.push_back(c);
      L.seen[c] = 1;
    }
    // P^T A P: couplings inside an aggregate go to its diagonal, the others to the same slot
    for (int r : fine->active) {
      const int c = L.parent[r];
      L.a.diag[c] += fine->diag[r];
      for (int m = 0; m < 6; ++m) {
        const int nb = fine->nbr[r][m];
        if (nb < 0) continue;
        const int cn = L.parent[nb];
        if (cn == c) {
          L.a.diag[c] += fine->off[r][m];
        } else {
          if (L.a.nbr[c][m] >= 0 && L.a.nbr[c][m] != cn) return false;  // slots are not directions
          L.a.nbr[c][m] = cn;
          L.a.off[c][m] += fine->off[r][m];
        }
      }
    }
    // An aggregate that holds a whole closed pocket of the fine system (a few cells cut off by a
    // solid) couples to nothing: its row is zero up to round-off. Made exactly zero, the smoother
    // and the coarse solve leave it out (its unknown is the pocket's free constant).
    for (int q : L.a.active) L.res[q] = 0;
    for (int r : fine->active) L.res[L.parent[r]] += std::abs(fine->diag[r]);
    for (int q : L.a.active)
      if (L.a.diag[q] <= 1e-10 * L.res[q]) L.a.diag[q] = 0;
    std::sort(L.a.active.begin(), L.a.active.end());
    fine = &L.a;
    ++used;
  }
  levels_.resize(used);
  invert_diagonal(a, fine_inv_);
  for (auto& l : levels_) invert_diagonal(l.a, l.inv);
  factor_dense(*fine);
  return true;
}

void StencilMultigrid::apply(const StencilMatrix& a, const std::vector<double>& r, std::vector<double>& z) {
  if (fine_res_.size() < a.diag.size()) fine_res_.assign(a.diag.size(), 0.0);
  cycle(0, a, fine_inv_, r, z, fine_res_);
}

void StencilMultigrid::cycle(std::size_t l, const StencilMatrix& a, const std::vector<double>& inv,
                             const std::vector<double>& b, std::vector<double>& x, std::vector<double>& res) {
  if (l == levels_.size()) {
    solve_dense(b, x);
    return;
  }
  for (int r : a.active) x[r] = 0;
  for (int s = 0; s < smoothing; ++s) gauss_seidel<true>(a, inv, b, x);
  a.multiply(x, res);
  Level& c = levels_[l];
  for (int q : c.a.active) c.b[q] = 0;
  for (int r : a.active) c.b[c.parent[r]] += b[r] - res[r];
  cycle(l + 1, c.a, c.inv, c.b, c.x, c.res);
  for (int r : a.active) x[r] += correction * c.x[c.parent[r]];
  for (int s = 0; s < smoothing; ++s) gauss_seidel<false>(a, inv, b, x);
}

void StencilMultigrid::factor_dense(const StencilMatrix& a) {
  dense_rows_ = a.active;
  const std::size_t n = dense_rows_.size();
  dense_index_.assign(a.diag.size(), -1);
  for (std::size_t q = 0; q < n; ++q) dense_index_[dense_rows_[q]] = int(q);
  dense_.assign(n * n, 0.0);
  dense_rhs_.assign(n, 0.0);
  double largest = 0;
  for (std::size_t q = 0; q < n; ++q) {
    const int r = dense_rows_[q];
    dense_[q * n + q] += a.diag[r];
    largest = std::max(largest, std::abs(a.diag[r]));
    for (int m = 0; m < 6; ++m)
      if (a.nbr[r][m] >= 0) dense_[q * n + dense_index_[a.nbr[r][m]]] += a.off[r][m];
  }
  // Cholesky, lower triangle; a pivot at round-off level (the null space of a Neumann system)
  // pins its unknown to 0 (row and column dropped): a solution of the consistent system.
  for (std::size_t k = 0; k < n; ++k) {
    double d = dense_[k * n + k];
    for (std::size_t j = 0; j < k; ++j) d -= dense_[k * n + j] * dense_[k * n + j];
    const bool pinned = !(d > 1e-10 * largest);
    dense_[k * n + k] = pinned ? 0.0 : std::sqrt(d);
    for (std::size_t i = k + 1; i < n; ++i) {
      if (pinned) {
        dense_[i * n + k] = 0;
        continue;
      }
      double s = dense_[i * n + k];
      for (std::size_t j = 0; j < k; ++j) s -= dense_[i * n + j] * dense_[k * n + j];
      dense_[i * n + k] = s / dense_[k * n + k];
    }
  }
}

void StencilMultigrid::solve_dense(const std::vector<double>& b, std::vector<double>& x) {
  const std::size_t n = dense_rows_.size();
  auto& y = dense_rhs_;
  for (std::size_t k = 0; k < n; ++k) {
    double s = b[dense_rows_[k]];
    for (std::size_t j = 0; j < k; ++j) s -= dense_[k * n + j] * y[j];
    y[k] = dense_[k * n + k] > 0 ? s / dense_[k * n + k] : 0.0;
  }
  for (std::size_t k = n; k-- > 0;) {
    double s = y[k];
    for (std::size_t i = k + 1; i < n; ++i) s -= dense_[i * n + k] * y[i];
    y[k] = dense_[k * n + k] > 0 ? s / dense_[k * n + k] : 0.0;
  }
  for (std::size_t k = 0; k < n; ++k) x[dense_rows_[k]] = y[k];
}

}  // namespace meltsim::solver::fluid
