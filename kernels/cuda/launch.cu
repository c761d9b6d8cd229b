// The element-wise and reduction kernels of kernels/cuda (the GEMMs are cuBLAS, see dense.cc).
// Reductions are deterministic: fixed threads per block, a fixed per-thread stride, a fixed tree.
#include "kernels/cuda/launch.h"

#include <cuda_runtime.h>

namespace ir2l::kernels::cuda::launch {
namespace {

constexpr int kThreads = 256;
constexpr int kPpoThreads = 256;
constexpr int kSsqBlockElems = 1 << 16;  // elements per sum_squares block
constexpr float kHalfLog2Pi = 0.918938533204672742f;

cudaStream_t s_of(void* stream) { return static_cast<cudaStream_t>(stream); }
unsigned grid_for(std::size_t n, int threads, unsigned cap = 65535u * 16u) {
  const std::size_t g = (n + static_cast<std::size_t>(threads) - 1) / static_cast<std::size_t>(threads);
  return static_cast<unsigned>(g < cap ? (g > 0 ? g : 1) : cap);
}

// sum over the block of one double per thread (blockDim.x == T, a power of two); thread 0 gets it
template <int T>
__device__ double block_sum(double v, double* shared) {
  shared[threadIdx.x] = v;
  __syncthreads();
  for (int s = T / 2; s > 0; s /= 2) {
    if (static_cast<int>(threadIdx.x) < s) shared[threadIdx.x] += shared[threadIdx.x + s];
    __syncthreads();
  }
  return shared[0];
}

__global__ void bias_act_kernel(float* Y, int ldy, int N, const float* b, bool tanh_act) {
  const int h = static_cast<int>(blockIdx.y);
  const float bias = b[h];
  float* row = Y + static_cast<long>(h) * ldy;
  for (int n = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x); n < N;
       n += static_cast<int>(gridDim.x * blockDim.x)) {
    const float z = row[n] + bias;
    row[n] = tanh_act ? tanhf(z) : z;
  }
}

__global__ void dz_db_kernel(const float* Y, int ldy, float* dY, int lddy, int N, bool tanh_act, float* db,
                             bool accumulate) {
  __shared__ double shared[kThreads];
  const int h = static_cast<int>(blockIdx.x);
  float* d = dY + static_cast<long>(h) * lddy;
  const float* y = tanh_act ? Y + static_cast<long>(h) * ldy : nullptr;
  double sum = 0.0;
  for (int n = static_cast<int>(threadIdx.x); n < N; n += kThreads) {
    float v = d[n];
    if (tanh_act) {
      v = v * (1.0f - y[n] * y[n]);
      d[n] = v;
    }
    sum += static_cast<double>(v);
  }
  const double total = block_sum<kThreads>(sum, shared);
  if (threadIdx.x == 0) db[h] = accumulate ? db[h] + static_cast<float>(total) : static_cast<float>(total);
}

__global__ void copy_rows_kernel(const float* src, int lds, float* dst, int ldd, int N) {
  const int r = static_cast<int>(blockIdx.y);
  for (int n = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x); n < N;
       n += static_cast<int>(gridDim.x * blockDim.x))
    dst[static_cast<long>(r) * ldd + n] = src[static_cast<long>(r) * lds + n];
}

__global__ void adam_kernel(float* p, const float* g, float* m, float* v, std::size_t n, float beta1, float beta2,
                            float eps, float step_size, float sqrt_bc2) {
  for (std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x; i < n;
       i += static_cast<std::size_t>(gridDim.x) * blockDim.x) {
    const float gi = g[i];
    const float mi = beta1 * m[i] + (1.0f - beta1) * gi;
    const float vi = beta2 * v[i] + (1.0f - beta2) * (gi * gi);
    m[i] = mi;
    v[i] = vi;
    p[i] -= step_size * (mi / (sqrtf(vi) / sqrt_bc2 + eps));
  }
}

__global__ void gaussian_log_prob_kernel(const float* mean, int ldm, const float* logstd, const float* actions, int lda,
                                         int A, int N, float* logp) {
  const int n = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
  if (n >= N) return;
  float c = 0.0f;
  for (int j = 0; j < A; ++j) c += logstd[j] + kHalfLog2Pi;
  float lp = -c;
  for (int j = 0; j < A; ++j) {
    const float inv2var = 0.5f * expf(-2.0f * logstd[j]);
    const float d = actions[static_cast<long>(j) * lda + n] - mean[static_cast<long>(j) * ldm + n];
    lp -= d * d * inv2var;
  }
  logp[n] = lp;
}

__global__ void gaussian_backward_kernel(const float* mean, int ldm, const float* logstd, const float* actions, int lda,
                                         int N, const float* dlogp, float* dmean, int ldd, float* dlogstd,
                                         bool accumulate) {
  __shared__ double shared[kThreads];
  const int j = static_cast<int>(blockIdx.x);
  const float ivar = expf(-2.0f * logstd[j]);
  const float* m = mean + static_cast<long>(j) * ldm;
  const float* a = actions + static_cast<long>(j) * lda;
  float* dm = dmean + static_cast<long>(j) * ldd;
  double sum = 0.0;
  for (int n = static_cast<int>(threadIdx.x); n < N; n += kThreads) {
    const float d = a[n] - m[n];
    const float zd = d * ivar;
    dm[n] = dlogp[n] * zd;
    sum += static_cast<double>(dlogp[n] * (d * zd - 1.0f));
  }
  const double total = block_sum<kThreads>(sum, shared);
  if (threadIdx.x == 0) dlogstd[j] = accumulate ? dlogstd[j] + static_cast<float>(total) : static_cast<float>(total);
}

__global__ void gaussian_entropy_kernel(const float* logstd, int A, float* out) {
  float h = 0.0f;
  for (int j = 0; j < A; ++j) h += 0.5f + kHalfLog2Pi + logstd[j];
  *out = h;
}

__global__ void add_scalar_kernel(float* x, int n, float s) {
  const int i = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
  if (i < n) x[i] += s;
}

// kernels/ppo_loss.cc sample_terms<float>, one sample per thread
__global__ void ppo_terms_kernel(PpoArgs a, float* dlogp, float* dvalue, double* partials) {
  __shared__ double shared[kPpoThreads];
  const int n = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
  double t_surr = 0, t_vloss = 0, t_clipped = 0, t_kl = 0;
  if (n < a.B) {
    const float invB = 1.0f / static_cast<float>(a.B);
    const float eps = a.clip;
    const float lpn = a.logp_new[n], lpo = a.logp_old[n];
    const float A = a.adv[n];
    const float ratio = expf(lpn - lpo);
    const float lo = 1.0f - eps, hi = 1.0f + eps;
    const float rc = fminf(fmaxf(ratio, lo), hi);
    const float s1 = ratio * A, s2 = rc * A;
    const bool take1 = s1 <= s2;
    const bool inside = ratio >= lo && ratio <= hi;
    const float surr = take1 ? s1 : s2;
    const float g_logp = (take1 || inside) ? -invB * A * ratio : 0.0f;
    const float V = a.value[n], Vo = a.value_old[n], R = a.ret[n];
    const float e1 = V - R;
    const float vc = 0.5f * a.value_coef;
    float vloss, g_v;
    if (a.clipped_value) {
      const float dv = V - Vo;
      const float dvc = fminf(fmaxf(dv, -eps), eps);
      const float e2 = Vo + dvc - R;
      const bool first = e1 * e1 >= e2 * e2;
      const bool vin = dv >= -eps && dv <= eps;
      vloss = first ? e1 * e1 : e2 * e2;
      g_v = first ? vc * invB * 2.0f * e1 : (vin ? vc * invB * 2.0f * e2 : 0.0f);
    } else {
      vloss = e1 * e1;
      g_v = vc * invB * 2.0f * e1;
    }
    if (dlogp) dlogp[n] = g_logp;
    if (dvalue) dvalue[n] = g_v;
    t_surr = surr;
    t_vloss = vloss;
    t_clipped = inside ? 0.0 : 1.0;
    t_kl = static_cast<double>(lpo - lpn);
  }
  const double sums[4] = {t_surr, t_vloss, t_clipped, t_kl};
  for (int q = 0; q < 4; ++q) {
    const double total = block_sum<kPpoThreads>(sums[q], shared);
    if (threadIdx.x == 0) partials[blockIdx.x * 4 + static_cast<unsigned>(q)] = total;
    __syncthreads();  // shared is reused by the next quantity
  }
}

__global__ void sum_squares_kernel(const float* x, std::size_t n, double* partials) {
  __shared__ double shared[kThreads];
  const std::size_t b = static_cast<std::size_t>(blockIdx.x) * kSsqBlockElems;
  const std::size_t e = b + kSsqBlockElems < n ? b + kSsqBlockElems : n;
  double s = 0.0;
  for (std::size_t i = b + threadIdx.x; i < e; i += kThreads) s += static_cast<double>(x[i]) * x[i];
  const double total = block_sum<kThreads>(s, shared);
  if (threadIdx.x == 0) partials[blockIdx.x] = total;
}

__global__ void scale_kernel(float* x, std::size_t n, float s) {
  for (std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x; i < n;
       i += static_cast<std::size_t>(gridDim.x) * blockDim.x)
    x[i] *= s;
}

}  // namespace

void bias_act(float* Y, int ldy, int H, int N, const float* b, bool tanh_act, void* stream) {
  const dim3 grid(grid_for(static_cast<std::size_t>(N), kThreads, 64u), static_cast<unsigned>(H));
  bias_act_kernel<<<grid, kThreads, 0, s_of(stream)>>>(Y, ldy, N, b, tanh_act);
}

void dz_db(const float* Y, int ldy, float* dY, int lddy, int H, int N, bool tanh_act, float* db, bool accumulate,
           void* stream) {
  dz_db_kernel<<<static_cast<unsigned>(H), kThreads, 0, s_of(stream)>>>(Y, ldy, dY, lddy, N, tanh_act, db, accumulate);
}

void copy_rows(const float* src, int lds, float* dst, int ldd, int rows, int N, void* stream) {
  const dim3 grid(grid_for(static_cast<std::size_t>(N), kThreads, 64u), static_cast<unsigned>(rows));
  copy_rows_kernel<<<grid, kThreads, 0, s_of(stream)>>>(src, lds, dst, ldd, N);
}

void adam(float* p, const float* g, float* m, float* v, std::size_t n, float beta1, float beta2, float eps,
          float step_size, float sqrt_bc2, void* stream) {
  adam_kernel<<<grid_for(n, kThreads, 4096u), kThreads, 0, s_of(stream)>>>(p, g, m, v, n, beta1, beta2, eps, step_size,
                                                                           sqrt_bc2);
}

void gaussian_log_prob(const float* mean, int ldm, const float* logstd, const float* actions, int lda, int A, int N,
                       float* logp, void* stream) {
  gaussian_log_prob_kernel<<<grid_for(static_cast<std::size_t>(N), kThreads), kThreads, 0, s_of(stream)>>>(
      mean, ldm, logstd, actions, lda, A, N, logp);
}

void gaussian_log_prob_backward(const float* mean, int ldm, const float* logstd, const float* actions, int lda, int A,
                                int N, const float* dlogp, float* dmean, int ldd, float* dlogstd, bool accumulate,
                                void* stream) {
  gaussian_backward_kernel<<<static_cast<unsigned>(A), kThreads, 0, s_of(stream)>>>(
      mean, ldm, logstd, actions, lda, N, dlogp, dmean, ldd, dlogstd, accumulate);
}

void gaussian_entropy(const float* logstd, int A, float* out, void* stream) {
  gaussian_entropy_kernel<<<1, 1, 0, s_of(stream)>>>(logstd, A, out);
}

void add_scalar(float* x, int n, float s, void* stream) {
  add_scalar_kernel<<<grid_for(static_cast<std::size_t>(n), kThreads), kThreads, 0, s_of(stream)>>>(x, n, s);
}

int ppo_blocks(int B) { return (B + kPpoThreads - 1) / kPpoThreads; }

void ppo_terms(const PpoArgs& a, float* dlogp, float* dvalue, double* partials, void* stream) {
  ppo_terms_kernel<<<static_cast<unsigned>(ppo_blocks(a.B)), kPpoThreads, 0, s_of(stream)>>>(a, dlogp, dvalue,
                                                                                             partials);
}

int sum_squares_blocks(std::size_t n) { return static_cast<int>((n + kSsqBlockElems - 1) / kSsqBlockElems); }

void sum_squares(const float* x, std::size_t n, double* partials, void* stream) {
  sum_squares_kernel<<<static_cast<unsigned>(sum_squares_blocks(n)), kThreads, 0, s_of(stream)>>>(x, n, partials);
}

void scale(float* x, std::size_t n, float s, void* stream) {
  scale_kernel<<<grid_for(n, kThreads, 4096u), kThreads, 0, s_of(stream)>>>(x, n, s);
}

}  // namespace ir2l::kernels::cuda::launch
