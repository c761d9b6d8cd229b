#!/usr/bin/env bash
# The CUDA backend's checks on a machine with an NVIDIA GPU and a copy of this tree (no network
# needed): configure + build with IR2L_CUDA=ON (only the CUDA test binary and the GPU bench), run the
# GPU parity tests, run the GPU bench; logs and JSON into "${OUT:-gpu-results}/" (7 files). Within
# 8 minutes on an H100 (every step has a time limit). Fails early and loudly when nvidia-smi, nvcc,
# cmake or g++ is missing or the build fails; a failing parity test is recorded and the bench still runs.
# A skipped parity test fails the check too (on a GPU machine it means the device did not answer), as
# does a test binary that ran no test: "passed" means every GPU test ran and passed.
#
# Libraries: the configure step needs scripts/setup.sh's headers (Eigen, toml++, nlohmann-json,
# CLI11, GoogleTest, HDF5; Box2D and Google Benchmark are switched off). A machine without them
# takes them from a folder packed on a Debian 12 machine that has them:
#   scripts/gpu-check.sh --pack .gpu-deps     # copies the installed packages' files (dpkg -L)
#   IR2L_DEPS=.gpu-deps scripts/gpu-check.sh  # on the GPU machine (.gpu-deps is the default)
# Usage: scripts/gpu-check.sh [--pack DIR]
set -uo pipefail
cd "$(dirname "$0")/.."

dep_packages=(libeigen3-dev nlohmann-json3-dev libtomlplusplus-dev libtomlplusplus3 libcli11-dev libgtest-dev
  libgmock-dev googletest libhdf5-dev libhdf5-103-1 libhdf5-cpp-103-1 libhdf5-hl-100 libhdf5-hl-cpp-100)

if [ "${1:-}" = "--pack" ]; then
  dest=${2:?usage: scripts/gpu-check.sh --pack DIR}
  mkdir -p "$dest"
  for p in "${dep_packages[@]}"; do
    dpkg -L "$p" > /dev/null 2>&1 || { echo "gpu-check --pack: package $p is not installed (run scripts/setup.sh)" >&2; exit 2; }
    dpkg -L "$p" | while read -r f; do
      if [ -f "$f" ] || [ -L "$f" ]; then cp -a --parents "$f" "$dest"; fi
    done
  done
  echo "gpu-check --pack: $(du -sh "$dest" | cut -f1) in $dest"
  exit 0
fi

out="${OUT:-gpu-results}"
mkdir -p "$out"
summary="$out/summary.txt"
: > "$summary"
start=$(date +%s)
note() { echo "== gpu-check: $*" | tee -a "$summary"; }
die() { echo "gpu-check: FAILED: $*" | tee -a "$summary" >&2; exit 1; }
left() { echo $((480 - ($(date +%s) - start))); }  # seconds left of the 8-minute budget

# ---- the machine ------------------------------------------------------------------------------------
command -v nvidia-smi > /dev/null || die "nvidia-smi not found: no NVIDIA driver on this machine"
nvidia-smi >> "$summary" 2>&1 || die "nvidia-smi failed: no usable NVIDIA GPU"
nvcc=$(command -v nvcc || true)
[ -z "$nvcc" ] && [ -x /usr/local/cuda/bin/nvcc ] && nvcc=/usr/local/cuda/bin/nvcc
[ -n "$nvcc" ] || die "nvcc not found (PATH or /usr/local/cuda/bin)"
command -v cmake > /dev/null || die "cmake not found"
command -v g++ > /dev/null || die "g++ not found"
note "nvcc $("$nvcc" --version | tail -1), cmake $(cmake --version | head -1 | cut -d' ' -f3), g++ $(g++ -dumpfullversion)"

# ---- configure and build (CUDA libraries, their tests and the bench only) -------------------------
deps="${IR2L_DEPS:-.gpu-deps}"
extra=()
if [ -d "$deps/usr" ]; then
  d=$(cd "$deps" && pwd)
  note "libraries from $d"
  extra+=("-DCMAKE_PREFIX_PATH=$d/usr;$d/usr/lib/x86_64-linux-gnu/cmake;$d/usr/share"
    "-DHDF5_C_INCLUDE_DIR=$d/usr/include/hdf5/serial"
    "-DHDF5_C_LIBRARY_hdf5=$d/usr/lib/x86_64-linux-gnu/hdf5/serial/libhdf5.so"
    "-DHDF5_C_COMPILER_EXECUTABLE=HDF5_C_COMPILER_EXECUTABLE-NOTFOUND")
  export CPATH="$d/usr/include${CPATH:+:$CPATH}"
fi
b=build/gpu-check
# warnings are not errors here: another host compiler may warn where Debian's g++ 12 does not
timeout 120 cmake -S . -B "$b" -DCMAKE_BUILD_TYPE=Release -DIR2L_CUDA=ON -DCMAKE_CUDA_COMPILER="$nvcc" \
  -DIR2L_BUILD_TESTS=ON -DIR2L_BUILD_BENCH=OFF -DIR2L_BOX2D_REFERENCE=OFF -DIR2L_WERROR=OFF "${extra[@]}" \
  > "$out/configure.log" 2>&1 \
  || { tail -30 "$out/configure.log"; die "configure failed (see configure.log; missing libraries: scripts/gpu-check.sh --pack, above)"; }
note "configured in $(( $(date +%s) - start )) s"
timeout $(( $(left) - 150 )) cmake --build "$b" -j"$(nproc)" --target ir2l_cuda_tests ir2l_gpu_bench \
  > "$out/build.log" 2>&1 || { tail -40 "$out/build.log"; die "build failed (see build.log)"; }
note "built in $(( $(date +%s) - start )) s"

# ---- parity tests (a failure is recorded, the bench still runs) -------------------------------------
status=0
timeout $(( $(left) - 90 )) "$b/tests/cuda/ir2l_cuda_tests" --gtest_output="json:$out/gpu-tests.json" \
  > "$out/tests.log" 2>&1
rc=$?
# On a GPU machine a skipped GPU test is a failure (IR2L_REQUIRE_GPU skips where no device answers),
# and so is a run of no test at all: read GoogleTest's summary lines (1.12 has no
# --gtest_fail_if_no_test_selected).
ran=$(sed -nE 's/^\[==========\] ([0-9]+) tests? from .* ran\..*/\1/p' "$out/tests.log" | tail -1)
passed=$(sed -nE 's/^\[  PASSED  \] ([0-9]+) tests?\..*/\1/p' "$out/tests.log" | tail -1)
skipped=$(sed -nE 's/^\[  SKIPPED \] ([0-9]+) tests?, listed below:.*/\1/p' "$out/tests.log" | tail -1)
ran=${ran:-0} passed=${passed:-0} skipped=${skipped:-0}
if [ $rc -ne 0 ]; then status=1; note "parity tests FAILED (rc $rc): $(grep -c '^\[  FAILED  \]' "$out/tests.log") lines of failures, see tests.log"
elif [ "$ran" -eq 0 ]; then status=1; note "parity tests FAILED: no test ran (see tests.log)"
elif [ "$skipped" -gt 0 ]; then
  status=1
  note "parity tests FAILED: $skipped of $ran skipped on this GPU machine (a skip here is a failure):"
  grep -E '^\[  SKIPPED \] [A-Za-z_][^ ]*$' "$out/tests.log" | head -20 | tee -a "$summary"
  grep -m1 -E 'no CUDA device' "$out/tests.log" | tee -a "$summary"
else note "parity tests passed: $passed of $ran, none skipped"; fi
grep -E '^\[ gpu twin \]' "$out/tests.log" >> "$summary"

# ---- bench ----------------------------------------------------------------------------------------
remaining=$(left)
[ "$remaining" -gt 20 ] || { note "no time left for the bench"; exit 1; }
timeout $(( remaining - 5 )) "$b/bench/cuda/ir2l_gpu_bench" > "$out/bench.json" 2>> "$summary"
rc=$?
if [ $rc -ne 0 ]; then status=1; note "bench FAILED (rc $rc)"; else note "bench: $(tr -d '\n' < "$out/bench.json" | cut -c1-400)"; fi
note "done in $(( $(date +%s) - start )) s, status $status"
exit $status
