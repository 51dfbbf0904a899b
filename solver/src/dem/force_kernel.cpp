#include <meltsim/solver/dem/force_kernel.hpp>

#include <stdexcept>
#include <type_traits>

#include "simd_hertz_history.hpp"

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

template <class Normal, class Tangential, class Rolling, bool Heat>
class Kernel final : public ForceKernel {
  using I = Interaction<Normal, Tangential, Rolling>;
  bool vectorised_;  // the SIMD pair loop where one is built for this combination

 public:
  explicit Kernel(bool vectorised) : vectorised_(vectorised) {}
  int history() const override { return I::history; }
  bool heat() const override { return Heat; }
  std::string name() const override {
    return std::string(Normal::name) + "/" + Tangential::name + "/" + Rolling::name + (Heat ? "/heat" : "");
  }

  ContactPower pairs(Particles& p, NeighborList& list, const MaterialPair& m, const ContactHeat& heat, double dt,
                     std::size_t lo, std::size_t hi, double* ghost) const override {
#ifdef MELTSIM_SIMD_HERTZ_HISTORY
    if constexpr (std::is_same_v<I, Interaction<HertzNormal, HistoryTangential, NoRolling>>)
      if (vectorised_) return simd_hertz_history_pairs<Heat>(p, list, m, heat, dt, lo, hi, ghost);
#endif
    const auto [fx, fy, fz, tx, ty, tz, q, gfx, gfy, gfz, gtx, gty, gtz, gq] = pair_targets(p, ghost);
    const double* temp = p.temperature.data();
    // the heat settings in registers (stores through double* could alias the struct's doubles)
    const bool conduction = heat.conduction, friction = heat.friction;
    const double kpp = heat.pp_conductivity, scale_pp = heat.pp_overlap_scale;
    const double* x = p.x.data();
    const double *y = p.y.data(), *z = p.z.data(), *r = p.radius.data(), *ms = p.mass.data();
    const double *pvx = p.pvx.data(), *pvy = p.pvy.data(), *pvz = p.pvz.data();
    const double *pwx = p.pwx.data(), *pwy = p.pwy.data(), *pwz = p.pwz.data();
    const std::uint32_t* start = list.start.data();
    const std::uint32_t* js = list.j.data();
    double* hist = list.history.data();
    double dissipated = 0;
    for (std::size_t i = lo; i < hi; ++i) {
      // i's values stay in registers across its neighbours; its sums are written once
      const double xi = x[i], yi = y[i], zi = z[i], ri = r[i], mi = ms[i];
      const double vxi = pvx[i], vyi = pvy[i], vzi = pvz[i], wxi = pwx[i], wyi = pwy[i], wzi = pwz[i];
      double fxi = 0, fyi = 0, fzi = 0, txi = 0, tyi = 0, tzi = 0, qi = 0;
      const double Ti = Heat ? temp[i] : 0.0;
      for (std::uint32_t k = start[i]; k < start[i + 1]; ++k) {
        const std::size_t jj = js[k];
        double* h = I::history ? hist + std::size_t(k) * I::history : nullptr;
        const double dx = xi - x[jj], dy = yi - y[jj], dz = zi - z[jj];
        const double rj = r[jj], rs = ri + rj;
        const double d2 = dx * dx + dy * dy + dz * dz;
        if (d2 >= rs * rs) {
          for (int s = 0; s < I::history; ++s) h[s] = 0;  // contact ended: forget its history
          continue;
        }
        const double d = std::sqrt(d2), inv = 1.0 / d, mj = ms[jj];
        const double nx = dx * inv, ny = dy * inv, nz = dz * inv;
        ContactOutput out;
        contact<I>(m, nx, ny, nz, rs - d, ri * rj / rs, mi * mj / (mi + mj), ri, rj, vxi - pvx[jj], vyi - pvy[jj],
                   vzi - pvz[jj], wxi, wyi, wzi, pwx[jj], pwy[jj], pwz[jj], dt, h, out);
        const double Fx = out.fn * nx + out.ftx, Fy = out.fn * ny + out.fty, Fz = out.fn * nz + out.ftz;
        fxi += Fx, fyi += Fy, fzi += Fz;
        // torque = lever x F_t, the lever -r_i n on i and +r_j n on j (F_t reversed): both -r (n x F_t)
        const double cx = ny * out.ftz - nz * out.fty, cy = nz * out.ftx - nx * out.ftz, cz = nx * out.fty - ny * out.ftx;
        txi += -ri * cx + out.trx, tyi += -ri * cy + out.try_, tzi += -ri * cz + out.trz;
        const bool mine = jj < hi;
        (mine ? fx : gfx)[jj] -= Fx, (mine ? fy : gfy)[jj] -= Fy, (mine ? fz : gfz)[jj] -= Fz;
        (mine ? tx : gtx)[jj] += -rj * cx - out.trx, (mine ? ty : gty)[jj] += -rj * cy - out.try_;
        (mine ? tz : gtz)[jj] += -rj * cz - out.trz;
        dissipated += out.dissipation;
        if constexpr (Heat) {
          // J this step: conduction from j to i, and half the dissipated power each (one material)
          const double cond =
              conduction ? kpp * sqrt_lens_area(ri, rj, scale_pp * (rs - d)) * (temp[jj] - Ti) * dt : 0.0;
          const double fric = friction ? 0.5 * out.dissipation * dt : 0.0;
          qi += cond + fric;
          (mine ? q : gq)[jj] += fric - cond;
        }
      }
      fx[i] += fxi, fy[i] += fyi, fz[i] += fzi, tx[i] += txi, ty[i] += tyi, tz[i] += tzi;
      if constexpr (Heat) q[i] += qi;
    }
    ContactPower power;
    power.dissipated = dissipated;
    if (Heat && heat.friction) power.friction_particles = dissipated;
    return power;
  }

  ContactPower walls(Particles& p, const WallContact* contacts, std::size_t count, const MaterialPair& m,
                     const ContactHeat& heat, const double* wall_temperature, double dt,
                     WallLoad* loads) const override {
    ContactPower power;
    for (std::size_t k = 0; k < count; ++k) {
      const WallContact& w = contacts[k];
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
      power.dissipated += out.dissipation;
      // The wall's surface moves under its reaction force and torque: work it does on the particle.
      power.wall_work += Fx * w.vx + Fy * w.vy + Fz * w.vz + out.trx * w.wx + out.try_ * w.wy + out.trz * w.wz;
      if constexpr (Heat) {
        // a wall without a temperature (NaN) is adiabatic
        const double tw = wall_temperature[w.wall];
        const double cond = heat.conduction && tw == tw ? heat.pw_conductivity *
                                                  sqrt_cap_area(p.radius[i], heat.pw_overlap_scale * w.overlap) *
                                                  (tw - p.temperature[i])
                                            : 0.0;
        const double fric = heat.friction ? heat.pw_particle_share * out.dissipation : 0.0;
        p.heat[i] += (cond + fric) * dt;
        load.heat += cond;
        power.wall_conduction += cond;
        if (heat.friction) power.friction_particles += fric, power.friction_walls += out.dissipation - fric;
      }
    }
    return power;
  }

};

template <class N, class T, class R>
std::unique_ptr<ForceKernel> with_heat(bool heat, bool vectorised) {
  if (heat) return std::make_unique<Kernel<N, T, R, true>>(vectorised);
  return std::make_unique<Kernel<N, T, R, false>>(vectorised);
}

template <class N, class T>
std::unique_ptr<ForceKernel> with_rolling(const std::string& rolling, bool heat, bool vectorised) {
  if (rolling == "none") return with_heat<N, T, NoRolling>(heat, vectorised);
  if (rolling == "epsd") return with_heat<N, T, EpsdRolling>(heat, vectorised);
  throw std::invalid_argument("Unknown rolling model '" + rolling + "'. Valid: epsd, none");
}

template <class N>
std::unique_ptr<ForceKernel> with_tangential(const std::string& tangential, const std::string& rolling, bool heat,
                                             bool vectorised) {
  if (tangential == "history") return with_rolling<N, HistoryTangential>(rolling, heat, vectorised);
  if (tangential == "none") return with_rolling<N, NoTangential>(rolling, heat, vectorised);
  throw std::invalid_argument("Unknown tangential model '" + tangential + "'. Valid: history, none");
}

}  // namespace

std::unique_ptr<ForceKernel> make_force_kernel(const std::string& normal, const std::string& tangential,
                                               const std::string& rolling, bool heat, bool vectorised) {
  if (normal == "hertz") return with_tangential<HertzNormal>(tangential, rolling, heat, vectorised);
  if (normal == "hooke") return with_tangential<HookeNormal>(tangential, rolling, heat, vectorised);
  throw std::invalid_argument("Unknown normal contact model '" + normal + "'. Valid: hertz, hooke");
}

const char* vectorised_pair_loop() {
#if defined(MELTSIM_SIMD_HERTZ_HISTORY_AVX512)
  return "avx512";
#elif defined(MELTSIM_SIMD_HERTZ_HISTORY_AVX2)
  return "avx2";
#else
  return "";
#endif
}

}  // namespace meltsim::solver::dem
