#!/usr/bin/env bash
# Sets up (apt-get), builds and runs the whole test suite:
#   1. Release (-O3 -march=native, the fast paths), 2. the portable scalar build
#   (IR2L_FORCE_SCALAR), 3. AddressSanitizer + UndefinedBehaviorSanitizer; after the Release suite,
#   the CUDA backend compiled and linked (IR2L_CUDA, only its libraries, tests and bench; nothing is
#   run: the GPU checks are scripts/gpu-check.sh), skipped when nvcc is not installed; and the kernel
#   tests built for AVX2 (-march=haswell: the 6 x 16 micro-kernel of CPUs without AVX-512), when this
#   CPU has AVX2.
# Usage: scripts/test.sh [--quick]   (--quick: the Release build only)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh

jobs=$(nproc)
quick=0
[ "${1:-}" = "--quick" ] && quick=1

run_suite() {  # name, cmake options...
  local name=$1; shift
  echo "== test: $name build"
  cmake -S . -B "build/$name" -DIR2L_BUILD_TESTS=ON -DIR2L_BUILD_BENCH=OFF "$@" > "build/$name.configure.log" 2>&1 \
    || { cat "build/$name.configure.log"; exit 1; }
  cmake --build "build/$name" -j"$jobs"
  ctest --test-dir "build/$name" --output-on-failure --no-tests=error -j"$jobs" --timeout 900
}

cuda_build() {  # compile and link the CUDA backend; no GPU needed, no test run
  local nvcc
  nvcc=$(command -v nvcc || true)
  [ -z "$nvcc" ] && [ -x /usr/local/cuda/bin/nvcc ] && nvcc=/usr/local/cuda/bin/nvcc
  if [ -z "$nvcc" ]; then
    echo "== cuda: nvcc not found (PATH, /usr/local/cuda/bin): CUDA build skipped"
    return
  fi
  echo "== cuda build ($nvcc; compile and link only)"
  cmake -S . -B build/cuda -DCMAKE_BUILD_TYPE=Release -DIR2L_CUDA=ON -DCMAKE_CUDA_COMPILER="$nvcc" \
    -DIR2L_BUILD_TESTS=ON -DIR2L_BUILD_BENCH=OFF > build/cuda.configure.log 2>&1 \
    || { cat build/cuda.configure.log; exit 1; }
  cmake --build build/cuda -j"$jobs" --target ir2l_cuda_tests ir2l_gpu_bench
}

avx2_kernels() {  # the kernels' AVX2 code path (6 x 16 micro-kernel), its tests only
  if ! grep -qw avx2 /proc/cpuinfo || ! grep -qw fma /proc/cpuinfo; then
    echo "== avx2: this CPU has no AVX2/FMA: AVX2 kernel tests skipped"
    return
  fi
  echo "== test: avx2 kernels build (-march=haswell)"
  cmake -S . -B build/avx2 -DCMAKE_BUILD_TYPE=Release -DIR2L_NATIVE=OFF -DCMAKE_CXX_FLAGS=-march=haswell \
    -DIR2L_BUILD_TESTS=ON -DIR2L_BUILD_BENCH=OFF > build/avx2.configure.log 2>&1 \
    || { cat build/avx2.configure.log; exit 1; }
  cmake --build build/avx2 -j"$jobs" --target ir2l_kernels_tests
  build/avx2/tests/kernels/ir2l_kernels_tests --gtest_brief=1
}

mkdir -p build
run_suite release -DCMAKE_BUILD_TYPE=Release
cuda_build
if [ "$quick" = 0 ]; then
  avx2_kernels
  run_suite scalar -DCMAKE_BUILD_TYPE=Release -DIR2L_FORCE_SCALAR=ON -DIR2L_NATIVE=OFF
  run_suite sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo -DIR2L_SANITIZE=ON
fi
echo "== all test builds passed"
