// The diagonal Gaussian head on the GPU (kernels/gaussian_head.h's twins).
#include "kernels/check.h"
#include "kernels/cuda/kernels.h"
#include "kernels/cuda/launch.h"
#include "kernels/gaussian_head.h"

namespace ir2l::kernels::cuda {

void gaussian_log_prob(Blas& blas, const float* mean, int ldm, const float* logstd, const float* actions, int lda,
                       int A, int N, float* logp) {
  check_gaussian_head("cuda::gaussian_log_prob", mean, ldm, logstd, actions, lda, A, N);
  require_ptr(logp, "cuda::gaussian_log_prob", "logp");
  launch::gaussian_log_prob(mean, ldm, logstd, actions, lda, A, N, logp, blas.stream());
}

void gaussian_log_prob_backward(Blas& blas, const float* mean, int ldm, const float* logstd, const float* actions,
                                int lda, int A, int N, const float* dlogp, float* dmean, int ldd, float* dlogstd,
                                bool accumulate) {
  const char* fn = "cuda::gaussian_log_prob_backward";
  check_gaussian_head(fn, mean, ldm, logstd, actions, lda, A, N);
  require_ptr(dlogp, fn, "dlogp");
  require_matrix(dmean, A, N, ldd, fn, "dmean");
  require_ptr(dlogstd, fn, "dlogstd");
  launch::gaussian_log_prob_backward(mean, ldm, logstd, actions, lda, A, N, dlogp, dmean, ldd, dlogstd, accumulate,
                                     blas.stream());
}

void gaussian_entropy(Blas& blas, const float* logstd, int A, float* out) {
  require_ptr(logstd, "cuda::gaussian_entropy", "logstd");
  require_positive(A, "cuda::gaussian_entropy", "A (action dims)");
  require_ptr(out, "cuda::gaussian_entropy", "out");
  launch::gaussian_entropy(logstd, A, out, blas.stream());
}

}  // namespace ir2l::kernels::cuda
