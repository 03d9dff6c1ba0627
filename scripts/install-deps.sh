#!/usr/bin/env bash
# Installs the Debian 12 packages modmd needs to build, test and benchmark, if any is missing.
# Needs root (or sudo) only when something must be installed.
set -euo pipefail
pkgs=(build-essential cmake ninja-build pkg-config
      libboost-dev libtomlplusplus-dev libhdf5-dev libgsl-dev libfmt-dev libcli11-dev libcgal-dev libxsimd-dev pybind11-dev python3-dev
      doctest-dev python3-numpy python3-h5py python3-matplotlib python3-pil python3-ase python3-mdanalysis python3-pytest
      python3-gsd python3-vtk9   # (tests: modmd export --format gsd / vtp read back by gsd.hoomd and VTK)
      jupyter-nbconvert python3-ipykernel   # (the notebooks of examples/notebooks)
      lammps bc time procps   # (the benchmarks: /usr/bin/time for peak memory, pgrep)
      openmpi-bin libopenmpi-dev)   # optional for the build: mpirun -n K modmd sweep (docs/shear-transition.md)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "modmd: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO=sudo
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
