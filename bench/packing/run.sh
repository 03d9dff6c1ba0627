#!/usr/bin/env bash
# bench/packing: the Lubachevsky-Stillinger packer on the packing benchmark (docs/packing.md).
#   bench/packing/run.sh [BUILD_DIR] [REPEATS]
# 3D monodisperse N = 4000 from random points to reduced pressure 1e12 (ls3d.toml: plain LS,
# growth rate 0.03 to the end, check_static = true), REPEATS runs with seeds 1..REPEATS; prints
# for each run the packing fraction, the reduced pressure, the static pressure (one more window
# at fixed radii after the stop: a jammed packing keeps it; docs/packing.md), the packer's wall
# and CPU time and the whole process time, events and collisions per CPU second, and the median
# CPU time. Then the 2D bidisperse 50:50, ratio 1.4, N = 4000 packing once. Single thread (the
# packer is serial). TWO_RATE=1 runs the old two-rate schedule instead (0.03, then 1.0 above
# Z = 1e3: dense but not jammed, its static pressure falls to ~1e4-1e5).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=$(cd "${1:-$here/../../build}" && pwd)
reps=${2:-3}
modmd=$build/bin/modmd
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
export OMP_NUM_THREADS=1
field() { /usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$@"; }
times=()
extra=()
[ "${TWO_RATE:-0}" = 1 ] && extra=(--set init.switch_pressure=1e3 --set init.final_growth_rate=1.0)
for r in $(seq "$reps"); do
  t0=$(date +%s.%N)
  "$modmd" run "$here/ls3d.toml" --overwrite -q --set system.seed="$r" --set init.quiet=true "${extra[@]}" -o "$work/ls3d.h5" >/dev/null
  t1=$(date +%s.%N)
  wall=$(echo "$t1 - $t0" | bc -l)
  s=$(field ls3d.json seconds); cpu=$(field ls3d.json cpu_seconds)
  times+=("$cpu")
  printf '3D N=4000 seed %d: phi %.5f  Z %.3g (static %.3g)  packer %.2f s wall, %.2f s CPU (process %.2f s)  %s events, %.3g events/CPU s, %s collisions, %.3g collisions/CPU s  stop: %s\n' \
    "$r" "$(field ls3d.json packing_fraction)" "$(field ls3d.json reduced_pressure)" \
    "$(field ls3d.json static_pressure)" "$s" "$cpu" "$wall" \
    "$(field ls3d.json events)" "$(echo "$(field ls3d.json events) / $cpu" | bc -l)" "$(field ls3d.json collisions)" \
    "$(echo "$(field ls3d.json collisions) / $cpu" | bc -l)" "$(field ls3d.json stop)"
done
med=$(printf '%s\n' "${times[@]}" | sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}')
echo "3D N=4000 median packer CPU time: $med s (target: 10 s on one thread); machine load: $(cut -d' ' -f1-3 /proc/loadavg)"
"$modmd" run "$here/ls3d.toml" --overwrite -q -o "$work/ls2d.h5" --set system.dimension=2 --set init.quiet=true \
  --set 'init.radii=[1.0, 1.4]' --set 'init.fractions=[0.5, 0.5]' --set init.report=ls2d.json >/dev/null
printf '2D bidisperse 1:1.4 N=4000 (constant growth rate 0.03): phi %.5f  Z %.3g (static %.3g)  %.2f s CPU  %s events\n' \
  "$(field ls2d.json packing_fraction)" "$(field ls2d.json reduced_pressure)" "$(field ls2d.json static_pressure)" \
  "$(field ls2d.json cpu_seconds)" "$(field ls2d.json events)"
