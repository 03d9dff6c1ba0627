#!/usr/bin/env bash
# bench/packing/sweep.sh [BUILD_DIR] [N] [RATES...]
# Packing fraction and structure against the growth rate: 3D monodisperse N spheres (default
# 1000) from random points to Z = 1e12 with the two-rate schedule (the given rate up to Z = 1e3,
# then 1.0, set here: ls3d.toml itself is plain LS), one seed per rate. Prints one line per rate: rate, phi, Z, Q6 (global), crystalline
# fraction, contacts per non-rattler (tolerance 1e-6), events, packer seconds.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=$(cd "${1:-$here/../../build}" && pwd)
n=${2:-1000}
shift 2 || true
rates=("$@")
[ ${#rates[@]} -gt 0 ] || rates=(0.3 0.1 0.03 0.01 0.003 0.001)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
obs() { sed -n "s/^  $1 *\([-0-9.e+]*\)$/\1/p" out.txt; }
field() { /usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$@"; }
printf '%-8s %-9s %-9s %-8s %-8s %-8s %-10s %-8s\n' rate phi Z Q6 cryst z_nr events seconds
for g in "${rates[@]}"; do
  "$build/bin/modmd" run "$here/ls3d.toml" -o "$work/s.h5" --set init.count="$n" --set init.growth_rate="$g" \
    --set init.report=s.json --set init.quiet=true \
    --set init.switch_pressure=1e3 --set init.final_growth_rate=1.0 --set init.check_static=false \
    --set 'analyzer=[{plugin = "packing", every = 1}]' > out.txt 2>&1 || {
    # older CLIs cannot add an analyzer with --set: fall back to a scene file
    cat > s.toml <<EOT
[system]
dimension = 3
seed = 1
[[init]]
plugin = "lubachevsky-stillinger"
count = $n
growth_rate = $g
switch_pressure = 1e3
final_growth_rate = 1.0
report = "s.json"
quiet = true
[[analyzer]]
plugin = "packing"
every = 1
[run]
steps = 0
[output]
file = "s.h5"
EOT
    "$build/bin/modmd" run s.toml > out.txt 2>&1
  }
  printf '%-8s %-9.5f %-9.3g %-8.4f %-8.4f %-8.3f %-10s %-8.2f\n' "$g" "$(field s.json packing_fraction)" \
    "$(field s.json reduced_pressure)" "$(obs q6_global)" "$(obs crystalline_fraction)" "$(obs contact_number_nr)" \
    "$(field s.json events)" "$(field s.json seconds)"
done
