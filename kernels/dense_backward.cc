// Dense backward: dZ (fused with db), dW = dZ·Xᵀ, dX = Wᵀ·dZ. Fast and plain twins.
#include <omp.h>

#include "kernels/dense.h"
#include "kernels/dense_check.h"
#include "kernels/gemm.h"
#include "kernels/simd.h"

namespace ir2l::kernels {
namespace {

GemmArgs dw_args(const DenseShape& s, const float* X, int ldx, const float* dZ, int lddz, const DenseGrads& out,
                 Precision precision) {
  GemmArgs g;  // dW[H][D] = dZ[H][N] · (X[D][N])ᵀ
  g.precision = precision;
  g.trans_b = true;
  g.M = s.out;
  g.N = s.in;
  g.K = s.batch;
  g.A = dZ;
  g.lda = lddz;
  g.B = X;
  g.ldb = ldx;
  g.C = out.dW;
  g.ldc = s.in;
  g.accumulate = out.accumulate;
  return g;
}

GemmArgs dx_args(const float* W, const DenseShape& s, const float* dZ, int lddz, const DenseGrads& out,
                 Precision precision) {
  GemmArgs g;  // dX[D][N] = (W[H][D])ᵀ · dZ[H][N]
  g.precision = precision;
  g.trans_a = true;
  g.M = s.in;
  g.N = s.batch;
  g.K = s.out;
  g.A = W;
  g.lda = s.in;
  g.B = dZ;
  g.ldb = lddz;
  g.C = out.dX;
  g.ldc = out.lddx;
  return g;
}

// row i: dZ = dY ⊙ (1 − Y²) (tanh) in place, db[i] (+)= Σ_n dZ in a fixed lane order
void dz_and_db_row(const float* y, float* dy, int n, bool tanh_act, float* db, bool accumulate) {
  using namespace simd;
  V acc = vzero();
  int j = 0;
  for (; j + kVW <= n; j += kVW) {
    V d = vload(dy + j);
    if (tanh_act) {
      const V yy = vload(y + j);
      d = vmul(d, vfnma(yy, yy, vset1(1.0f)));
      vstore(dy + j, d);
    }
    acc = vadd(acc, d);
  }
  if (j < n) {
    V d = vload_n(dy + j, n - j);
    if (tanh_act) {
      const V yy = vload_n(y + j, n - j);
      d = vmul(d, vfnma(yy, yy, vset1(1.0f)));
      vstore_n(dy + j, d, n - j);
    }
    acc = vadd(acc, d);
  }
  const float sum = vsum(acc);
  *db = accumulate ? *db + sum : sum;
}

}  // namespace

void dense_backward(const float* W, const DenseShape& s, const float* X, int ldx, const float* Y, int ldy, float* dY,
                    int lddy, Activation act, const DenseGrads& out, Precision precision) {
  check_dense_backward("dense_backward", W, s, X, ldx, Y, ldy, dY, lddy, act, out);
  const bool th = act == Activation::kTanh;
#pragma omp parallel for schedule(static) if (s.out * static_cast <long>(s.batch) > 32768)
  for (int i = 0; i < s.out; ++i)
    dz_and_db_row(th ? Y + static_cast<long>(i) * ldy : nullptr, dY + static_cast<long>(i) * lddy, s.batch, th,
                  out.db + i, out.accumulate);
  gemm(dw_args(s, X, ldx, dY, lddy, out, precision), true);
  if (out.dX != nullptr) gemm(dx_args(W, s, dY, lddy, out, precision), true);
}

void dense_backward_plain(const float* W, const DenseShape& s, const float* X, int ldx, const float* Y, int ldy,
                          float* dY, int lddy, Activation act, const DenseGrads& out, Precision precision) {
  check_dense_backward("dense_backward_plain", W, s, X, ldx, Y, ldy, dY, lddy, act, out);
  for (int i = 0; i < s.out; ++i) {
    float sum = 0.0f;
    for (int j = 0; j < s.batch; ++j) {
      float& d = dY[static_cast<long>(i) * lddy + j];
      if (act == Activation::kTanh) {
        const float y = Y[static_cast<long>(i) * ldy + j];
        d = d * (1.0f - y * y);
      }
      sum += d;
    }
    out.db[i] = out.accumulate ? out.db[i] + sum : sum;
  }
  gemm_plain(dw_args(s, X, ldx, dY, lddy, out, precision));
  if (out.dX != nullptr) gemm_plain(dx_args(W, s, dY, lddy, out, precision));
}

}  // namespace ir2l::kernels
