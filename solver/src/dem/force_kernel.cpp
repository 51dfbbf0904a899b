#include <meltsim/solver/dem/force_kernel.hpp>

#include <omp.h>

#include <stdexcept>

namespace meltsim::solver::dem {

namespace {

// Contact kinematics of body i against body j (or a wall: r_j = 0, w_j = 0, v_j = wall velocity).
template <class I>
inline void contact(const MaterialPair& m, double nx, double ny, double nz, double overlap, double r_eff,
                    double m_eff, double ri, double rj, double dvx, double dvy, double dvz, double wix, double wiy,
                    double wiz, double wjx, double wjy, double wjz, double dt, double* h, ContactOutput& out) {
  // v_rel at the contact point = (v_i - v_j) - (r_i w_i + r_j w_j) x n
  const double sx = ri * wix + rj * wjx, sy = ri * wiy + rj * wjy, sz = ri * wiz + rj * wjz;
  const double vrx = dvx - (sy * nz - sz * ny), vry = dvy - (sz * nx - sx * nz), vrz = dvz - (sx * ny - sy * nx);
  const double vn = vrx * nx + vry * ny + vrz * nz;
  ContactInput c{overlap, nx, ny, nz, r_eff, m_eff, vn, vrx - vn * nx, vry - vn * ny, vrz - vn * nz,
                 wix - wjx, wiy - wjy, wiz - wjz, dt};
  I::compute(m, c, h, out);
}

template <class Normal, class Tangential, class Rolling>
class Kernel final : public ForceKernel {
  using I = Interaction<Normal, Tangential, Rolling>;

 public:
  int history() const override { return I::history; }
  std::string name() const override {
    return std::string(Normal::name) + "/" + Tangential::name + "/" + Rolling::name;
  }

  double pairs(Particles& p, NeighborList& list, const MaterialPair& m, double dt, const double gravity[3]) override {
    const std::size_t n = p.size();
    const int threads = n > kParallelMin ? omp_get_max_threads() : 1;
    // Threads > 0 add into private buffers (a pair writes to both of its particles), reduced at the end.
    buffers_.resize(std::size_t(threads > 1 ? threads - 1 : 0));
    double dissipated = 0;
#pragma omp parallel reduction(+ : dissipated) num_threads(threads)
    {
      const int t = omp_get_thread_num();
      double* fx = p.fx.data();
      double *fy = p.fy.data(), *fz = p.fz.data(), *tx = p.tx.data(), *ty = p.ty.data(), *tz = p.tz.data();
      if (t > 0) {
        auto& b = buffers_[t - 1];
        b.assign(6 * n, 0.0);
        fx = b.data(), fy = fx + n, fz = fx + 2 * n, tx = fx + 3 * n, ty = fx + 4 * n, tz = fx + 5 * n;
      }
      // Forces start from gravity, torques from zero (each thread its share, before any pair adds).
      double *Fx = p.fx.data(), *Fy = p.fy.data(), *Fz = p.fz.data(), *Tx = p.tx.data(), *Ty = p.ty.data(),
             *Tz = p.tz.data();
#pragma omp for schedule(static)
      for (std::size_t i = 0; i < n; ++i) {
        const double mi = p.mass[i];
        Fx[i] = mi * gravity[0], Fy[i] = mi * gravity[1], Fz[i] = mi * gravity[2];
        Tx[i] = 0, Ty[i] = 0, Tz[i] = 0;
      }
      const double* x = p.x.data();
      const double *y = p.y.data(), *z = p.z.data(), *r = p.radius.data(), *ms = p.mass.data();
#pragma omp for schedule(static)
      for (std::size_t i = 0; i < n; ++i) {
        // i's values stay in registers across its neighbours; its sums are written once
        const double xi = x[i], yi = y[i], zi = z[i], ri = r[i], mi = ms[i];
        const double vxi = p.pvx[i], vyi = p.pvy[i], vzi = p.pvz[i], wxi = p.pwx[i], wyi = p.pwy[i], wzi = p.pwz[i];
        double fxi = 0, fyi = 0, fzi = 0, txi = 0, tyi = 0, tzi = 0;
        for (std::uint32_t k = list.start[i]; k < list.start[i + 1]; ++k) {
          const std::size_t jj = list.j[k];
          double* h = I::history ? &list.history[std::size_t(k) * I::history] : nullptr;
          const double dx = xi - x[jj], dy = yi - y[jj], dz = zi - z[jj];
          const double rs = ri + r[jj];
          const double d2 = dx * dx + dy * dy + dz * dz;
          if (d2 >= rs * rs) {
            for (int s = 0; s < I::history; ++s) h[s] = 0;  // contact ended: forget its history
            continue;
          }
          const double d = std::sqrt(d2), inv = 1.0 / d;
          const double nx = dx * inv, ny = dy * inv, nz = dz * inv;
          ContactOutput out;
          contact<I>(m, nx, ny, nz, rs - d, ri * r[jj] / rs, mi * ms[jj] / (mi + ms[jj]), ri, r[jj], vxi - p.pvx[jj],
                     vyi - p.pvy[jj], vzi - p.pvz[jj], wxi, wyi, wzi, p.pwx[jj], p.pwy[jj], p.pwz[jj], dt, h, out);
          const double Fx = out.fn * nx + out.ftx, Fy = out.fn * ny + out.fty, Fz = out.fn * nz + out.ftz;
          fxi += Fx, fyi += Fy, fzi += Fz;
          fx[jj] -= Fx, fy[jj] -= Fy, fz[jj] -= Fz;
          // torque = lever x F_t, the lever -r_i n on i and +r_j n on j (F_t reversed): both -r (n x F_t)
          const double cx = ny * out.ftz - nz * out.fty, cy = nz * out.ftx - nx * out.ftz, cz = nx * out.fty - ny * out.ftx;
          txi += -ri * cx + out.trx, tyi += -ri * cy + out.try_, tzi += -ri * cz + out.trz;
          tx[jj] += -r[jj] * cx - out.trx, ty[jj] += -r[jj] * cy - out.try_, tz[jj] += -r[jj] * cz - out.trz;
          dissipated += out.dissipation;
        }
        fx[i] += fxi, fy[i] += fyi, fz[i] += fzi, tx[i] += txi, ty[i] += tyi, tz[i] += tzi;
      }
      // the implicit barrier above: every buffer is complete; reduce them, each thread its share
      if (threads > 1) {
#pragma omp for schedule(static)
        for (std::size_t i = 0; i < n; ++i)
          for (const auto& b : buffers_) {
            Fx[i] += b[i], Fy[i] += b[n + i], Fz[i] += b[2 * n + i];
            Tx[i] += b[3 * n + i], Ty[i] += b[4 * n + i], Tz[i] += b[5 * n + i];
          }
      }
    }
    return dissipated;
  }

  void walls(Particles& p, const std::vector<WallContact>& contacts, const MaterialPair& m, double dt,
             std::vector<WallLoad>& loads) override {
    // Few particles touch walls; one thread keeps the per-particle sums free of races.
    for (const auto& w : contacts) {
      const std::size_t i = w.particle;
      ContactOutput out;
      contact<I>(m, w.nx, w.ny, w.nz, w.overlap, p.radius[i], p.mass[i], p.radius[i], 0.0, p.pvx[i] - w.vx,
                 p.pvy[i] - w.vy, p.pvz[i] - w.vz, p.pwx[i], p.pwy[i], p.pwz[i], w.wx, w.wy, w.wz, dt, w.history, out);
      const double Fx = out.fn * w.nx + out.ftx, Fy = out.fn * w.ny + out.fty, Fz = out.fn * w.nz + out.ftz;
      p.fx[i] += Fx, p.fy[i] += Fy, p.fz[i] += Fz;
      const double cx = w.ny * out.ftz - w.nz * out.fty, cy = w.nz * out.ftx - w.nx * out.ftz,
                   cz = w.nx * out.fty - w.ny * out.ftx;
      p.tx[i] += -p.radius[i] * cx + out.trx, p.ty[i] += -p.radius[i] * cy + out.try_;
      p.tz[i] += -p.radius[i] * cz + out.trz;
      WallLoad& load = loads[w.wall];
      load.fx -= Fx, load.fy -= Fy, load.fz -= Fz;
      load.dissipation += out.dissipation;
    }
  }

 private:
  std::vector<std::vector<double>> buffers_;
};

template <class N, class T>
std::unique_ptr<ForceKernel> with_rolling(const std::string& rolling) {
  if (rolling == "none") return std::make_unique<Kernel<N, T, NoRolling>>();
  if (rolling == "epsd") return std::make_unique<Kernel<N, T, EpsdRolling>>();
  throw std::invalid_argument("Unknown rolling model '" + rolling + "'. Valid: epsd, none");
}

template <class N>
std::unique_ptr<ForceKernel> with_tangential(const std::string& tangential, const std::string& rolling) {
  if (tangential == "history") return with_rolling<N, HistoryTangential>(rolling);
  if (tangential == "none") return with_rolling<N, NoTangential>(rolling);
  throw std::invalid_argument("Unknown tangential model '" + tangential + "'. Valid: history, none");
}

}  // namespace

std::unique_ptr<ForceKernel> make_force_kernel(const std::string& normal, const std::string& tangential,
                                               const std::string& rolling) {
  if (normal == "hertz") return with_tangential<HertzNormal>(tangential, rolling);
  if (normal == "hooke") return with_tangential<HookeNormal>(tangential, rolling);
  throw std::invalid_argument("Unknown normal contact model '" + normal + "'. Valid: hertz, hooke");
}

}  // namespace meltsim::solver::dem
