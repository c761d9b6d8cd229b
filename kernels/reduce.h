// Deterministic parallel reductions: the range is cut into fixed blocks of kReduceBlock elements
// (independent of the thread count), each block's partial is computed by one thread in a fixed
// order, and the partials are summed in block order. Results are bit-identical for any thread count.
#pragma once

#include <cstddef>
#include <vector>

namespace ir2l::kernels {

inline constexpr std::size_t kReduceBlock = 4096;

// sum over blocks of f(begin, end) -> double, in block order
template <class F>
double block_reduce(std::size_t n, F&& f) {
  const std::size_t blocks = (n + kReduceBlock - 1) / kReduceBlock;
  std::vector<double> part(blocks, 0.0);
  const long nb = static_cast<long>(blocks);
#pragma omp parallel for schedule(static) if (blocks > 1)
  for (long i = 0; i < nb; ++i) {
    const std::size_t b = static_cast<std::size_t>(i) * kReduceBlock;
    const std::size_t e = b + kReduceBlock < n ? b + kReduceBlock : n;
    part[static_cast<std::size_t>(i)] = f(b, e);
  }
  double s = 0.0;
  for (double p : part) s += p;
  return s;
}

}  // namespace ir2l::kernels
