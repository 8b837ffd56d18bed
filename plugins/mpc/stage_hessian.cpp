#include "plugins/mpc/stage_hessian.hpp"

namespace kestrel::mpc {
namespace {

// Axis a's row of blocks (b = 0..a) in one pass over i, sharing the loads of axis a's
// sensitivity rows. Each entry gets one product pair added, as a loop over b per entry
// would: the order of additions into an entry is the caller's order of stages.
template <int A>
[[gnu::always_inline]] inline void add_row_of_blocks(double* hs, int n, int k, const double* h,
                                                     double obj_factor,
                                                     const StageSensitivities& s) {
  const long ld = 3L * n;
  double hpp[A + 1], hpv[A + 1], hvp[A + 1], hvv[A + 1];
  for (int b = 0; b <= A; ++b) {
    hpp[b] = h[A + 6 * b];
    hpv[b] = h[A + 6 * (3 + b)];
    hvp[b] = h[(3 + A) + 6 * b];
    hvv[b] = h[(3 + A) + 6 * (3 + b)];
  }
  const double* __restrict sp_row = s.p_reversed[A];
  const double* __restrict sv_row = s.v_reversed[A];
  for (int j = 0; j < k; ++j) {
    double c0[A + 1], c1[A + 1];
    double* __restrict col[A + 1];
    for (int b = 0; b <= A; ++b) {
      const double tp = s.p_lag[b][k - 1 - j], tv = s.v_lag[b][k - 1 - j];
      c0[b] = obj_factor * (hpp[b] * tp + hpv[b] * tv);
      c1[b] = obj_factor * (hvp[b] * tp + hvv[b] * tv);
      col[b] = hs + A * n + (b * n + j) * ld;
    }
    // Rows above the diagonal block's diagonal: the blocks left of it only.
    for (int i = 0; i < j; ++i)
      for (int b = 0; b < A; ++b) col[b][i] += sp_row[i] * c0[b] + sv_row[i] * c1[b];
    for (int i = j; i < k; ++i)
      for (int b = 0; b <= A; ++b) col[b][i] += sp_row[i] * c0[b] + sv_row[i] * c1[b];
  }
}

[[gnu::always_inline]] inline void add_all_blocks(double* hs, int n, int k, const double* h,
                                                  double obj_factor, const StageSensitivities& s) {
  add_row_of_blocks<0>(hs, n, k, h, obj_factor, s);
  add_row_of_blocks<1>(hs, n, k, h, obj_factor, s);
  add_row_of_blocks<2>(hs, n, k, h, obj_factor, s);
}

void add_baseline(double* hs, int n, int k, const double* h, double obj_factor,
                  const StageSensitivities& s) {
  add_all_blocks(hs, n, k, h, obj_factor, s);
}

#if defined(__x86_64__) && defined(__GNUC__)
// (Not target_clones: its IFUNC resolver runs during relocation, before a sanitizer runtime
// is up; as the depth processor's band loop.)
[[gnu::target("avx2")]] void add_avx2(double* hs, int n, int k, const double* h, double obj_factor,
                                      const StageSensitivities& s) {
  add_all_blocks(hs, n, k, h, obj_factor, s);
}
#endif

}  // namespace

bool cpu_supports(StageHessianLoop loop) {
  if (loop == StageHessianLoop::kBaseline) return true;
#if defined(__x86_64__) && defined(__GNUC__)
  return __builtin_cpu_supports("avx2");
#else
  return false;
#endif
}

StageHessianLoop widest_stage_hessian_loop() {
  static const StageHessianLoop widest =
      cpu_supports(StageHessianLoop::kAvx2) ? StageHessianLoop::kAvx2 : StageHessianLoop::kBaseline;
  return widest;
}

void add_stage_hessian(StageHessianLoop loop, double* hs, int n, int k, const double* h,
                       double obj_factor, const StageSensitivities& s) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (loop == StageHessianLoop::kAvx2) return add_avx2(hs, n, k, h, obj_factor, s);
#endif
  (void)loop;
  add_baseline(hs, n, k, h, obj_factor, s);
}

}  // namespace kestrel::mpc
