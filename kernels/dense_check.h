// The argument checks of a dense layer's forward and backward (dense.h), shared by every backend
// (the CPU kernels and their plain twins, kernels/cuda/dense.cc): fn names the caller in the error.
#pragma once

#include "kernels/check.h"
#include "kernels/dense.h"

namespace ir2l::kernels {

// what forward and backward both check: the shape is positive, W is its H x D matrix
inline void check_dense_shape(const char* fn, const float* W, const DenseShape& s) {
  require_positive(s.in, fn, "shape.in");
  require_positive(s.out, fn, "shape.out");
  require_positive(s.batch, fn, "shape.batch");
  require_matrix(W, s.out, s.in, s.in, fn, "W");
}

inline void check_dense_forward(const char* fn, const float* W, const float* b, const DenseShape& s, const float* X,
                                int ldx, const float* Y, int ldy) {
  check_dense_shape(fn, W, s);
  require_ptr(b, fn, "b");
  require_matrix(X, s.in, s.batch, ldx, fn, "X");
  require_matrix(Y, s.out, s.batch, ldy, fn, "Y");
}

inline void check_dense_backward(const char* fn, const float* W, const DenseShape& s, const float* X, int ldx,
                                 const float* Y, int ldy, const float* dY, int lddy, Activation act,
                                 const DenseGrads& out) {
  check_dense_shape(fn, W, s);
  require_matrix(X, s.in, s.batch, ldx, fn, "X");
  if (act == Activation::kTanh) require_matrix(Y, s.out, s.batch, ldy, fn, "Y");
  require_matrix(dY, s.out, s.batch, lddy, fn, "dY");
  require_ptr(out.dW, fn, "dW");
  require_ptr(out.db, fn, "db");
  if (out.dX != nullptr) require_matrix(out.dX, s.in, s.batch, out.lddx, fn, "dX");
}

}  // namespace ir2l::kernels
