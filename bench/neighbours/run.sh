#!/usr/bin/env bash
# bench/neighbours: every cell geometry and mode on LJ liquids of 4000 and 100000 particles, 2D and
# 3D (modmd compare neighbours), with tables and bar charts for docs/cell-geometries.md.
#   bench/neighbours/run.sh [BUILD_DIR] [OUT_DIR] [REPEATS]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=$(cd "${1:-$here/../../build}" && pwd)
out=$(mkdir -p "${2:-$here/out}" && cd "${2:-$here/out}" && pwd)
reps=${3:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
scene() {  # dim lattice cells density
  cat <<EOT
[system]
dimension = $1
seed = 4
[[init]]
plugin = "lattice"
lattice = "$2"
cells = $3
density = $4
[[init]]
plugin = "maxwell-boltzmann"
temperature = 1.0
[neighbours]
plugin = "cell-list"
[[force]]
plugin = "lennard-jones"
cutoff = 2.5
variant = "shifted"
[integrator]
plugin = "velocity-verlet"
dt = 0.005
[run]
steps = 20
EOT
}
run() {  # name dim lattice cells density [extra]
  local name=$1
  scene "$2" "$3" "$4" "$5" > "$work/$name.toml"
  echo "== $name"
  "$build/bin/modmd" compare neighbours "$work/$name.toml" --repeat "$reps" --steps 20 \
    --csv "$out/$name.csv" --plot "$out/$name.png" ${6:-}
}
run 3d-4000 3 fcc "[10, 10, 10]" 0.8442
run 2d-4000 2 hexagonal "[45, 45]" 0.7
run 3d-100000 3 fcc "[29, 29, 29]" 0.8442 --no-brute-force
run 2d-100000 2 hexagonal "[224, 224]" 0.7 --no-brute-force
