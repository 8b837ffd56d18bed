#pragma once
// A dense linear solver for Ipopt's KKT systems, behind HSL MA27's calling sequence.
//
// Why: the condensed NLP's KKT matrix is small and dense (90 x 90 for N = 30). MUMPS, a
// sparse multifrontal solver, spends ~85 % of a planning step on it, most of it in its own
// bookkeeping (memory estimates, string options, arrowhead distribution; perf, docs/mpc.md),
// not in the arithmetic. One dense factorization does the same job: Eigen's Cholesky when
// the matrix is positive definite, else Bunch-Kaufman L D L^T (LAPACK dsytrf) with the
// exact inertia (or, asked for definiteness only, no count at all). Debian's Ipopt 3.11 accepts no
// solver object from outside (its AlgorithmBuilder header is not installed) but loads the HSL
// routines at run time by dlopen("libhsl.so"): this library implements MA27ID/AD/BD/CD (the
// documented HSL interface Ipopt's Ma27TSolverInterface calls) and is built as libhsl.so, linked
// into every program that plans, so Ipopt's dlopen finds it already loaded (by its SONAME).
// `linear_solver: ma27` in mpc.yaml selects it; `mumps` is still there.
//
// Semantics kept from MA27 (what Ipopt reads):
//   MA27AD: INFO(1) 0, or -1 (N < 1), -2 (NZ < 0), 1 (an index out of range: Ipopt
//           treats any nonzero IFLAG as fatal); INFO(5) / INFO(6) the real / integer
//           workspace the factorization needs (Ipopt allocates a multiple of them).
//   MA27BD: duplicate entries are summed (Ipopt adds its diagonal terms as separate
//           entries); INFO(1) -3 / -4 with INFO(2) the LIW / LA needed; 3 when a pivot is
//           zero (|d| <= CNTL(3)) with INFO(2) the rank; -6 (fatal) on a non-finite entry;
//           INFO(15) the number of negative eigenvalues (exact: Sylvester's law on the
//           block-diagonal D, a 2x2 block counted by its determinant and trace; 1 for
//           any matrix that is not positive definite under definiteness only, below).
//   MA27CD: solves in place with the factor MA27BD left in A and IW.
// CNTL(1) (MA27's pivot tolerance) is ignored: Bunch-Kaufman's pivoting is fixed.
// The factor lives in the caller's A (after the NZ input values) and IW; no allocation.
// The only state is one thread-local flag (below): reentrant, so two planners on two
// workers may factor at once.

// A reference from every program that links the solver, so the linker keeps the library
// (with --as-needed an unreferenced one would be dropped and Ipopt's dlopen would fail).
// Returns the number of real workspace entries MA27BD needs for an n x n system with nz
// entries (what MA27AD reports as INFO(5)).
extern "C" int kestrel_dense_ma27_workspace(int n, int nz);

// Definiteness only, for this thread's following MA27BD calls (on != 0) or exact inertia
// again (0, the default). Returns the previous setting.
// Why: Ipopt on a problem with bounds only (no constraint rows) expects 0 negative
// eigenvalues and, when INFO(15) is anything else, shifts the matrix and factors again;
// it never solves with that factor. In front of obstacles the Hessian is indefinite at
// the first try of most iterations, and counting its negative eigenvalues (Bunch-Kaufman
// after the failed Cholesky) was ~15 % of a planning step's instructions, for a count
// Ipopt only compares with 0. With the flag on, a matrix whose Cholesky fails returns
// INFO(15) = 1 ("not positive definite": at least one eigenvalue <= 0) and no factor;
// MA27CD without a factor leaves NaN. A positive definite matrix is factored as before.
// Only for callers whose expected count is 0: with constraint rows the count matters.
extern "C" int kestrel_dense_ma27_definiteness_only(int on);

// Sets kestrel_dense_ma27_definiteness_only(on) for a scope and restores the previous
// setting after it (an Ipopt call: the flag must not outlive the solve it was set for).
class DenseMa27DefinitenessOnly {
 public:
  explicit DenseMa27DefinitenessOnly(bool on)
      : previous_(kestrel_dense_ma27_definiteness_only(on)) {}
  ~DenseMa27DefinitenessOnly() { kestrel_dense_ma27_definiteness_only(previous_); }
  DenseMa27DefinitenessOnly(const DenseMa27DefinitenessOnly&) = delete;
  DenseMa27DefinitenessOnly& operator=(const DenseMa27DefinitenessOnly&) = delete;

 private:
  int previous_;
};

extern "C" {
void ma27id_(int* icntl, double* cntl);
void ma27ad_(int* n, int* nz, const int* irn, const int* icn, int* iw, int* liw, int* ikeep,
             int* iw1, int* nsteps, int* iflag, int* icntl, double* cntl, int* info, double* ops);
void ma27bd_(int* n, int* nz, const int* irn, const int* icn, double* a, int* la, int* iw, int* liw,
             int* ikeep, int* nsteps, int* maxfrt, int* iw1, int* icntl, double* cntl, int* info);
void ma27cd_(int* n, double* a, int* la, int* iw, int* liw, double* w, int* maxfrt, double* rhs,
             int* iw1, int* nsteps, int* icntl, int* info);
}
