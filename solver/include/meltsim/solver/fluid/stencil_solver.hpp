#pragma once
// Symmetric 7-point systems on the grid's cells or faces, solved by conjugate gradients with a
// Jacobi, an incomplete-Cholesky (IC(0), no fill) or a multigrid preconditioner. Both the viscous
// (momentum) and the pressure system have this shape; the matrix keeps a fixed layout (one row per
// cell or face, six neighbour slots) so a time step only rewrites numbers and nothing is allocated
// after the first solve.
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace meltsim::solver::fluid {

struct StencilMatrix {
  // Row r: diag[r] x[r] + sum_m off[r][m] x[nbr[r][m]] (nbr -1: no neighbour). Only rows listed
  // in `active` are unknowns; the others keep the value they have in x.
  std::vector<double> diag;
  std::vector<std::array<double, 6>> off;
  std::vector<std::array<int, 6>> nbr;
  std::vector<int> active;
  // When the rows are the cells of a dims[0] x dims[1] x dims[2] grid (row (k ny + j) nx + i) and
  // slot m couples along axis m / 2: enables the multigrid preconditioner. Zeros: no grid shape.
  std::array<int, 3> dims{0, 0, 0};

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
  multigrid,            // a V-cycle (StencilMultigrid) on grid-shaped systems (dims) that are not
                        // nearly diagonal (sum |off| / diag > 0.5 somewhere); IC(0) on the others
};

// A multigrid V-cycle as the preconditioner of ConjugateGradient for 7-point systems on the cells or
// faces of a grid (StencilMatrix::dims set): aggregation of 2 x 2 x 2 rows (unsmoothed, Galerkin coarse
// operators P^T A P, again 7-point stencils on the halved grid), symmetric Gauss-Seidel smoothing
// (forward before, backward after the coarse correction: a symmetric preconditioner, as CG needs),
// a dense Cholesky factorisation on the coarsest level. Handles singular (pure Neumann) systems:
// a zero pivot on the coarsest level pins that unknown.
// IC(0)-CG needs iterations growing with the grid's extent; this one's hardly grow (11 -> 12 for
// the dam break's pressure from 160 x 80 to 320 x 160 cells).
class StencilMultigrid {
 public:
  int smoothing = 1;  // Gauss-Seidel sweeps before and after the coarse correction (2: more work than it saves)
  // Scale of the coarse correction: aggregation's coarse operator is too stiff (2x for a 2D
  // Laplacian). Dam break pressure: 29, 15, 11, 10 iterations at 1, 1.5, 1.8, 2 (2: no faster).
  double correction = 1.8;
  std::size_t coarsest = 128;  // rows solved directly

  // Builds the levels for a's present coefficients. False when a has no grid shape (dims) or its
  // neighbour slots are not the grid's directions; then apply() must not be used.
  bool setup(const StencilMatrix& a);
  // z = M^-1 r on a's active rows (one V-cycle from z = 0).
  void apply(const StencilMatrix& a, const std::vector<double>& r, std::vector<double>& z);

 private:
  struct Level {
    StencilMatrix a;          // this level's operator (rows on its grid)
    std::vector<int> parent;  // finer level's row -> row here
    std::vector<double> x, b, res, inv;  // inv: 1 / diagonal
    std::vector<std::uint8_t> seen;  // rows with a member (setup)
  };
  std::vector<Level> levels_;        // levels_[0]: the first coarse level
  std::vector<double> dense_;        // Cholesky factor of the coarsest operator (row-major, lower)
  std::vector<int> dense_rows_;      // coarsest level's active rows, in order
  std::vector<int> dense_index_;     // row -> position in dense_rows_
  std::vector<double> dense_rhs_;
  std::vector<double> fine_res_, fine_inv_;  // the finest level's residual and 1 / diagonal

  void cycle(std::size_t l, const StencilMatrix& a, const std::vector<double>& inv, const std::vector<double>& b,
             std::vector<double>& x, std::vector<double>& res);
  void factor_dense(const StencilMatrix& a);
  void solve_dense(const std::vector<double>& b, std::vector<double>& x);
};

// The null space of a singular (pure Neumann) system: a constant on each group of rows. group ==
// nullptr: one constant over all active rows; else group[r] is row r's group (0..groups-1), or -1
// for a row that is not singular (a cell cut off from every other, with an equation of its own).
struct NullSpace {
  bool singular = false;
  const std::vector<int>* group = nullptr;
  int groups = 0;
};

class ConjugateGradient {
 public:
  double tolerance = 1e-10;  // on |r| / |b|
  int max_iterations = 5000;
  Preconditioner preconditioner = Preconditioner::incomplete_cholesky;

  explicit ConjugateGradient(std::size_t rows = 0) { resize(rows); }
  void resize(std::size_t rows);
  // Solves A x = b on A's active rows, starting from x. A singular A (pure Neumann pressure, each
  // connected region a constant null vector): b's mean is removed first in each group (a closed
  // region cannot take a net volume source) and so is the mean of every iterate's residual, so
  // that no residual is left where A cannot reach it. b is not modified.
  SolveReport solve(const StencilMatrix& a, const std::vector<double>& b, std::vector<double>& x,
                    const NullSpace& null_space);
  // singular: one constant null vector over all active rows.
  SolveReport solve(const StencilMatrix& a, const std::vector<double>& b, std::vector<double>& x,
                    bool singular = false) {
    return solve(a, b, x, NullSpace{singular});
  }

 private:
  std::vector<double> b_, r_, z_, p_, q_, ic_diag_;
  std::vector<double> group_sum_, group_count_;  // per null-space group; grow with the groups only
  void remove_means(const std::vector<int>& rows, const NullSpace& ns, std::vector<double>& v);
  StencilMultigrid multigrid_;
  bool use_multigrid_ = false;  // this solve: a grid-shaped system with preconditioner multigrid
  void factorize(const StencilMatrix& a);  // IC(0) pivots
  void precondition(const StencilMatrix& a, const std::vector<double>& r, std::vector<double>& z);
};

}  // namespace meltsim::solver::fluid
