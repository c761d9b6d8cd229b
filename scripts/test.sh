#!/usr/bin/env bash
# Sets up (apt-get), builds and runs the test suites; each build compiles only what its suites need:
#   1. Release (-O3 -march=native, the fast paths): everything (apps, the Box2D reference worlds and
#      their alignment tests), every CTest test, then scripts/test_python.sh on the same build (when
#      present);
#   after it, the CUDA backend compiled and linked (IR2L_CUDA, only its libraries, tests and bench;
#      nothing is run: the GPU checks are scripts/gpu-check.sh), skipped when nvcc is not installed;
#   2. the kernel tests built for AVX2 (-march=haswell: the 6 x 16 micro-kernel of CPUs without
#      AVX-512), when this CPU has AVX2;
#   2b. the kernels library compiled (not run) for Sapphire Rapids (-march=sapphirerapids:
#      AVX-512, AVX512-BF16, AMX), unless this CPU has AMX (then the Release suite ran them);
#   3. the portable scalar build (IR2L_FORCE_SCALAR): the library suites common, kernels, sim, io and
#      rl (not apps: the command line does not depend on the SIMD path; no Box2D reference);
#   4. AddressSanitizer + UndefinedBehaviorSanitizer: the suites common, kernels, sim and io whole,
#      and of rl the tests that run the numeric and file code without long training (sanitize_rl
#      below: the PPO gradient, the plain twins, composition, rewards, normalizers, checkpoint files,
#      bad input, resume); no Box2D reference.
# No build compiles the benchmarks. Compiles go through ccache when it is installed (scripts/setup.sh
# installs it): the cache is CCACHE_DIR (default ~/.cache/ccache, the folder CI keeps), capped at
# CCACHE_MAXSIZE (default 5G). At the end (or on a failure) it prints each stage's wall time.
# Usage: scripts/test.sh [--quick]   (--quick: the Release build only)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh

jobs=$(nproc)
quick=0
[ "${1:-}" = "--quick" ] && quick=1

launcher=()
if command -v ccache > /dev/null; then
  export CCACHE_DIR=${CCACHE_DIR:-$HOME/.cache/ccache}
  export CCACHE_MAXSIZE=${CCACHE_MAXSIZE:-5G}
  export CCACHE_BASEDIR=$PWD CCACHE_NOHASHDIR=1  # hits across clones in other folders
  ccache --zero-stats > /dev/null
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_CUDA_COMPILER_LAUNCHER=ccache)
  echo "== ccache: $CCACHE_DIR (max $CCACHE_MAXSIZE)"
else
  echo "== ccache not found: compiling without a cache"
fi

# ---- stage times ------------------------------------------------------------------------------------
stage_names=()
stage_secs=()
current_stage=""
current_t0=0
report() {
  local rc=$?
  [ ${#stage_names[@]} -eq 0 ] && [ -z "$current_stage" ] && return
  echo "== stage wall times:"
  local total=0
  for i in "${!stage_names[@]}"; do
    printf '   %-34s %6d s\n' "${stage_names[$i]}" "${stage_secs[$i]}"
    total=$((total + stage_secs[i]))
  done
  if [ -n "$current_stage" ]; then
    printf '   %-34s %6d s (FAILED here)\n' "$current_stage" $((SECONDS - current_t0))
    total=$((total + SECONDS - current_t0))
  fi
  printf '   %-34s %6d s%s\n' "total" "$total" "$([ "$rc" -ne 0 ] && echo " (exit $rc)")"
  if command -v ccache > /dev/null; then ccache --show-stats 2> /dev/null | grep -E '^ *(Hits|Misses|Cache size)' || true; fi
}
trap report EXIT
stage() {  # name, command...: runs the command and records its wall time
  current_stage=$1
  current_t0=$SECONDS
  shift
  "$@"
  stage_names+=("$current_stage")
  stage_secs+=($((SECONDS - current_t0)))
  current_stage=""
}

configure() {  # build folder, cmake options...
  local dir=$1; shift
  echo "== configure $dir"
  cmake -S . -B "$dir" -DIR2L_BUILD_TESTS=ON -DIR2L_BUILD_BENCH=OFF "${launcher[@]}" "$@" > "$dir.configure.log" 2>&1 \
    || { cat "$dir.configure.log"; exit 1; }
}
build() {  # build folder, targets... (none: all)
  local dir=$1; shift
  echo "== build $dir${*:+ (targets: $*)}"
  if [ $# -eq 0 ]; then cmake --build "$dir" -j"$jobs"; else cmake --build "$dir" -j"$jobs" --target "$@"; fi
}
run_ctest() {  # build folder, ctest selection options...
  local dir=$1; shift
  echo "== test $dir${*:+ ($*)}"
  ctest --test-dir "$dir" --output-on-failure --no-tests=error -j"$jobs" --timeout 900 "$@"
}

# the library suites' test executables and CTest labels (cmake/Testing.cmake)
lib_targets=(ir2l_common_tests ir2l_kernels_tests ir2l_sim_tests ir2l_io_tests ir2l_rl_tests)
# rl tests under the sanitizers: numeric and file code, no long training runs
sanitize_rl='(^|/)(PpoGradient|PlainTwin|Composition|Rewards|RunningMeanStd|ReturnNormalizer|CheckpointFiles|BadInput)\.|^Trainer\.ResumeIsBitIdentical$'

release() {
  configure build/release -DCMAKE_BUILD_TYPE=Release
  build build/release
  run_ctest build/release
}

python_tests() {
  if [ -f scripts/test_python.sh ]; then
    bash scripts/test_python.sh build/release
  else
    echo "== python: scripts/test_python.sh not present: skipped"
  fi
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
  configure build/cuda -DCMAKE_BUILD_TYPE=Release -DIR2L_CUDA=ON -DCMAKE_CUDA_COMPILER="$nvcc" -DIR2L_BOX2D_REFERENCE=OFF
  build build/cuda ir2l_cuda_tests ir2l_gpu_bench
}

avx2_kernels() {  # the kernels' AVX2 code path (6 x 16 micro-kernel), its tests only
  if ! grep -qw avx2 /proc/cpuinfo || ! grep -qw fma /proc/cpuinfo; then
    echo "== avx2: this CPU has no AVX2/FMA: AVX2 kernel tests skipped"
    return
  fi
  if ! grep -qw avx512f /proc/cpuinfo; then
    echo "== avx2: this CPU has no AVX-512: the Release suite's native build is the AVX2 build (skipped here)"
    return
  fi
  configure build/avx2 -DCMAKE_BUILD_TYPE=Release -DIR2L_NATIVE=OFF -DCMAKE_CXX_FLAGS=-march=haswell \
    -DIR2L_BOX2D_REFERENCE=OFF
  build build/avx2 ir2l_kernels_tests
  build/avx2/tests/kernels/ir2l_kernels_tests --gtest_brief=1
}

spr_kernels() {  # the AVX-512, AVX512-BF16 and AMX kernels compiled for Sapphire Rapids: the library, compile only
  # (their tests run in the Release suite on CPUs that have them); skipped when this CPU is one
  if grep -qw amx_tile /proc/cpuinfo; then
    echo "== sapphirerapids: this CPU has AMX: the Release suite ran these kernels"
    return
  fi
  # the library only: a test executable would be run by CTest's test discovery at build time
  configure build/spr -DCMAKE_BUILD_TYPE=Release -DIR2L_NATIVE=OFF -DCMAKE_CXX_FLAGS=-march=sapphirerapids \
    -DIR2L_BOX2D_REFERENCE=OFF -DIR2L_BUILD_TESTS=OFF
  build build/spr ir2l_kernels
}

scalar() {
  configure build/scalar -DCMAKE_BUILD_TYPE=Release -DIR2L_FORCE_SCALAR=ON -DIR2L_NATIVE=OFF -DIR2L_BOX2D_REFERENCE=OFF
  build build/scalar "${lib_targets[@]}"
  run_ctest build/scalar -L '^(common|kernels|sim|io|rl)$'
}

sanitize() {
  configure build/sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo -DIR2L_SANITIZE=ON -DIR2L_BOX2D_REFERENCE=OFF
  build build/sanitize "${lib_targets[@]}"
  run_ctest build/sanitize -L '^(common|kernels|sim|io)$'
  run_ctest build/sanitize -L '^rl$' -R "$sanitize_rl"
}

mkdir -p build
stage "release (all, every test)" release
stage "python (test_python.sh)" python_tests
stage "cuda (compile only)" cuda_build
if [ "$quick" = 0 ]; then
  stage "avx2 kernels" avx2_kernels
  stage "sapphirerapids kernels (compile only)" spr_kernels
  stage "scalar (library suites)" scalar
  stage "sanitize (subset)" sanitize
fi
echo "== all test builds passed"
