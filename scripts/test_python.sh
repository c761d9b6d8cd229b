#!/usr/bin/env bash
# The Python package's tests: builds the module ir2l._core in BUILD_DIR (configured with
# IR2L_PYTHON=ON; it links the sim library objects that build already has, so only the binding and
# nanobind are compiled) and runs pytest (python/tests) twice: under .venv (Debian's NumPy 1.24,
# h5py, PyTorch) and under .venv-np2 (NumPy 2, Minari). Exits non-zero on any failure, and when
# pytest collected no test (its exit code 5).
# Usage: scripts/test_python.sh BUILD_DIR     (e.g. build/release, after its C++ suite)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:?usage: scripts/test_python.sh BUILD_DIR}
build=${build%/}
bash scripts/setup.sh > /dev/null  # the venvs (a no-op when present); its log: build/setup.log
root=$PWD

echo "== python: configure $build with IR2L_PYTHON=ON"
mkdir -p "$build"
cmake -S . -B "$build" -DIR2L_PYTHON=ON -DPython_EXECUTABLE="$root/.venv/bin/python" \
  > "$build.python-configure.log" 2>&1 || { cat "$build.python-configure.log"; exit 1; }
echo "== python: build ir2l._core (and the ir2l command the tests compare against)"
cmake --build "$build" -j"$(nproc)" --target _core ir2l > "$build.python-build.log" 2>&1 \
  || { cat "$build.python-build.log"; exit 1; }

export PYTHONPATH="$root/$build/python" IR2L_BIN="$root/$build/apps/ir2l" OMP_WAIT_POLICY=PASSIVE
export PYTHONDONTWRITEBYTECODE=1
status=0
for venv in .venv .venv-np2; do
  echo "== python: pytest under $venv ($("$venv/bin/python" -c 'import numpy; print("NumPy", numpy.__version__)'))"
  set +e
  "$venv/bin/python" -m pytest -q -p no:cacheprovider python/tests
  rc=$?
  set -e
  if [ $rc -eq 5 ]; then
    echo "== python: pytest under $venv collected no tests" >&2
    status=1
  elif [ $rc -ne 0 ]; then
    status=1
  fi
done
[ $status -eq 0 ] && echo "== python: all tests passed"
exit $status
