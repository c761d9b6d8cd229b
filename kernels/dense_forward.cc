// Dense forward: fast (fused SIMD GEMM) and plain (Eigen) twins.
#include "kernels/dense.h"
#include "kernels/dense_check.h"
#include "kernels/gemm.h"

namespace ir2l::kernels {
namespace {

GemmArgs forward_args(const char* fn, const float* W, const float* b, const DenseShape& s, const float* X, int ldx,
                      float* Y, int ldy, Activation act, Precision precision) {
  check_dense_forward(fn, W, b, s, X, ldx, Y, ldy);
  GemmArgs g;
  g.M = s.out;
  g.N = s.batch;
  g.K = s.in;
  g.A = W;
  g.lda = s.in;
  g.B = X;
  g.ldb = ldx;
  g.C = Y;
  g.ldc = ldy;
  g.bias = b;
  g.act = act;
  g.precision = precision;
  return g;
}

}  // namespace

void dense_forward(const float* W, const float* b, const DenseShape& s, const float* X, int ldx, float* Y, int ldy,
                   Activation act, Precision precision) {
  gemm(forward_args("dense_forward", W, b, s, X, ldx, Y, ldy, act, precision), true);
}

void dense_forward_serial(const float* W, const float* b, const DenseShape& s, const float* X, int ldx, float* Y,
                          int ldy, Activation act, Precision precision) {
  gemm(forward_args("dense_forward_serial", W, b, s, X, ldx, Y, ldy, act, precision), false);
}

void dense_forward_plain(const float* W, const float* b, const DenseShape& s, const float* X, int ldx, float* Y,
                         int ldy, Activation act, Precision precision) {
  gemm_plain(forward_args("dense_forward_plain", W, b, s, X, ldx, Y, ldy, act, precision));
}

}  // namespace ir2l::kernels
