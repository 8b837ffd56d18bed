#include "plugins/mpc/dense_ma27.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>

// LAPACK (reference or any other): Bunch-Kaufman LDL^T and its solve. The trailing size_t
// is gfortran's hidden length of the CHARACTER argument.
extern "C" {
void dsytrf_(const char* uplo, const int* n, double* a, const int* lda, int* ipiv, double* work,
             const int* lwork, int* info, std::size_t uplo_len);
void dsytrs_(const char* uplo, const int* n, const int* nrhs, const double* a, const int* lda,
             const int* ipiv, double* b, const int* ldb, int* info, std::size_t uplo_len);
}

namespace {

// MA27's INFO and ICNTL / CNTL lengths.
constexpr int kInfoLength = 20;
constexpr int kIcntlLength = 30;
constexpr int kCntlLength = 5;
// IW layout after MA27BD: a marker, n, the offset of the factor in A, the kind of factor,
// then the pivots.
constexpr int kMarker = 0x4b45534c;  // "KESL"
constexpr int kHeader = 4;
// A positive definite matrix (Ipopt's KKT system with bounds only, once its inertia
// correction is done: the common case) gets Eigen's vectorised Cholesky L L^T, ~4x
// faster than reference LAPACK's Bunch-Kaufman; any other gets Bunch-Kaufman.
constexpr int kCholesky = 1;
constexpr int kBunchKaufman = 2;
using DenseMap = Eigen::Map<Eigen::MatrixXd>;
// dsytrf's workspace: n * its block size (reference LAPACK's ilaenv gives 64).
constexpr int kBlock = 64;

long factor_entries(int n) { return static_cast<long>(n) * n; }
long real_workspace(int n, int nz) {
  return nz + factor_entries(n) + static_cast<long>(kBlock) * n;
}
int integer_workspace(int n) { return kHeader + n; }
// A workspace size as a Fortran INTEGER; -1 when it does not fit one.
int as_fortran_int(long size) {
  return size > std::numeric_limits<int>::max() ? -1 : static_cast<int>(size);
}

void clear_info(int* info) {
  for (int i = 0; i < kInfoLength; ++i) info[i] = 0;
}

// Set by kestrel_dense_ma27_definiteness_only() for this thread's factorizations.
thread_local bool t_definiteness_only = false;

// The 1-based index of the first non-finite value, or 0 when all are finite. Only asked
// after a failed Cholesky: every entry of the lower triangle enters its own entry of L, and
// from there a diagonal pivot, so one that is not finite fails it (cholesky() checks each).
int first_nonfinite(int nz, const double* values) {
  for (int e = 0; e < nz; ++e)
    if (!std::isfinite(values[e])) return e + 1;
  return 0;
}

// The lower triangle of the n x n matrix (column-major) from MA27's triplets, duplicates
// summed in their order. The strict upper triangle is left as it was: nothing reads it
// (Eigen's lower Cholesky and its solves, LAPACK's dsytrf / dsytrs with "L").
void assemble(int n, int nz, const int* irn, const int* icn, const double* values, double* dense) {
  for (int c = 0; c < n; ++c)
    std::memset(dense + c + static_cast<long>(c) * n, 0, sizeof(double) * (n - c));
  for (int e = 0; e < nz; ++e) {
    // (i, j) and (j, i) are the same entry.
    const int r = irn[e] > icn[e] ? irn[e] : icn[e];
    const int c = irn[e] > icn[e] ? icn[e] : irn[e];
    dense[(r - 1) + static_cast<long>(c - 1) * n] += values[e];
  }
}

// In-place Cholesky of the lower triangle; false when a pivot is not positive (or the
// smallest is below `zero`, MA27's zero-pivot threshold: then it is not definite enough to
// call nonsingular either, and Bunch-Kaufman decides).
bool cholesky(int n, double* dense, double zero) {
  DenseMap m(dense, n, n);
  Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(m);
  if (llt.info() != Eigen::Success) return false;
  for (int k = 0; k < n; ++k) {
    const double d = m(k, k);
    if (!(d * d > zero) || !std::isfinite(d)) return false;
  }
  return true;
}

}  // namespace

extern "C" int kestrel_dense_ma27_workspace(int n, int nz) {
  return as_fortran_int(real_workspace(n, nz));
}

extern "C" int kestrel_dense_ma27_definiteness_only(int on) {
  const int previous = t_definiteness_only ? 1 : 0;
  t_definiteness_only = on != 0;
  return previous;
}

extern "C" void ma27id_(int* icntl, double* cntl) {
  for (int i = 0; i < kIcntlLength; ++i) icntl[i] = 0;
  for (int i = 0; i < kCntlLength; ++i) cntl[i] = 0.0;
  cntl[0] = 0.1;  // MA27's pivot tolerance default (unused: Bunch-Kaufman)
  cntl[2] = 0.0;  // a pivot of magnitude <= this is zero
}

extern "C" void ma27ad_(int* n, int* nz, const int* irn, const int* icn, int* /*iw*/, int* /*liw*/,
                        int* /*ikeep*/, int* /*iw1*/, int* nsteps, int* iflag, int* /*icntl*/,
                        double* /*cntl*/, int* info, double* ops) {
  clear_info(info);
  *nsteps = 1;
  *ops = 0.0;
  if (*n < 1) {
    info[0] = *iflag = -1;
    return;
  }
  if (*nz < 0) {
    info[0] = *iflag = -2;
    return;
  }
  for (int e = 0; e < *nz; ++e)
    if (irn[e] < 1 || irn[e] > *n || icn[e] < 1 || icn[e] > *n) {
      info[0] = *iflag = 1;
      info[1] = e + 1;
      return;
    }
  const int la = kestrel_dense_ma27_workspace(*n, *nz);
  if (la < 0) {  // the dense factor does not fit a Fortran INTEGER's range
    info[0] = *iflag = -4;
    return;
  }
  info[0] = *iflag = 0;
  info[4] = la;
  info[5] = integer_workspace(*n);
  *ops = static_cast<double>(*n) * *n * *n / 3.0;
}

extern "C" void ma27bd_(int* n, int* nz, const int* irn, const int* icn, double* a, int* la,
                        int* iw, int* liw, int* /*ikeep*/, int* nsteps, int* maxfrt, int* /*iw1*/,
                        int* /*icntl*/, double* cntl, int* info) {
  clear_info(info);
  const int dim = *n;
  const long need = real_workspace(dim, *nz);
  if (*liw < integer_workspace(dim)) {
    info[0] = -3;
    info[1] = integer_workspace(dim);
    return;
  }
  if (*la < need) {
    info[0] = -4;
    const int fits = as_fortran_int(need);
    info[1] = fits < 0 ? std::numeric_limits<int>::max() : fits;
    return;
  }
  *nsteps = 1;
  *maxfrt = dim;
  double* factor = a + *nz;
  const double zero = cntl[2] > 0.0 ? cntl[2] : 0.0;
  assemble(dim, *nz, irn, icn, a, factor);
  iw[0] = kMarker;
  iw[1] = dim;
  iw[2] = *nz;
  if (cholesky(dim, factor, zero)) {
    iw[3] = kCholesky;
    info[14] = 0;  // positive definite: no negative eigenvalue
    return;
  }
  iw[0] = 0;  // no factor until Bunch-Kaufman is done
  const int bad = first_nonfinite(*nz, a);
  if (bad != 0) {
    info[0] = -6;
    info[1] = bad;
    return;
  }
  if (t_definiteness_only) {
    info[14] = 1;  // not positive definite, and the caller needs no more than that
    return;
  }
  assemble(dim, *nz, irn, icn, a, factor);
  int* ipiv = iw + kHeader;
  const int lwork = kBlock * dim;
  int lapack_info = 0;
  dsytrf_("L", &dim, factor, &dim, ipiv, factor + factor_entries(dim), &lwork, &lapack_info, 1);
  if (lapack_info < 0) {
    info[0] = -6;
    return;
  }
  // Inertia and rank from the block-diagonal D.
  int negative = 0, rank = 0;
  for (int k = 0; k < dim; ++k) {
    const double d = factor[k + static_cast<long>(k) * dim];
    if (!std::isfinite(d)) {  // overflow in the elimination
      info[0] = -6;
      return;
    }
    if (ipiv[k] > 0 || k + 1 == dim) {
      if (std::abs(d) > zero) {
        ++rank;
        if (d < 0) ++negative;
      }
      continue;
    }
    const double off = factor[(k + 1) + static_cast<long>(k) * dim];
    const double d2 = factor[(k + 1) + static_cast<long>(k + 1) * dim];
    const double det = d * d2 - off * off;
    if (!std::isfinite(det)) {
      info[0] = -6;
      return;
    }
    if (det < 0) {
      rank += 2;
      negative += 1;
    } else if (det > 0) {
      rank += 2;
      if (d + d2 < 0) negative += 2;
    } else {
      rank += 1;  // a singular 2x2 block has one zero eigenvalue (it is not all zero)
      if (d + d2 < 0) negative += 1;
    }
    ++k;
  }
  iw[0] = kMarker;
  iw[3] = kBunchKaufman;
  info[14] = negative;
  if (rank < dim) {
    info[0] = 3;
    info[1] = rank;
  }
}

extern "C" void ma27cd_(int* n, double* a, int* /*la*/, int* iw, int* /*liw*/, double* /*w*/,
                        int* /*maxfrt*/, double* rhs, int* /*iw1*/, int* /*nsteps*/, int* /*icntl*/,
                        int* /*info*/) {
  if (iw[0] != kMarker || iw[1] != *n) {  // no factor of this size: leave a NaN, not a lie
    for (int i = 0; i < *n; ++i) rhs[i] = std::nan("");
    return;
  }
  if (iw[3] == kCholesky) {
    const DenseMap l(a + iw[2], *n, *n);
    Eigen::Map<Eigen::VectorXd> x(rhs, *n);
    l.triangularView<Eigen::Lower>().solveInPlace(x);
    l.triangularView<Eigen::Lower>().transpose().solveInPlace(x);
    return;
  }
  const int one = 1;
  int lapack_info = 0;
  dsytrs_("L", n, &one, a + iw[2], n, iw + kHeader, rhs, n, &lapack_info, 1);
}
