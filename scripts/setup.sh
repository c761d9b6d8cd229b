#!/usr/bin/env bash
# Installs everything the build, the tests and the analysis scripts need on Debian 12, with apt-get
# only. Idempotent: packages already present are left alone. Run as root (or with sudo available).
set -euo pipefail

packages=(
  # toolchain
  g++ cmake make pkg-config git ca-certificates clang-format
  # libraries
  libeigen3-dev libbox2d-dev libhdf5-dev hdf5-tools libcli11-dev nlohmann-json3-dev
  libtomlplusplus-dev libgtest-dev libgmock-dev googletest libbenchmark-dev libomp-dev
  # cluster runs (optional MPI work queue)
  libopenmpi-dev openmpi-bin
  # analysis (Debian's /usr/bin/python3 is the interpreter the project uses)
  python3 python3-h5py python3-numpy python3-matplotlib
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

echo "setup: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "setup: done"
