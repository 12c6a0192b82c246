#!/usr/bin/env bash
# Installs the Debian packages dexsynth needs. Idempotent; run as root (or with sudo) on Debian 12.
# Usage: scripts/install-deps.sh [--optional|--tests]   (--tests adds PyTorch, which the tests use to read
# `dataset export --format dro` back, pytest for the Python module's tests and matplotlib for scripts/sweep.py;
# --optional adds plotting, PyTorch for `dataset export --format dro`, and libtorch-dev with OpenBLAS for the
# learned D(R,O) network (learning/, dexsynth-learn: built where libtorch-dev is found); OSMesa + libpng and Open MPI are installed because `dexsynth render` and
# `dataset build` under mpirun are built by default when they are found)
set -euo pipefail

packages=(
  cmake ninja-build pkg-config g++ clang-format
  libeigen3-dev liburdfdom-dev libtinyxml2-dev libconsole-bridge-dev libassimp-dev
  libtbb-dev libcli11-dev nlohmann-json3-dev
  libmujoco-dev libqhull-dev
  libosmesa6-dev libpng-dev
  libcgal-dev libgmp-dev libmpfr-dev libfcl-dev libccd-dev
  coinor-libipopt-dev libnlopt-cxx-dev libhdf5-dev
  pybind11-dev python3-dev python3-numpy python3-h5py
  libgtest-dev libgmock-dev libbenchmark-dev
  libopenmpi-dev openmpi-bin
)
case "${1:-}" in
  --optional) packages+=(python3-matplotlib python3-torch libtorch-dev libopenblas-dev) ;;
  # the D(R,O) export test reads the file back with torch; tests/python runs under pytest; sweep.py plots
  --tests) packages+=(python3-torch python3-pytest python3-matplotlib) ;;
  "") ;;
  *) echo "install-deps: unknown option '$1' (expected --optional or --tests)" >&2; exit 2 ;;
esac

missing=()
for package in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$package")
  fi
done
if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
  exit 0
fi

sudo_cmd=()
if [[ $(id -u) -ne 0 ]]; then sudo_cmd=(sudo); fi
echo "install-deps: installing ${missing[*]}"
"${sudo_cmd[@]}" apt-get update -q
DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
