// Dense layers on the GPU. cuBLAS is column-major: the row-major X[D][N] (ld ldx) is the
// column-major N×D matrix Xc, W[H][D] is the column-major D×H matrix Wc, Y[H][N] is Yc (N×H), so
//   Y = W·X      <=>  Yc  = Xc·Wc               gemm(N, N, m=N, n=H, k=D)
//   dW = dZ·Xᵀ   <=>  dWc = Xcᵀ·dZc (D×H, ld D)  gemm(T, N, m=D, n=H, k=N)
//   dX = Wᵀ·dZ   <=>  dXc = dZc·Wcᵀ (N×D)        gemm(N, T, m=N, n=D, k=H)
#include <cublas_v2.h>

#include <string>

#include "kernels/cuda/kernels.h"
#include "kernels/cuda/launch.h"
#include "kernels/dense_check.h"

namespace ir2l::kernels::cuda {
namespace {

void sgemm(Blas& blas, const char* fn, cublasOperation_t ta, cublasOperation_t tb, int m, int n, int k, const float* A,
           int lda, const float* B, int ldb, float beta, float* C, int ldc) {
  const float one = 1.0f;
  const cublasStatus_t st =
      cublasSgemm(static_cast<cublasHandle_t>(blas.handle()), ta, tb, m, n, k, &one, A, lda, B, ldb, &beta, C, ldc);
  if (st != CUBLAS_STATUS_SUCCESS) throw std::runtime_error(std::string(fn) + ": cublasSgemm failed");
}

}  // namespace

void dense_forward(Blas& blas, const float* W, const float* b, const DenseShape& s, const float* X, int ldx, float* Y,
                   int ldy, Activation act) {
  const char* fn = "cuda::dense_forward";
  check_dense_forward(fn, W, b, s, X, ldx, Y, ldy);
  sgemm(blas, fn, CUBLAS_OP_N, CUBLAS_OP_N, s.batch, s.out, s.in, X, ldx, W, s.in, 0.0f, Y, ldy);
  launch::bias_act(Y, ldy, s.out, s.batch, b, act == Activation::kTanh, blas.stream());
}

void dense_backward(Blas& blas, const float* W, const DenseShape& s, const float* X, int ldx, const float* Y, int ldy,
                    float* dY, int lddy, Activation act, const DenseGrads& out) {
  const char* fn = "cuda::dense_backward";
  check_dense_backward(fn, W, s, X, ldx, Y, ldy, dY, lddy, act, out);
  const bool th = act == Activation::kTanh;
  launch::dz_db(th ? Y : nullptr, ldy, dY, lddy, s.out, s.batch, th, out.db, out.accumulate, blas.stream());
  sgemm(blas, fn, CUBLAS_OP_T, CUBLAS_OP_N, s.in, s.out, s.batch, X, ldx, dY, lddy, out.accumulate ? 1.0f : 0.0f,
        out.dW, s.in);
  if (out.dX != nullptr)
    sgemm(blas, fn, CUBLAS_OP_N, CUBLAS_OP_T, s.batch, s.in, s.out, dY, lddy, W, s.in, 0.0f, out.dX, out.lddx);
}

}  // namespace ir2l::kernels::cuda
