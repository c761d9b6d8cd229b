#include "kernels/cuda/blas.h"

#include <cublas_v2.h>
#include <cuda_runtime_api.h>

#include <stdexcept>
#include <string>

#include "kernels/cuda/device_buffer.h"

namespace ir2l::kernels::cuda {

Blas::Blas(bool tf32) : tf32_(tf32) {
  cudaStream_t s = nullptr;
  cuda_check(cudaStreamCreateWithFlags(&s, cudaStreamNonBlocking), "Blas: cudaStreamCreate");
  stream_ = s;
  cublasHandle_t h = nullptr;
  if (cublasCreate(&h) != CUBLAS_STATUS_SUCCESS) {
    cudaStreamDestroy(s);
    throw std::runtime_error("Blas: cublasCreate failed");
  }
  handle_ = h;
  if (cublasSetStream(h, s) != CUBLAS_STATUS_SUCCESS ||
      cublasSetMathMode(h, tf32 ? CUBLAS_TF32_TENSOR_OP_MATH : CUBLAS_DEFAULT_MATH) != CUBLAS_STATUS_SUCCESS) {
    cublasDestroy(h);
    cudaStreamDestroy(s);
    throw std::runtime_error("Blas: cublasSetStream / cublasSetMathMode failed");
  }
}

Blas::~Blas() {
  cublasDestroy(static_cast<cublasHandle_t>(handle_));
  cudaStreamDestroy(static_cast<cudaStream_t>(stream_));
}

void Blas::synchronize() const {
  cuda_check(cudaStreamSynchronize(static_cast<cudaStream_t>(stream_)), "Blas::synchronize");
}

}  // namespace ir2l::kernels::cuda
