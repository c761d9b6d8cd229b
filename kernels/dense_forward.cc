// Dense forward: fast (fused SIMD GEMM) and plain (Eigen) twins.
#include "kernels/check.h"
#include "kernels/dense.h"
#include "kernels/gemm.h"

namespace ir2l::kernels {
namespace {

GemmArgs forward_args(const char* fn, const float* W, const float* b, const DenseShape& s, const float* X, int ldx,
                      float* Y, int ldy, Activation act, Precision precision) {
  require_positive(s.in, fn, "shape.in");
  require_positive(s.out, fn, "shape.out");
  require_positive(s.batch, fn, "shape.batch");
  require_matrix(W, s.out, s.in, s.in, fn, "W");
  require_ptr(b, fn, "b");
  require_matrix(X, s.in, s.batch, ldx, fn, "X");
  require_matrix(Y, s.out, s.batch, ldy, fn, "Y");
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
