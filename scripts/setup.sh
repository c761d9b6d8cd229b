#!/usr/bin/env bash
# Installs everything the build, the tests, the analysis scripts and the Python package need on
# Debian 12: system packages with apt-get, then two virtual environments on Debian's
# /usr/bin/python3 with pinned PyPI packages:
#   .venv      --system-site-packages: Debian's python3-numpy (1.24), -h5py, -torch + python/requirements.txt
#              (nanobind, scikit-build-core, Gymnasium, pytest)
#   .venv-np2  isolated: NumPy 2, h5py, Gymnasium, Minari (python/requirements-numpy2.txt)
# Idempotent and quick when everything is present: one line per step; apt's and pip's full output
# goes to build/setup.log, shown when a step fails. Run as root (or with sudo available).
# Usage: scripts/setup.sh [--no-venv]   (--no-venv: the system packages only)
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  # toolchain
  g++ cmake make pkg-config git ca-certificates clang-format ccache
  # libraries
  libeigen3-dev libbox2d-dev libhdf5-dev hdf5-tools libcli11-dev nlohmann-json3-dev
  libtomlplusplus-dev libgtest-dev libgmock-dev googletest libbenchmark-dev libomp-dev
  # cluster runs (optional MPI work queue)
  libopenmpi-dev openmpi-bin
  # analysis and the Python package (Debian's /usr/bin/python3 is the interpreter the project uses)
  python3 python3-dev python3-venv python3-h5py python3-numpy python3-matplotlib python3-torch
)

mkdir -p build
log=build/setup.log
: > "$log"
step() {  # description, command...: runs the command with its output in the log
  local what=$1; shift
  echo "setup: $what"
  if ! "$@" >> "$log" 2>&1; then
    echo "setup: FAILED: $what; the log ($log):" >&2
    cat "$log" >&2
    exit 1
  fi
}

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} system packages present"
else
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  step "apt-get update" $SUDO apt-get update
  step "apt-get install ${missing[*]}" $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
fi

[ "${1:-}" = "--no-venv" ] && exit 0

# venv DIR REQUIREMENTS [--system-site-packages]: creates DIR and installs the pinned requirements;
# a stamp (the requirements' text) makes a second run a no-op
venv() {
  local dir=$1 req=$2 flags=${3:-}
  local stamp=$dir/.ir2l-requirements
  if [ -x "$dir/bin/python" ] && [ -f "$stamp" ] && cmp -s "$req" "$stamp"; then
    echo "setup: $dir up to date ($req)"
    return
  fi
  if [ ! -x "$dir/bin/python" ]; then
    # shellcheck disable=SC2086
    step "create $dir (/usr/bin/python3 ${flags:-isolated})" /usr/bin/python3 -m venv $flags "$dir"
  fi
  step "pip install -r $req into $dir" "$dir/bin/python" -m pip install --disable-pip-version-check \
    --no-input -r "$req"
  cp "$req" "$stamp"
}
venv .venv python/requirements.txt --system-site-packages
venv .venv-np2 python/requirements-numpy2.txt
echo "setup: done"
