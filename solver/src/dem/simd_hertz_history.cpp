#include "simd_hertz_history.hpp"

#ifdef MELTSIM_SIMD_HERTZ_HISTORY_AVX512

// GCC 12 warns about the undefined pass-through operands inside its own AVX-512 intrinsics.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#include <immintrin.h>

#include <algorithm>
#include <vector>

namespace meltsim::solver::dem {

namespace {

using V = __m512d;
using M = __mmask8;

// The contacts in this thread's range are collected (i, j, pair index) and computed kChunk at a
// time, in buffers on the stack: memory that does not grow with the pair list (it was 80 B a
// granule at the list's capacity). Only whole vectors of 8 are computed before the last chunk, so
// the contacts meet the same lanes and sums as in one pass over all of them.
constexpr std::size_t kChunk = 1024;

// 8 doubles a[ix[0..7]]. Zen 4's gather instructions are slower than these scalar loads and inserts.
inline V gather(const double* a, const std::uint32_t* ix) {
  const __m128d v0 = _mm_loadh_pd(_mm_load_sd(a + ix[0]), a + ix[1]);
  const __m128d v1 = _mm_loadh_pd(_mm_load_sd(a + ix[2]), a + ix[3]);
  const __m128d v2 = _mm_loadh_pd(_mm_load_sd(a + ix[4]), a + ix[5]);
  const __m128d v3 = _mm_loadh_pd(_mm_load_sd(a + ix[6]), a + ix[7]);
  const __m256d l = _mm256_insertf128_pd(_mm256_castpd128_pd256(v0), v1, 1);
  const __m256d h = _mm256_insertf128_pd(_mm256_castpd128_pd256(v2), v3, 1);
  return _mm512_insertf64x4(_mm512_castpd256_pd512(l), h, 1);
}
// The history value s of pairs ix (3 per pair).
inline V gather_history(const double* h, const std::uint32_t* ix, int s) {
  const __m128d v0 = _mm_loadh_pd(_mm_load_sd(h + 3 * std::size_t(ix[0]) + s), h + 3 * std::size_t(ix[1]) + s);
  const __m128d v1 = _mm_loadh_pd(_mm_load_sd(h + 3 * std::size_t(ix[2]) + s), h + 3 * std::size_t(ix[3]) + s);
  const __m128d v2 = _mm_loadh_pd(_mm_load_sd(h + 3 * std::size_t(ix[4]) + s), h + 3 * std::size_t(ix[5]) + s);
  const __m128d v3 = _mm_loadh_pd(_mm_load_sd(h + 3 * std::size_t(ix[6]) + s), h + 3 * std::size_t(ix[7]) + s);
  const __m256d l = _mm256_insertf128_pd(_mm256_castpd128_pd256(v0), v1, 1);
  const __m256d u = _mm256_insertf128_pd(_mm256_castpd128_pd256(v2), v3, 1);
  return _mm512_insertf64x4(_mm512_castpd256_pd512(l), u, 1);
}

inline V set1(double v) { return _mm512_set1_pd(v); }
inline V add(V a, V b) { return _mm512_add_pd(a, b); }
inline V sub(V a, V b) { return _mm512_sub_pd(a, b); }
inline V mul(V a, V b) { return _mm512_mul_pd(a, b); }
inline V dot(V ax, V ay, V az, V bx, V by, V bz) { return add(add(mul(ax, bx), mul(ay, by)), mul(az, bz)); }

// Per-lane results of 8 contacts, read back by the scalar scatter.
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

  alignas(64) std::uint32_t ci[kChunk + 2 * 8], cj[kChunk + 2 * 8], ck[kChunk + 2 * 8];
  std::size_t count = 0;
  const V zero = _mm512_setzero_pd();
  // 2. The contacts of a chunk 8 at a time; 3. their forces added one by one (two contacts can
  // share a body).
  const V shear8 = set1(8 * m.shear), kn43 = set1(4.0 / 3.0 * m.youngs), damp_n = set1(m.damp_n),
          damp_t = set1(m.damp_t), mu = set1(m.friction), vdt = set1(dt);
  const bool limit_force = m.limit_force;
  const bool conduction = heat.conduction, friction = heat.friction;
  const V kpp = set1(heat.pp_conductivity), scale_pp = set1(heat.pp_overlap_scale);
  V dissipated = zero;
  alignas(64) double out[Outs][8];
  const auto forces = [&](const std::size_t total) __attribute__((always_inline)) {
    for (std::size_t c = 0; c < total; c += 8) {
      const std::uint32_t *I = ci + c, *J = cj + c, *K = ck + c;
      const M valid = total - c >= 8 ? M(0xff) : M((1u << (total - c)) - 1);
      const V ri = gather(r, I), rj = gather(r, J), rs = add(ri, rj);
      const V dx = sub(gather(x, I), gather(x, J)), dy = sub(gather(y, I), gather(y, J)),
              dz = sub(gather(z, I), gather(z, J));
      const V d = _mm512_sqrt_pd(dot(dx, dy, dz, dx, dy, dz)), inv = _mm512_div_pd(set1(1.0), d);
      const V nx = mul(dx, inv), ny = mul(dy, inv), nz = mul(dz, inv);
      const V overlap = sub(rs, d), r_eff = _mm512_div_pd(mul(ri, rj), rs);
      const V mi = gather(ms, I), mj = gather(ms, J), m_eff = _mm512_div_pd(mul(mi, mj), add(mi, mj));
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
      const V a = _mm512_sqrt_pd(mul(r_eff, overlap));
      const V kt = mul(shear8, a);
      const V am = _mm512_sqrt_pd(mul(a, m_eff));
      const V gn = mul(damp_n, am), gt = mul(damp_t, am);
      V fn = sub(mul(mul(kn43, a), overlap), mul(gn, vn));
      if (limit_force) fn = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(fn, zero, _CMP_LT_OQ), fn, zero);
      V diss = mul(mul(gn, vn), vn);

      // HistoryTangential: the spring turned into the tangent plane with its length, Coulomb-capped.
      V s0 = add(gather_history(hist, K, 0), mul(vtx, vdt));
      V s1 = add(gather_history(hist, K, 1), mul(vty, vdt));
      V s2 = add(gather_history(hist, K, 2), mul(vtz, vdt));
      const V before = _mm512_sqrt_pd(dot(s0, s1, s2, s0, s1, s2));
      const V sn = dot(s0, s1, s2, nx, ny, nz);
      s0 = sub(s0, mul(sn, nx)), s1 = sub(s1, mul(sn, ny)), s2 = sub(s2, mul(sn, nz));
      const V after = _mm512_sqrt_pd(dot(s0, s1, s2, s0, s1, s2));
      const M turned = _mm512_cmp_pd_mask(after, zero, _CMP_GT_OQ);
      const V scale = _mm512_div_pd(before, after);
      s0 = _mm512_mask_mul_pd(s0, turned, s0, scale), s1 = _mm512_mask_mul_pd(s1, turned, s1, scale);
      s2 = _mm512_mask_mul_pd(s2, turned, s2, scale);
      const V spring = _mm512_maskz_mul_pd(turned, kt, before);
      const V limit = mul(mu, _mm512_abs_pd(fn));
      const M sliding = _mm512_cmp_pd_mask(spring, limit, _CMP_GT_OQ);
      const V vt2 = dot(vtx, vty, vtz, vtx, vty, vtz);
      const V nkt = sub(zero, kt);
      V ftx, fty, ftz;
      if (sliding) {  // sliding: the spring cut back to the Coulomb force, no damping
        const V cut = _mm512_div_pd(limit, spring);
        s0 = _mm512_mask_mul_pd(s0, sliding, s0, cut), s1 = _mm512_mask_mul_pd(s1, sliding, s1, cut);
        s2 = _mm512_mask_mul_pd(s2, sliding, s2, cut);
        const V dmp = _mm512_mask_blend_pd(sliding, gt, zero);
        ftx = sub(mul(nkt, s0), mul(dmp, vtx));
        fty = sub(mul(nkt, s1), mul(dmp, vty));
        ftz = sub(mul(nkt, s2), mul(dmp, vtz));
        diss = add(diss, _mm512_mask_blend_pd(sliding, mul(gt, vt2), mul(limit, _mm512_sqrt_pd(vt2))));
      } else {
        ftx = sub(mul(nkt, s0), mul(gt, vtx));
        fty = sub(mul(nkt, s1), mul(gt, vty));
        ftz = sub(mul(nkt, s2), mul(gt, vtz));
        diss = add(diss, mul(gt, vt2));
      }
      dissipated = _mm512_mask_add_pd(dissipated, valid, dissipated, diss);

      // torque = lever x F_t, the lever -r_i n on i and +r_j n on j (F_t reversed): both -r (n x F_t)
      const V cx = sub(mul(ny, ftz), mul(nz, fty)), cy = sub(mul(nz, ftx), mul(nx, ftz)),
              cz = sub(mul(nx, fty), mul(ny, ftx));
      const V nri = sub(zero, ri), nrj = sub(zero, rj);
      _mm512_store_pd(out[Fx], add(mul(fn, nx), ftx));
      _mm512_store_pd(out[Fy], add(mul(fn, ny), fty));
      _mm512_store_pd(out[Fz], add(mul(fn, nz), ftz));
      _mm512_store_pd(out[Txi], mul(nri, cx)), _mm512_store_pd(out[Tyi], mul(nri, cy));
      _mm512_store_pd(out[Tzi], mul(nri, cz));
      _mm512_store_pd(out[Txj], mul(nrj, cx)), _mm512_store_pd(out[Tyj], mul(nrj, cy));
      _mm512_store_pd(out[Tzj], mul(nrj, cz));
      _mm512_store_pd(out[H0], s0), _mm512_store_pd(out[H1], s1), _mm512_store_pd(out[H2], s2);
      if constexpr (Heat) {
        // J this step: conduction from j to i (sqrt_lens_area), and half the dissipated power each
        V cond = zero, fric = zero;
        if (conduction) {
          const V dd = mul(scale_pp, overlap), two = set1(2.0);
          const V area = mul(mul(mul(mul(set1(0.7853981633974483), dd), sub(mul(two, ri), dd)), sub(mul(two, rj), dd)),
                             sub(mul(two, rs), dd));
          const V root = _mm512_div_pd(_mm512_sqrt_pd(area), sub(rs, dd));
          cond = mul(mul(mul(kpp, root), sub(gather(temp, J), gather(temp, I))), vdt);
        }
        if (friction) fric = mul(mul(set1(0.5), diss), vdt);
        _mm512_store_pd(out[Qi], add(cond, fric)), _mm512_store_pd(out[Qj], sub(fric, cond));
      }
      const int lanes = total - c >= 8 ? 8 : int(total - c);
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

  // 1. The pairs in contact, without a branch per pair (whether a pair touches is not predictable).
  // NaN distances count as touching, as in the scalar loop.
  // Flat over the pairs, 8 at a time (measured a little faster than a scalar loop per i).
  const std::uint32_t *is = list.first.data(), k_end = start[hi];
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  for (std::uint32_t k = start[lo]; k < k_end; k += 8) {
    alignas(32) std::uint32_t tail_i[8] = {}, tail_j[8] = {};  // past the end: particle 0, never used
    const std::uint32_t *I = is + k, *J = js + k;
    const M valid = k_end - k >= 8 ? M(0xff) : M((1u << (k_end - k)) - 1);
    if (valid != 0xff) {
      for (std::uint32_t t = 0; t < k_end - k; ++t) tail_i[t] = I[t], tail_j[t] = J[t];
      I = tail_i, J = tail_j;
    }
    const V dx = sub(gather(x, I), gather(x, J)), dy = sub(gather(y, I), gather(y, J)),
            dz = sub(gather(z, I), gather(z, J)), rs = add(gather(r, I), gather(r, J));
    const M apart = _mm512_mask_cmp_pd_mask(valid, dot(dx, dy, dz, dx, dy, dz), mul(rs, rs), _CMP_GE_OQ);
    const M touching = valid & ~apart;
    // A contact ended: forget its history (3 values a pair, so each mask bit spreads to 3). Rare, so
    // this branch predicts well, and the history of pairs that stay apart is not touched.
    const __m128i was = _mm_maskz_loadu_epi8(valid, live + k);
    const M ended = apart & M(_mm_test_epi8_mask(was, was));
    if (ended) [[unlikely]] {
      const std::uint32_t spread = _pdep_u32(ended, 0x249249) * 7;
      double* h = hist + 3 * std::size_t(k);
      _mm512_mask_storeu_pd(h, M(spread), zero), _mm512_mask_storeu_pd(h + 8, M(spread >> 8), zero);
      _mm512_mask_storeu_pd(h + 16, M(spread >> 16), zero);
    }
    _mm_mask_storeu_epi8(live + k, valid, _mm_maskz_set1_epi8(touching, 1));
    const __m256i vi = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(I)),
                  vj = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(J));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(ci + count), _mm256_maskz_compress_epi32(touching, vi));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(cj + count), _mm256_maskz_compress_epi32(touching, vj));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(ck + count),
                        _mm256_maskz_compress_epi32(touching, _mm256_add_epi32(_mm256_set1_epi32(int(k)), lane)));
    count += _mm_popcnt_u32(touching);
    if (count >= kChunk) {  // whole vectors now, the rest moved to the front
      const std::size_t whole = count / 8 * 8;
      forces(whole);
      for (std::size_t t = whole; t < count; ++t) ci[t - whole] = ci[t], cj[t - whole] = cj[t], ck[t - whole] = ck[t];
      count -= whole;
    }
  }
  if (count > 0) {
    for (std::size_t t = count; t < count + 8; ++t) ci[t] = ci[count - 1], cj[t] = cj[count - 1], ck[t] = ck[count - 1];
    forces(count);
  }
  ContactPower power;
  power.dissipated = _mm512_reduce_add_pd(dissipated);
  if (Heat && heat.friction) power.friction_particles = power.dissipated;
  return power;
}

template ContactPower simd_hertz_history_pairs<false>(Particles&, NeighborList&, const MaterialPair&,
                                                      const ContactHeat&, double, std::size_t, std::size_t, double*);
template ContactPower simd_hertz_history_pairs<true>(Particles&, NeighborList&, const MaterialPair&,
                                                     const ContactHeat&, double, std::size_t, std::size_t, double*);

}  // namespace meltsim::solver::dem

#endif
