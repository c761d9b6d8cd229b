// Blas: the cuBLAS handle and the CUDA stream every kernels/cuda function of one caller runs on.
// FP32 by default; tf32 = true lets cuBLAS use TF32 tensor cores for the GEMMs (10-bit mantissa
// inputs, FP32 accumulation: not within the FP32 parity tolerances of tests/cuda).
#pragma once

namespace ir2l::kernels::cuda {

class Blas {
 public:
  explicit Blas(bool tf32 = false);
  ~Blas();
  Blas(const Blas&) = delete;
  Blas& operator=(const Blas&) = delete;

  void* handle() const { return handle_; }  // cublasHandle_t
  void* stream() const { return stream_; }  // cudaStream_t
  bool tf32() const { return tf32_; }
  void synchronize() const;

 private:
  void* handle_ = nullptr;
  void* stream_ = nullptr;
  bool tf32_ = false;
};

}  // namespace ir2l::kernels::cuda
