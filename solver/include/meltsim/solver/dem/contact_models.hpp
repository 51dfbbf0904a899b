#pragma once
// Contact sub-models, composed at compile time into one interaction (as MercuryDPM's
// Interaction<Normal, Friction, ...> and LIGGGHTS' granular sub-models): a normal, a tangential and a
// rolling part. Coefficients follow LIGGGHTS so results are comparable (shared/DESIGN.md):
//   Y* = 1/((1-v1^2)/Y1 + (1-v2^2)/Y2),  G* = 1/(2(2-v1)(1+v1)/Y1 + 2(2-v2)(1+v2)/Y2),
//   beta = ln e / sqrt(ln^2 e + pi^2),
//   Hertz: Sn = 2 Y* sqrt(R* d), St = 8 G* sqrt(R* d), kn = 4/3 Y* sqrt(R* d), kt = St,
//          gn = -2 sqrt(5/6) beta sqrt(Sn m*), gt = -2 sqrt(5/6) beta sqrt(St m*)
//   Hooke: kn = 16/15 sqrt(R*) Y* (15 m* V^2 / (16 sqrt(R*) Y*))^(1/5), kt = kn,
//          gn = gt = sqrt(4 m* kn / (1 + (pi / ln e)^2))     (V: the characteristic velocity)
#include <cmath>
#include <numbers>

namespace meltsim::solver::dem {

// The effective properties of one kind of interaction (particle-particle, or particle-wall).
struct MaterialPair {
  double youngs = 0;         // Y*
  double shear = 0;          // G*
  double beta = 0;           // from the restitution coefficient, < 0
  double friction = 0;       // Coulomb coefficient
  double rolling = 0;        // rolling friction coefficient
  double char_velocity = 1;  // m/s, Hooke only
  bool limit_force = false;  // clamp the normal force at zero (no attraction near separation)
  // Hertz damping per sqrt(sqrt(R* d) m*): gn = damp_n sqrt(a m*), gt = damp_t sqrt(a m*), a = sqrt(R* d)
  double damp_n = 0, damp_t = 0;

  static MaterialPair between(double E1, double nu1, double E2, double nu2, double restitution, double friction,
                              double rolling, double char_velocity, bool limit_force) {
    MaterialPair m;
    m.youngs = 1.0 / ((1 - nu1 * nu1) / E1 + (1 - nu2 * nu2) / E2);
    m.shear = 1.0 / (2 * (2 - nu1) * (1 + nu1) / E1 + 2 * (2 - nu2) * (1 + nu2) / E2);
    const double le = std::log(restitution);
    m.beta = restitution >= 1 ? 0.0 : le / std::sqrt(le * le + std::numbers::pi * std::numbers::pi);
    m.friction = friction;
    m.rolling = rolling;
    m.char_velocity = char_velocity;
    m.limit_force = limit_force;
    constexpr double k = 1.8257418583505538;  // 2 sqrt(5/6)
    m.damp_n = -k * m.beta * std::sqrt(2 * m.youngs);
    m.damp_t = -k * m.beta * std::sqrt(8 * m.shear);
    return m;
  }
};

// What a sub-model sees of one contact. Vectors are components, so the loop stays plain.
struct ContactInput {
  double overlap;           // > 0
  double nx, ny, nz;        // unit normal, pointing at body i
  double r_eff, m_eff;      // R*, m*
  double vn;                // (v_i - v_j) . n at the contact point; < 0 approaching
  double vtx, vty, vtz;     // tangential relative velocity at the contact point
  double wrx, wry, wrz;     // w_i - w_j (rolling)
  double dt;
};

struct ContactOutput {
  double fn = 0;                   // normal force on i along n (N); on j it is -fn n
  double ftx = 0, fty = 0, ftz = 0;  // tangential force on i
  double trx = 0, try_ = 0, trz = 0; // rolling resistance torque on i (on j: minus this)
  double dissipation = 0;          // mechanical power lost in the contact (W), for frictional heating
};

// Normal part: the force and the stiffness/damping the tangential part needs.
struct NormalResult {
  double fn, kt, gt;
};

struct HertzNormal {
  static constexpr const char* name = "hertz";
  static NormalResult force(const MaterialPair& m, const ContactInput& c, ContactOutput& out) {
    const double a = std::sqrt(c.r_eff * c.overlap);
    const double st = 8 * m.shear * a;
    const double am = std::sqrt(a * c.m_eff);  // one root for both dampings
    const double gn = m.damp_n * am, gt = m.damp_t * am;
    double fn = 4.0 / 3.0 * m.youngs * a * c.overlap - gn * c.vn;
    if (m.limit_force && fn < 0) fn = 0;
    out.fn = fn;
    out.dissipation += gn * c.vn * c.vn;
    return {fn, st, gt};
  }
  // the work to press the contact in to `overlap`: the integral of 4/3 Y* sqrt(R*) d^(3/2)
  static double elastic_energy(const MaterialPair& m, double r_eff, double, double overlap) {
    return 8.0 / 15.0 * m.youngs * std::sqrt(r_eff) * overlap * overlap * std::sqrt(overlap);
  }
};

struct HookeNormal {
  static constexpr const char* name = "hooke";
  static double stiffness(const MaterialPair& m, double r_eff, double m_eff) {
    const double sr = std::sqrt(r_eff);
    return 16.0 / 15.0 * sr * m.youngs * std::pow(15.0 * m_eff * m.char_velocity * m.char_velocity / (16.0 * sr * m.youngs), 0.2);
  }
  static double elastic_energy(const MaterialPair& m, double r_eff, double m_eff, double overlap) {
    return 0.5 * stiffness(m, r_eff, m_eff) * overlap * overlap;
  }
  static NormalResult force(const MaterialPair& m, const ContactInput& c, ContactOutput& out) {
    const double kn = stiffness(m, c.r_eff, c.m_eff);
    // beta = ln e / sqrt(ln^2 e + pi^2)  =>  1 / (1 + (pi / ln e)^2) = beta^2
    const double gn = std::sqrt(4 * c.m_eff * kn) * std::abs(m.beta);
    double fn = kn * c.overlap - gn * c.vn;
    if (m.limit_force && fn < 0) fn = 0;
    out.fn = fn;
    out.dissipation += gn * c.vn * c.vn;
    return {fn, kn, gn};
  }
};

// Tangential spring with history (the shear displacement since first contact), Coulomb-capped.
struct HistoryTangential {
  static constexpr const char* name = "history";
  static constexpr int history = 3;
  static void force(const MaterialPair& m, const ContactInput& c, const NormalResult& nr, double* shear,
                    ContactOutput& out) {
    double s0 = shear[0] + c.vtx * c.dt, s1 = shear[1] + c.vty * c.dt, s2 = shear[2] + c.vtz * c.dt;
    // Keep the history in the current tangent plane (the contact rotates), with its length.
    const double before = std::sqrt(s0 * s0 + s1 * s1 + s2 * s2);
    const double sn = s0 * c.nx + s1 * c.ny + s2 * c.nz;
    s0 -= sn * c.nx, s1 -= sn * c.ny, s2 -= sn * c.nz;
    const double after = std::sqrt(s0 * s0 + s1 * s1 + s2 * s2);
    if (after > 0) {
      const double scale = before / after;
      s0 *= scale, s1 *= scale, s2 *= scale;
    }
    const double spring = after > 0 ? nr.kt * before : 0.0;  // |s| after the rescale
    const double limit = m.friction * std::abs(nr.fn);
    if (spring > limit) {  // sliding: the spring is cut back to the Coulomb force, no damping
      const double r = spring > 0 ? limit / spring : 0.0;
      s0 *= r, s1 *= r, s2 *= r;
      out.ftx = -nr.kt * s0, out.fty = -nr.kt * s1, out.ftz = -nr.kt * s2;
      out.dissipation += limit * std::sqrt(c.vtx * c.vtx + c.vty * c.vty + c.vtz * c.vtz);
    } else {
      out.ftx = -nr.kt * s0 - nr.gt * c.vtx;
      out.fty = -nr.kt * s1 - nr.gt * c.vty;
      out.ftz = -nr.kt * s2 - nr.gt * c.vtz;
      out.dissipation += nr.gt * (c.vtx * c.vtx + c.vty * c.vty + c.vtz * c.vtz);
    }
    shear[0] = s0, shear[1] = s1, shear[2] = s2;
  }
};

struct NoTangential {
  static constexpr const char* name = "none";
  static constexpr int history = 0;
  static void force(const MaterialPair&, const ContactInput&, const NormalResult&, double*, ContactOutput&) {}
};

// Elastic-plastic spring-dashpot rolling resistance (EPSD type 2: spring k_r = k_t R*^2 on the
// relative rotation, torque capped at mu_r R* |Fn|, no rolling damping).
struct EpsdRolling {
  static constexpr const char* name = "epsd";
  static constexpr int history = 3;
  static void torque(const MaterialPair& m, const ContactInput& c, const NormalResult& nr, double* h,
                     ContactOutput& out) {
    // Only the rotation about axes in the contact plane rolls.
    const double wn = c.wrx * c.nx + c.wry * c.ny + c.wrz * c.nz;
    const double rx = c.wrx - wn * c.nx, ry = c.wry - wn * c.ny, rz = c.wrz - wn * c.nz;
    const double kr = nr.kt * c.r_eff * c.r_eff;
    double t0 = h[0] - kr * rx * c.dt, t1 = h[1] - kr * ry * c.dt, t2 = h[2] - kr * rz * c.dt;
    const double tn = t0 * c.nx + t1 * c.ny + t2 * c.nz;
    t0 -= tn * c.nx, t1 -= tn * c.ny, t2 -= tn * c.nz;
    const double mag = std::sqrt(t0 * t0 + t1 * t1 + t2 * t2);
    const double limit = m.rolling * c.r_eff * std::abs(nr.fn);
    if (mag > limit && mag > 0) {
      const double r = limit / mag;
      t0 *= r, t1 *= r, t2 *= r;
      out.dissipation += limit * std::sqrt(rx * rx + ry * ry + rz * rz);
    }
    h[0] = t0, h[1] = t1, h[2] = t2;
    out.trx = t0, out.try_ = t1, out.trz = t2;
  }
};

struct NoRolling {
  static constexpr const char* name = "none";
  static constexpr int history = 0;
  static void torque(const MaterialPair&, const ContactInput&, const NormalResult&, double*, ContactOutput&) {}
};

// One interaction = normal + tangential + rolling; history laid out [tangential..., rolling...].
template <class Normal, class Tangential, class Rolling>
struct Interaction {
  static constexpr int history = Tangential::history + Rolling::history;
  static void compute(const MaterialPair& m, const ContactInput& c, double* h, ContactOutput& out) {
    const NormalResult nr = Normal::force(m, c, out);
    Tangential::force(m, c, nr, h, out);
    Rolling::torque(m, c, nr, h + Tangential::history, out);
  }
};

}  // namespace meltsim::solver::dem
