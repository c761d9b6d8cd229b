#include "kernels/cuda/tower.h"

#include "kernels/check.h"
#include "kernels/cuda/kernels.h"
#include "kernels/cuda/launch.h"

namespace ir2l::kernels::cuda {

CudaMlp::CudaMlp(const Mlp& host) : layout_(host) {
  params_.upload(host.params);
  grads_.resize(host.params.size());
}

void CudaMlp::download(Mlp& host) const {
  require(host.num_params() == num_params(), "CudaMlp::download", "the host Mlp has another layout");
  params_.download(host.params);
  grads_.download(host.grads);
}

void CudaActivations::resize(const Mlp& net, int N) {
  n_ = N;
  ld_ = (N + 15) / 16 * 16;
  outs_.resize(static_cast<std::size_t>(net.num_layers()));
  for (int l = 0; l < net.num_layers(); ++l) {
    const std::size_t need = static_cast<std::size_t>(net.layer(l).out) * static_cast<std::size_t>(ld_);
    if (outs_[static_cast<std::size_t>(l)].size() < need) outs_[static_cast<std::size_t>(l)].resize(need);
  }
  const std::size_t g = static_cast<std::size_t>(net.max_width()) * static_cast<std::size_t>(ld_);
  for (auto& b : grads_)
    if (b.size() < g) b.resize(g);
}

void tower_forward_train(Blas& blas, const CudaMlp& net, const float* X, int ldx, int N, CudaActivations& acts) {
  const char* fn = "cuda::tower_forward_train";
  require_positive(N, fn, "N");
  require_matrix(X, net.layout().input_dim(), N, ldx, fn, "X");
  acts.resize(net.layout(), N);
  const float* in = X;
  int ldin = ldx;
  for (int l = 0; l < net.num_layers(); ++l) {
    const LayerLayout& L = net.layout().layer(l);
    dense_forward(blas, net.W(l), net.b(l), DenseShape{L.in, L.out, N}, in, ldin, acts.out(l), acts.ld(), L.act);
    in = acts.out(l);
    ldin = acts.ld();
  }
}

void tower_backward(Blas& blas, CudaMlp& net, const float* X, int ldx, int N, CudaActivations& acts, const float* dOut,
                    int ldd, bool accumulate) {
  const char* fn = "cuda::tower_backward";
  require_positive(N, fn, "N");
  require(acts.batch() == N, fn, "acts were not produced by a forward over N samples");
  require_matrix(X, net.layout().input_dim(), N, ldx, fn, "X");
  require_matrix(dOut, net.layout().output_dim(), N, ldd, fn, "dOut");
  const int ld = acts.ld();
  int cur = 0;
  launch::copy_rows(dOut, ldd, acts.grad(cur), ld, net.layout().output_dim(), N, blas.stream());
  for (int l = net.num_layers() - 1; l >= 0; --l) {
    const LayerLayout& L = net.layout().layer(l);
    const float* in = l == 0 ? X : acts.out(l - 1);
    const int ldin = l == 0 ? ldx : ld;
    DenseGrads g;
    g.dW = net.dW(l);
    g.db = net.db(l);
    g.dX = l > 0 ? acts.grad(1 - cur) : nullptr;
    g.lddx = ld;
    g.accumulate = accumulate;
    dense_backward(blas, net.W(l), DenseShape{L.in, L.out, N}, in, ldin, acts.out(l), ld, acts.grad(cur), ld, L.act, g);
    cur = 1 - cur;
  }
}

}  // namespace ir2l::kernels::cuda
