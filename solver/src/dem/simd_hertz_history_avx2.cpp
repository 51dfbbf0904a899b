// The AVX2 form of simd_hertz_history.cpp (4 contacts a vector, masks as vectors, the compaction by
// a shuffle table): for x86 CPUs without AVX-512, such as Zen 3. The same three stages.
#include "simd_hertz_history.hpp"

#ifdef MELTSIM_SIMD_HERTZ_HISTORY_AVX2

#include <immintrin.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <vector>

namespace meltsim::solver::dem {

namespace {

using V = __m256d;  // 4 doubles; a mask is a V with all bits of a lane set or clear

// The contacts in this thread's range are collected (i, j, pair index) and computed kChunk at a
// time, in buffers on the stack: memory that does not grow with the pair list (it was 80 B a
// granule at the list's capacity). Only whole vectors of 4 are computed before the last chunk, so
// the contacts meet the same lanes and sums as in one pass over all of them.
constexpr std::size_t kChunk = 1024;

// 4 doubles a[ix[0..3]] (scalar loads: as fast as vgatherdpd on Zen 3, and no mask register).
inline V gather(const double* a, const std::uint32_t* ix) {
  const __m128d lo = _mm_loadh_pd(_mm_load_sd(a + ix[0]), a + ix[1]);
  const __m128d hi = _mm_loadh_pd(_mm_load_sd(a + ix[2]), a + ix[3]);
  return _mm256_insertf128_pd(_mm256_castpd128_pd256(lo), hi, 1);
}
inline V gather_history(const double* h, const std::uint32_t* ix, int s) {
  const __m128d lo = _mm_loadh_pd(_mm_load_sd(h + 3 * std::size_t(ix[0]) + s), h + 3 * std::size_t(ix[1]) + s);
  const __m128d hi = _mm_loadh_pd(_mm_load_sd(h + 3 * std::size_t(ix[2]) + s), h + 3 * std::size_t(ix[3]) + s);
  return _mm256_insertf128_pd(_mm256_castpd128_pd256(lo), hi, 1);
}

inline V set1(double v) { return _mm256_set1_pd(v); }
inline V add(V a, V b) { return _mm256_add_pd(a, b); }
inline V sub(V a, V b) { return _mm256_sub_pd(a, b); }
inline V mul(V a, V b) { return _mm256_mul_pd(a, b); }
inline V dot(V ax, V ay, V az, V bx, V by, V bz) { return add(add(mul(ax, bx), mul(ay, by)), mul(az, bz)); }
inline V select(V mask, V when_clear, V when_set) { return _mm256_blendv_pd(when_clear, when_set, mask); }
inline unsigned bits(V mask) { return unsigned(_mm256_movemask_pd(mask)); }

// For each 4-bit mask, the byte shuffle that moves the marked 32-bit lanes to the front.
constexpr std::array<std::array<std::uint8_t, 16>, 16> kCompress = [] {
  std::array<std::array<std::uint8_t, 16>, 16> t{};
  for (unsigned m = 0; m < 16; ++m) {
    unsigned out = 0;
    for (unsigned lane = 0; lane < 4; ++lane)
      if (m >> lane & 1) {
        for (unsigned b = 0; b < 4; ++b) t[m][4 * out + b] = std::uint8_t(4 * lane + b);
        ++out;
      }
    for (unsigned b = 4 * out; b < 16; ++b) t[m][b] = 0x80;  // zero the rest
  }
  return t;
}();
inline __m128i compress(unsigned mask, __m128i v) {
  return _mm_shuffle_epi8(v, _mm_loadu_si128(reinterpret_cast<const __m128i*>(kCompress[mask].data())));
}

enum Out { Fx, Fy, Fz, Txi, Tyi, Tzi, Txj, Tyj, Tzj, H0, H1, H2, Qi, Qj, Outs };

}  // namespace

template <bool Heat>
ContactPower simd_hertz_history_pairs(Particles& p, NeighborList& list, const MaterialPair& m, const ContactHeat& heat,
                                      double dt, std::size_t lo, std::size_t hi, double* ghost) {
  const auto [fx, fy, fz, tx, ty, tz, q, gfx, gfy, gfz, gtx, gty, gtz, gq] = pair_targets(p, ghost);
  const double* temp = p.temperature.data();
  const double *x = p.x.data(), *y = p.y.data(), *z = p.z.data(), *r = p.radius.data(), *ms = p.mass.data();
  const double *pvx = p.pvx.data(), *pvy = p.pvy.data(), *pvz = p.pvz.data();
  const double *pwx = p.pwx.data(), *pwy = p.pwy.data(), *pwz = p.pwz.data();
  const std::uint32_t* start = list.start.data();
  const std::uint32_t* js = list.j.data();
  double* hist = list.history.data();
  std::uint8_t* live = list.live.data();

  alignas(64) std::uint32_t ci[kChunk + 2 * 4], cj[kChunk + 2 * 4], ck[kChunk + 2 * 4];
  std::size_t count = 0;
  const V zero = _mm256_setzero_pd();
  // 2. The contacts of a chunk 4 at a time; 3. their forces added one by one (two contacts can
  // share a body).
  const V shear8 = set1(8 * m.shear), kn43 = set1(4.0 / 3.0 * m.youngs), damp_n = set1(m.damp_n),
          damp_t = set1(m.damp_t), mu = set1(m.friction), vdt = set1(dt), one = set1(1.0);
  const V sign_bit = set1(-0.0);
  const bool limit_force = m.limit_force;
  const bool conduction = heat.conduction, friction = heat.friction;
  const V kpp = set1(heat.pp_conductivity), scale_pp = set1(heat.pp_overlap_scale);
  V dissipated = zero;
  alignas(32) double out[Outs][4];
  const auto forces = [&](const std::size_t total) __attribute__((always_inline)) {
    for (std::size_t c = 0; c < total; c += 4) {
      const std::uint32_t *I = ci + c, *J = cj + c, *K = ck + c;
      const int lanes = total - c >= 4 ? 4 : int(total - c);
      const V valid = _mm256_castsi256_pd(
          _mm256_cmpgt_epi64(_mm256_set1_epi64x(lanes), _mm256_setr_epi64x(0, 1, 2, 3)));
      const V ri = gather(r, I), rj = gather(r, J), rs = add(ri, rj);
      const V dx = sub(gather(x, I), gather(x, J)), dy = sub(gather(y, I), gather(y, J)),
              dz = sub(gather(z, I), gather(z, J));
      const V d = _mm256_sqrt_pd(dot(dx, dy, dz, dx, dy, dz)), inv = _mm256_div_pd(one, d);
      const V nx = mul(dx, inv), ny = mul(dy, inv), nz = mul(dz, inv);
      const V overlap = sub(rs, d), r_eff = _mm256_div_pd(mul(ri, rj), rs);
      const V mi = gather(ms, I), mj = gather(ms, J), m_eff = _mm256_div_pd(mul(mi, mj), add(mi, mj));
      // v_rel at the contact point = (v_i - v_j) - (r_i w_i + r_j w_j) x n
      const V wix = gather(pwx, I), wiy = gather(pwy, I), wiz = gather(pwz, I);
      const V wjx = gather(pwx, J), wjy = gather(pwy, J), wjz = gather(pwz, J);
      const V sx = add(mul(ri, wix), mul(rj, wjx)), sy = add(mul(ri, wiy), mul(rj, wjy)),
              sz = add(mul(ri, wiz), mul(rj, wjz));
      const V vrx = sub(sub(gather(pvx, I), gather(pvx, J)), sub(mul(sy, nz), mul(sz, ny)));
      const V vry = sub(sub(gather(pvy, I), gather(pvy, J)), sub(mul(sz, nx), mul(sx, nz)));
      const V vrz = sub(sub(gather(pvz, I), gather(pvz, J)), sub(mul(sx, ny), mul(sy, nx)));
      const V vn = dot(vrx, vry, vrz, nx, ny, nz);
      const V vtx = sub(vrx, mul(vn, nx)), vty = sub(vry, mul(vn, ny)), vtz = sub(vrz, mul(vn, nz));

      // HertzNormal
      const V a = _mm256_sqrt_pd(mul(r_eff, overlap));
      const V kt = mul(shear8, a);
      const V am = _mm256_sqrt_pd(mul(a, m_eff));
      const V gn = mul(damp_n, am), gt = mul(damp_t, am);
      V fn = sub(mul(mul(kn43, a), overlap), mul(gn, vn));
      if (limit_force) fn = select(_mm256_cmp_pd(fn, zero, _CMP_LT_OQ), fn, zero);
      V diss = mul(mul(gn, vn), vn);

      // HistoryTangential: the spring turned into the tangent plane with its length, Coulomb-capped.
      V s0 = add(gather_history(hist, K, 0), mul(vtx, vdt));
      V s1 = add(gather_history(hist, K, 1), mul(vty, vdt));
      V s2 = add(gather_history(hist, K, 2), mul(vtz, vdt));
      const V before = _mm256_sqrt_pd(dot(s0, s1, s2, s0, s1, s2));
      const V sn = dot(s0, s1, s2, nx, ny, nz);
      s0 = sub(s0, mul(sn, nx)), s1 = sub(s1, mul(sn, ny)), s2 = sub(s2, mul(sn, nz));
      const V after = _mm256_sqrt_pd(dot(s0, s1, s2, s0, s1, s2));
      const V turned = _mm256_cmp_pd(after, zero, _CMP_GT_OQ);
      const V scale = _mm256_div_pd(before, after);
      s0 = select(turned, s0, mul(s0, scale)), s1 = select(turned, s1, mul(s1, scale));
      s2 = select(turned, s2, mul(s2, scale));
      const V spring = _mm256_and_pd(turned, mul(kt, before));
      const V limit = mul(mu, _mm256_andnot_pd(sign_bit, fn));
      const V sliding = _mm256_cmp_pd(spring, limit, _CMP_GT_OQ);
      const V vt2 = dot(vtx, vty, vtz, vtx, vty, vtz);
      const V nkt = sub(zero, kt);
      V ftx, fty, ftz;
      if (bits(sliding)) {  // sliding: the spring cut back to the Coulomb force, no damping
        const V cut = _mm256_div_pd(limit, spring);
        s0 = select(sliding, s0, mul(s0, cut)), s1 = select(sliding, s1, mul(s1, cut));
        s2 = select(sliding, s2, mul(s2, cut));
        const V dmp = select(sliding, gt, zero);
        ftx = sub(mul(nkt, s0), mul(dmp, vtx));
        fty = sub(mul(nkt, s1), mul(dmp, vty));
        ftz = sub(mul(nkt, s2), mul(dmp, vtz));
        diss = add(diss, select(sliding, mul(gt, vt2), mul(limit, _mm256_sqrt_pd(vt2))));
      } else {
        ftx = sub(mul(nkt, s0), mul(gt, vtx));
        fty = sub(mul(nkt, s1), mul(gt, vty));
        ftz = sub(mul(nkt, s2), mul(gt, vtz));
        diss = add(diss, mul(gt, vt2));
      }
      dissipated = add(dissipated, _mm256_and_pd(valid, diss));

      // torque = lever x F_t, the lever -r_i n on i and +r_j n on j (F_t reversed): both -r (n x F_t)
      const V cx = sub(mul(ny, ftz), mul(nz, fty)), cy = sub(mul(nz, ftx), mul(nx, ftz)),
              cz = sub(mul(nx, fty), mul(ny, ftx));
      const V nri = sub(zero, ri), nrj = sub(zero, rj);
      _mm256_store_pd(out[Fx], add(mul(fn, nx), ftx));
      _mm256_store_pd(out[Fy], add(mul(fn, ny), fty));
      _mm256_store_pd(out[Fz], add(mul(fn, nz), ftz));
      _mm256_store_pd(out[Txi], mul(nri, cx)), _mm256_store_pd(out[Tyi], mul(nri, cy));
      _mm256_store_pd(out[Tzi], mul(nri, cz));
      _mm256_store_pd(out[Txj], mul(nrj, cx)), _mm256_store_pd(out[Tyj], mul(nrj, cy));
      _mm256_store_pd(out[Tzj], mul(nrj, cz));
      _mm256_store_pd(out[H0], s0), _mm256_store_pd(out[H1], s1), _mm256_store_pd(out[H2], s2);
      if constexpr (Heat) {
        // J this step: conduction from j to i (sqrt_lens_area), and half the dissipated power each
        V cond = zero, fric = zero;
        if (conduction) {
          const V dd = mul(scale_pp, overlap), two = set1(2.0);
          const V area = mul(mul(mul(mul(set1(0.7853981633974483), dd), sub(mul(two, ri), dd)), sub(mul(two, rj), dd)),
                             sub(mul(two, rs), dd));
          const V root = _mm256_div_pd(_mm256_sqrt_pd(area), sub(rs, dd));
          cond = mul(mul(mul(kpp, root), sub(gather(temp, J), gather(temp, I))), vdt);
        }
        if (friction) fric = mul(mul(set1(0.5), diss), vdt);
        _mm256_store_pd(out[Qi], add(cond, fric)), _mm256_store_pd(out[Qj], sub(fric, cond));
      }
      for (int l = 0; l < lanes; ++l) {
        const std::size_t i = I[l], jj = J[l];
        fx[i] += out[Fx][l], fy[i] += out[Fy][l], fz[i] += out[Fz][l];
        tx[i] += out[Txi][l], ty[i] += out[Tyi][l], tz[i] += out[Tzi][l];
        const bool mine = jj < hi;
        (mine ? fx : gfx)[jj] -= out[Fx][l], (mine ? fy : gfy)[jj] -= out[Fy][l], (mine ? fz : gfz)[jj] -= out[Fz][l];
        (mine ? tx : gtx)[jj] += out[Txj][l], (mine ? ty : gty)[jj] += out[Tyj][l], (mine ? tz : gtz)[jj] += out[Tzj][l];
        double* h = hist + 3 * std::size_t(K[l]);
        h[0] = out[H0][l], h[1] = out[H1][l], h[2] = out[H2][l];
        if constexpr (Heat) q[i] += out[Qi][l], (mine ? q : gq)[jj] += out[Qj][l];
      }
    }
  };

  // 1. The pairs in contact, 4 at a time over the flat list; NaN distances count as touching.
  const std::uint32_t *is = list.first.data(), k_end = start[hi];
  const __m128i lane = _mm_setr_epi32(0, 1, 2, 3);
  for (std::uint32_t k = start[lo]; k < k_end; k += 4) {
    alignas(16) std::uint32_t tail_i[4] = {}, tail_j[4] = {};  // past the end: particle 0, never used
    const std::uint32_t *I = is + k, *J = js + k;
    const unsigned n = k_end - k >= 4 ? 4u : unsigned(k_end - k), valid = (1u << n) - 1;
    if (n < 4) {
      for (unsigned t = 0; t < n; ++t) tail_i[t] = I[t], tail_j[t] = J[t];
      I = tail_i, J = tail_j;
    }
    const V dx = sub(gather(x, I), gather(x, J)), dy = sub(gather(y, I), gather(y, J)),
            dz = sub(gather(z, I), gather(z, J)), rs = add(gather(r, I), gather(r, J));
    const unsigned apart = bits(_mm256_cmp_pd(dot(dx, dy, dz, dx, dy, dz), mul(rs, rs), _CMP_GE_OQ)) & valid;
    const unsigned touching = valid & ~apart;
    // live holds 0 or 1 per pair: its 4 bytes as 4 bits (a constant-size copy is one load; a
    // byte-wise one, stored and reloaded as a word, stalls the store forwarding).
    std::uint32_t was_bytes = 0;
    if (n == 4)
      std::memcpy(&was_bytes, live + k, 4);
    else
      for (unsigned t = 0; t < n; ++t) was_bytes |= std::uint32_t(live[k + t]) << 8 * t;
    const unsigned was = (was_bytes & 1) | (was_bytes >> 7 & 2) | (was_bytes >> 14 & 4) | (was_bytes >> 21 & 8);
    // A contact ended: forget its history. Rare, so the branch predicts well.
    if (const unsigned ended = apart & was) [[unlikely]] {
      for (unsigned t = 0; t < n; ++t)
        if (ended >> t & 1) std::fill_n(hist + 3 * std::size_t(k + t), 3, 0.0);
    }
    const std::uint32_t now_bytes = (touching & 1) | (touching & 2) << 7 | (touching & 4) << 14 | (touching & 8) << 21;
    if (n == 4)
      std::memcpy(live + k, &now_bytes, 4);
    else
      for (unsigned t = 0; t < n; ++t) live[k + t] = std::uint8_t(now_bytes >> 8 * t);
    const __m128i vi = _mm_loadu_si128(reinterpret_cast<const __m128i*>(I)),
                  vj = _mm_loadu_si128(reinterpret_cast<const __m128i*>(J));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(ci + count), compress(touching, vi));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(cj + count), compress(touching, vj));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(ck + count),
                     compress(touching, _mm_add_epi32(_mm_set1_epi32(int(k)), lane)));
    count += unsigned(__builtin_popcount(touching));
    if (count >= kChunk) {  // whole vectors now, the rest moved to the front
      const std::size_t whole = count / 4 * 4;
      forces(whole);
      for (std::size_t t = whole; t < count; ++t) ci[t - whole] = ci[t], cj[t - whole] = cj[t], ck[t - whole] = ck[t];
      count -= whole;
    }
  }
  if (count > 0) {
    for (std::size_t t = count; t < count + 4; ++t) ci[t] = ci[count - 1], cj[t] = cj[count - 1], ck[t] = ck[count - 1];
    forces(count);
  }
  ContactPower power;
  const __m128d pair = _mm_add_pd(_mm256_castpd256_pd128(dissipated), _mm256_extractf128_pd(dissipated, 1));
  power.dissipated = _mm_cvtsd_f64(_mm_add_sd(pair, _mm_unpackhi_pd(pair, pair)));
  if (Heat && heat.friction) power.friction_particles = power.dissipated;
  return power;
}

template ContactPower simd_hertz_history_pairs<false>(Particles&, NeighborList&, const MaterialPair&,
                                                      const ContactHeat&, double, std::size_t, std::size_t, double*);
template ContactPower simd_hertz_history_pairs<true>(Particles&, NeighborList&, const MaterialPair&,
                                                     const ContactHeat&, double, std::size_t, std::size_t, double*);

}  // namespace meltsim::solver::dem

#endif
