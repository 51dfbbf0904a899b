#pragma once
// The pair loop of Hertz + history tangential (no rolling) in SIMD: the hot case of every bed.
// Same formulas as HertzNormal and HistoryTangential (contact_models.hpp); only the order of the
// force sums differs (round-off). Two forms, chosen by what the compiler targets (-march=native):
// AVX-512 (F, DQ, VL, BW) with BMI2, simd_hertz_history.cpp, 8 contacts a vector; else AVX2,
// simd_hertz_history_avx2.cpp, 4 a vector; elsewhere the scalar Kernel::pairs runs.
#include <meltsim/solver/dem/force_kernel.hpp>

namespace meltsim::solver::dem {

#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__) && defined(__AVX512BW__) && defined(__BMI2__)
#define MELTSIM_SIMD_HERTZ_HISTORY 1
#define MELTSIM_SIMD_HERTZ_HISTORY_AVX512 1
#elif defined(__AVX2__)
#define MELTSIM_SIMD_HERTZ_HISTORY 1
#define MELTSIM_SIMD_HERTZ_HISTORY_AVX2 1
#endif

#ifdef MELTSIM_SIMD_HERTZ_HISTORY
// As ForceKernel::pairs, for Interaction<HertzNormal, HistoryTangential, NoRolling>.
template <bool Heat>
ContactPower simd_hertz_history_pairs(Particles& p, NeighborList& list, const MaterialPair& m, const ContactHeat& heat,
                                      double dt, std::size_t lo, std::size_t hi, double* ghost);
#endif

}  // namespace meltsim::solver::dem
