#pragma once
// One stage's collision Hessian into the condensed NLP's input Hessian: the planning step's
// hottest loop (~18 % of its instructions in front of a wall, bench_mpc HardStep).
//
// Stage k's 6 x 6 Hessian h in (p, v) reaches the inputs through the sensitivities of p and
// v to them: block (a, b) of the 3N x 3N input Hessian gets S_pa^T h S_pb, for b <= a (the
// lower triangle; block (a, a) from its diagonal down). Built twice, for AVX2 and for the
// x86-64 baseline (SSE2): AVX2 without FMA does the same multiplies and adds per entry, in
// the same order, so both give the same bits and a flight does not depend on the CPU it
// ran on (tests/plugins/stage_hessian_test.cpp). No allocation; reentrant.
namespace kestrel::mpc {

// The sensitivity rows one stage needs, per axis.
struct StageSensitivities {
  const double* p_lag[3];       // d p_b / d u_b at lag m = 0..N-1: sens[p_b][m]
  const double* v_lag[3];       // the same for v_b
  const double* p_reversed[3];  // row i = 0..k-1 of stage k's S_pa: sens[p_a][k - 1 - i]
  const double* v_reversed[3];  // the same for v_a
};

enum class StageHessianLoop { kBaseline, kAvx2 };
// kAvx2 when this CPU has it (read once), else kBaseline.
StageHessianLoop widest_stage_hessian_loop();
// True when `loop` runs on this CPU.
bool cpu_supports(StageHessianLoop loop);

// Adds stage k's term (h column-major, 6 x 6; obj_factor multiplies it) into the lower
// triangle of hs (3N x 3N, column-major, 3N rows), with the given build of the loop (one
// the CPU supports).
void add_stage_hessian(StageHessianLoop loop, double* hs, int n, int k, const double* h,
                       double obj_factor, const StageSensitivities& s);

}  // namespace kestrel::mpc
