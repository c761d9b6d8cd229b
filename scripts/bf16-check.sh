#!/usr/bin/env bash
# The BF16 towers' checks and figures on this CPU in one command, for a machine with AMX or
# AVX512-BF16 (it runs anywhere; without either unit it checks the emulation only): the CPU and the
# BF16 paths it has, a Release build, the BF16 tests (every available path bit-identical to the plain
# twin; a hardware path present but not chosen fails), one `ir2l bench --precision bf16
# --paper-update` run against FP32 on a quiet machine, and a table of the figures beside the targets
# of kernels/README.md ("BF16": on AMX PPO >= 5x, inference >= 4x, dense >= 50 % of the AMX peak, one
# paper-scale update <= 6 s; on AVX512-BF16 PPO >= 1.6x). About 10 minutes on 2 cores.
# Files into OUT (default bench/results/bf16-check-<cpu>-<date>): cpu.txt, tests.log, bench.json,
# bench.csv, bench.log, summary.md (scripts/bf16_summary.py). Needs scripts/setup.sh's packages.
# Usage: scripts/bf16-check.sh [OUT]
set -euo pipefail
cd "$(dirname "$0")/.."

model=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')
slug=$(echo "$model" | tr 'A-Z' 'a-z' | tr -cs 'a-z0-9' '-' | sed 's/-$//' | cut -c1-40)
out=${1:-bench/results/bf16-check-$slug-$(date -u +%Y-%m-%d)}
if [ -e "$out" ] && [ -n "$(ls -A "$out" 2>/dev/null)" ]; then
  echo "bf16-check: $out exists and is not empty (name another folder)" >&2
  exit 2
fi
mkdir -p "$out"
build=build/bf16-check
{
  echo "model: $model"
  echo "cores: $(nproc)"
  echo "git: $(git rev-parse --short=12 HEAD 2>/dev/null || echo unknown)"
  flags=$(grep -m1 -o -w 'avx512f\|avx512_bf16\|amx_tile\|amx_bf16' /proc/cpuinfo | sort -u | tr '\n' ' ')
  echo "flags: ${flags:-none of avx512f, avx512_bf16, amx_tile, amx_bf16}"
  echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
} | tee "$out/cpu.txt"

launcher=()
if command -v ccache > /dev/null; then  # as scripts/test.sh
  export CCACHE_DIR=${CCACHE_DIR:-$HOME/.cache/ccache} CCACHE_BASEDIR=$PWD CCACHE_NOHASHDIR=1
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
echo "== build (Release, tests on) in $build"
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DIR2L_BUILD_BENCH=OFF "${launcher[@]}" > "$out/build.log" 2>&1
cmake --build "$build" -j "$(nproc)" --target ir2l ir2l_kernels_tests ir2l_rl_tests >> "$out/build.log" 2>&1 ||
  { echo "bf16-check: build failed (see $out/build.log)" >&2; exit 1; }

echo "== BF16 tests"
tests_ok=1
for t in kernels/ir2l_kernels_tests:'Bf16*' rl/ir2l_rl_tests:'Precision.*:RolloutLayout.*'; do
  "$build/tests/${t%%:*}" --gtest_filter="${t#*:}" >> "$out/tests.log" 2>&1 || tests_ok=0
done
grep -E '^\[ bf16 \]|^\[  (PASSED|FAILED|SKIPPED) ' "$out/tests.log"

echo "== ir2l bench --precision bf16 --paper-update (median of 5 repeats)"
"$build/apps/ir2l" bench --precision bf16 --paper-update --no-log --tasks goal --worlds 1024 --env-steps 100 \
  --repeats 5 --json --csv "$out/bench.csv" > "$out/bench.json" 2> "$out/bench.log"

echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$out/cpu.txt"
/usr/bin/python3 scripts/bf16_summary.py "$out" "$tests_ok"
echo "== files in $out"
[ "$tests_ok" = 1 ] || { echo "bf16-check: a BF16 test failed (see $out/tests.log)" >&2; exit 1; }
