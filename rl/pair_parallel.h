// Two independent pieces of work on two threads, each serial inside (nested OpenMP regions see one
// thread), when the OpenMP default is exactly 2 threads and no region is active; else one after the
// other. For the PPO update's actor and critic towers (equal cost): one fork/join per pair instead of
// one per GEMM and per reduction (≈ 30 per chunk), which on a shared 2-core machine costs more than
// the work it splits (measured, docs/RESULTS.md "Paper scale"). The kernels' results do not depend
// on the thread count, so neither do the results here. An exception from either is rethrown.
#pragma once

#include <omp.h>

#include <exception>

namespace ir2l::rl {

template <class A, class B>
void run_pair(A&& a, B&& b) {
  if (omp_get_max_threads() != 2 || omp_in_parallel()) {
    a();
    b();
    return;
  }
  std::exception_ptr err[2];
#pragma omp parallel num_threads(2)
  {
    const int t = omp_get_thread_num();
    omp_set_num_threads(1);  // this implicit task's nested regions: serial (not seen outside the region)
    try {
      if (t == 0)
        a();
      else
        b();
    } catch (...) {
      err[t] = std::current_exception();
    }
  }
  for (auto& e : err)
    if (e) std::rethrow_exception(e);
}

}  // namespace ir2l::rl
