#pragma once
// Symmetric 7-point systems on the grid's cells or faces, solved by conjugate gradients with a
// Jacobi or an incomplete-Cholesky (IC(0), no fill) preconditioner. Both the viscous (momentum) and the
// pressure system have this shape; the matrix keeps a fixed layout (one row per cell or face, six neighbour
// slots) so a time step only rewrites numbers and nothing is allocated after construction.
#include <array>
#include <cstddef>
#include <vector>

namespace meltsim::solver::fluid {

struct StencilMatrix {
  // Row r: diag[r] x[r] + sum_m off[r][m] x[nbr[r][m]] (nbr -1: no neighbour). Only rows listed
  // in `active` are unknowns; the others keep the value they have in x.
  std::vector<double> diag;
  std::vector<std::array<double, 6>> off;
  std::vector<std::array<int, 6>> nbr;
  std::vector<int> active;

  void resize(std::size_t rows);
  // y = A x on the active rows.
  void multiply(const std::vector<double>& x, std::vector<double>& y) const;
};

struct SolveReport {
  int iterations = 0;
  double residual = 0;  // final |r| / |b| (2-norms over the active rows)
  bool converged = false;
};

enum class Preconditioner {
  jacobi,               // diagonal: cheap, parallel, many iterations
  incomplete_cholesky,  // IC(0) in index order: ~3x fewer iterations, sequential triangular solves
};

class ConjugateGradient {
 public:
  double tolerance = 1e-10;  // on |r| / |b|
  int max_iterations = 5000;
  Preconditioner preconditioner = Preconditioner::incomplete_cholesky;

  explicit ConjugateGradient(std::size_t rows = 0) { resize(rows); }
  void resize(std::size_t rows);
  // Solves A x = b on A's active rows, starting from x. `singular`: A has the constant vector
  // (on the active rows) as its null space (pure Neumann pressure); then b's mean is removed first
  // (a closed domain cannot take a net volume source) and so is the mean of every iterate's
  // residual. b is not modified.
  SolveReport solve(const StencilMatrix& a, const std::vector<double>& b, std::vector<double>& x,
                    bool singular = false);

 private:
  std::vector<double> b_, r_, z_, p_, q_, ic_diag_;
  void factorize(const StencilMatrix& a);  // IC(0) pivots
  void precondition(const StencilMatrix& a, const std::vector<double>& r, std::vector<double>& z);
};

}  // namespace meltsim::solver::fluid
