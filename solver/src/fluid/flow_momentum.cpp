// The momentum predictor of FlowSolver (Eq. 17 per cell volume) for one velocity component d:
// explicit advection, gravity, old pressure gradient and surface tension on the right-hand side;
// inertia, the drag K and the viscous term implicit in a symmetric 7-point system on the d-faces.
#include <meltsim/solver/fluid/flow_solver.hpp>

#include <cmath>
#include <stdexcept>
#include <string>

namespace meltsim::solver::fluid {

namespace {
// van Leer's limited slope from the differences on either side: their harmonic mean, 0 at an extremum.
double van_leer(double a, double b) { return a * b > 0 ? 2 * a * b / (a + b) : 0.0; }
}  // namespace

FlowSolver::Tangential FlowSolver::tangential(int d, const std::array<int, 3>& ijk, int e, int s) const {
  Tangential t;
  const long fn = topo_.face_neighbor(d, ijk, e, s);
  if (fn < 0) {  // beyond the domain side
    const Side& side = settings_.boundary.sides[2 * e + (s > 0 ? 1 : 0)];
    t.wall = side.kind == SideKind::wall;
    t.value = side.velocity[d];
    return t;
  }
  if (topo_.open(d, fn)) {
    t.face = fn;
    return t;
  }
  // Closed because a solid cell touches it: a wall moving with the solid cell(s).
  const long lo = topo_.face_lo(d, fn), hi = topo_.face_hi(d, fn);
  int count = 0;
  for (long c : {lo, hi})
    if (c >= 0 && topo_.solid(c)) t.value += inputs.wall_velocity[c][d], ++count;
  if (count > 0) t.value /= count;
  t.wall = true;
  return t;
}

double FlowSolver::body_force(int d, long lo, long hi) const {
  const double rho_f = 0.5 * (rho_[lo] + rho_[hi]);
  double force = rho_f * settings_.gravity[d];
  if (settings_.fluid.surface_tension > 0) {
    // CSF, Eq. 17: sigma kappa grad(alpha), curvature from the cells that see the interface; on
    // the face like the pressure gradient, so that a pressure jump can balance it
    const bool wl = kappa_[lo] != 0, wh = kappa_[hi] != 0;
    const double kappa = (wl && wh) ? 0.5 * (kappa_[lo] + kappa_[hi]) : kappa_[lo] + kappa_[hi];
    force += settings_.fluid.surface_tension * kappa * (state.alpha[hi] - state.alpha[lo]) / grid_.h;
  }
  return force;
}

void FlowSolver::predict_momentum(int d, double dt) {
  const double h = grid_.h, h2 = h * h;
  const auto& u = state.u;
  StencilMatrix& a = viscous_[d];
  a.active = topo_.open_faces(d);  // same capacity every step: no allocation
  const auto& faces = a.active;
  const long nf = long(faces.size());
#pragma omp parallel for schedule(static) if (nf > 16384)
  for (long q = 0; q < nf; ++q) {
    const int f = faces[q];
    const auto ijk = topo_.face_ijk(d, f);
    const long lo = topo_.face_lo(d, f), hi = topo_.face_hi(d, f);
    const double eps_f = 0.5 * (eps_[lo] + eps_[hi]);
    const double rho_f = 0.5 * (rho_[lo] + rho_[hi]);
    const double k_f = 0.5 * (inputs.drag[lo] + inputs.drag[hi]);
    // the face value of the product: each cell gives half its K <u_p> to each of its two faces (the
    // product of two face means gives a lone particle's cell a quarter per face, half the force)
    const double kup_f = 0.5 * (inputs.drag[lo] * inputs.particle_velocity[lo][d] +
                                inputs.drag[hi] * inputs.particle_velocity[hi][d]);
    const double mu_face = 0.5 * (mu_eps_[lo] + mu_eps_[hi]);
    const double uP = u[d][f];

    double diag = eps_f * rho_f / dt + k_f;
    double rhs = eps_f * rho_f * uP / dt + kup_f;
    double advection = 0;  // u . grad u_d (FlowSettings::advection)
    // u_d one step along e (side s) beyond the open face `face`, by the same rules as the first
    // neighbours (closed d-face: 0; wall: ghost; slip: zero gradient); false: none (periodic self)
    auto far_value = [&](int e, long face, int s, double& v) {
      const auto fijk = topo_.face_ijk(d, face);
      if (e == d) {
        const long fn = topo_.face_neighbor(d, fijk, d, s);
        if (fn < 0 || fn == face) return false;
        v = topo_.open(d, fn) ? u[d][fn] : 0.0;
        return true;
      }
      const Tangential t = tangential(d, fijk, e, s);
      if (t.face == face) return false;
      v = t.face >= 0 ? u[d][t.face] : (t.wall ? 2 * t.value - u[d][face] : u[d][face]);
      return true;
    };
    a.nbr[f] = {-1, -1, -1, -1, -1, -1};
    a.off[f] = {0, 0, 0, 0, 0, 0};
    for (int e = 0; e < 3; ++e) {
      // the velocity component e at this face: itself, or the mean of the four e-faces around it
      double ue = uP;
      if (e != d) {
        const auto& fl = topo_.cell_faces(std::size_t(lo));
        const auto& fh = topo_.cell_faces(std::size_t(hi));
        ue = 0.25 * (u[e][fl[2 * e]] + u[e][fl[2 * e + 1]] + u[e][fh[2 * e]] + u[e][fh[2 * e + 1]]);
      }
      std::array<double, 2> value{uP, uP};  // u_d one step along e, low and high side
      std::array<long, 2> open_nb{-1, -1};  // the open face there, else -1
      for (int s = -1; s <= 1; s += 2) {
        const int m = 2 * e + (s > 0 ? 1 : 0);
        double nb_value, coef;
        long nb_face = -1;
        if (e == d) {
          // the next d-face along d, a cell centre away; closed faces there carry u = 0 (walls)
          const long fn = topo_.face_neighbor(d, ijk, d, s);
          coef = mu_eps_[s < 0 ? lo : hi] / h2;
          if (fn == f) continue;  // a periodic axis one cell long: the face is its own neighbour
          if (topo_.open(d, fn)) nb_face = fn;
          nb_value = nb_face >= 0 ? u[d][fn] : 0.0;
        } else {
          const Tangential t = tangential(d, ijk, e, s);
          if (t.face == f) continue;
          if (t.face >= 0) {
            // viscosity on the cell edge between the two faces: mean of the four cells around it
            const long lo2 = topo_.face_lo(d, t.face), hi2 = topo_.face_hi(d, t.face);
            coef = 0.25 * (mu_eps_[lo] + mu_eps_[hi] + mu_eps_[lo2] + mu_eps_[hi2]) / h2;
            nb_face = t.face;
            nb_value = u[d][t.face];
          } else if (t.wall) {
            coef = 2 * mu_face / h2;      // the wall is half a cell away
            nb_value = 2 * t.value - uP;  // ghost value for the advection difference
            rhs += coef * t.value;
            diag += coef;
            coef = 0;
          } else {
            coef = 0;  // slip: no shear, zero gradient
            nb_value = uP;
          }
        }
        if (coef > 0) {
          diag += coef;
          if (nb_face >= 0) {
            a.nbr[f][m] = int(nb_face);
            a.off[f][m] = -coef;
          } else {
            rhs += coef * nb_value;
          }
        }
        value[s > 0] = nb_value;
        open_nb[s > 0] = nb_face;
      }
      if (ue == 0) continue;
      const double lo_v = value[0], hi_v = value[1];
      if (settings_.advection == MomentumAdvection::upwind) {
        advection += ue * (ue > 0 ? uP - lo_v : hi_v - uP) / h;
        continue;
      }
      // TVD (van Leer): the difference between the values half a step either side of the face,
      // each reconstructed from its upwind side with a limited slope. The upwind neighbour's slope
      // needs the face beyond it: first order when the neighbour is a wall or slip ghost.
      const double slope = van_leer(uP - lo_v, hi_v - uP);
      const int up = ue > 0 ? 0 : 1;
      double far = 0, slope_up = 0;
      if (open_nb[up] >= 0 && far_value(e, open_nb[up], ue > 0 ? -1 : 1, far))
        slope_up = ue > 0 ? van_leer(lo_v - far, uP - lo_v) : van_leer(hi_v - uP, far - hi_v);
      advection += ue * (ue > 0 ? (uP + 0.5 * slope) - (lo_v + 0.5 * slope_up)
                                : (hi_v - 0.5 * slope_up) - (uP - 0.5 * slope)) / h;
    }
    const double force = body_force(d, lo, hi) - rho_f * advection;
    rhs += eps_f * force;
    a.diag[f] = diag;
    rhs_face_[d][f] = rhs - eps_f * (state.p[hi] - state.p[lo]) / h;
    u_star_[d][f] = uP;  // initial guess
    beta_[d][f] = eps_f / (eps_f * rho_f / dt + k_f);
  }
  // closed faces keep u = 0 (no flow into walls and solids)
  const long all = long(topo_.faces(d));
  for (long f = 0; f < all; ++f)
    if (!topo_.open(d, f)) u_star_[d][f] = 0;
  report_.viscous[d] = cg_.solve(a, rhs_face_[d], u_star_[d]);
  if (!report_.viscous[d].converged)
    throw std::runtime_error("fluid: the momentum solve (direction " + std::to_string(d) +
                             ") did not converge: residual " + std::to_string(report_.viscous[d].residual) +
                             " after " + std::to_string(report_.viscous[d].iterations) + " iterations");
}

}  // namespace meltsim::solver::fluid
