#!/usr/bin/env bash
# bench/granular: the cost of a step with capillary bridges, in the same run against
#  - Lennard-Jones at the same N on the same configuration with the same list radius (sigma =
#    2 / 2^(1/6), cutoff 2.2 = the rupture distance, skin 0.3): the same pairs in the list;
#  - LAMMPS pair_style gran/hooke/history on the same configuration (positions, radii and
#    velocities exported by bench_granular --lammps-data), if lmp is installed.
#   bench/granular/run.sh [BUILD_DIR] [REPEATS]
# N = 32000 spheres of radius 1, Lubachevsky-Stillinger packing at packing fraction 0.62 (made
# once, about a minute, kept as BUILD_DIR/bench-granular/pack.h5), Maxwell-Boltzmann start at
# T = 0.5 so that bridges form (no shear), velocity Verlet dt = 0.0005, one thread. Every run
# makes 3000 steps and is timed over steps 1001..3000 (bridges have formed by then); LAMMPS runs
# 1000 + 2000 steps and the second "Loop time" counts. Medians of REPEATS (default 3) runs; the
# bridge and LJ runs of a repeat are back to back, and the median of their ratios is printed too
# (the host has slow phases that change within seconds).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=$(cd "${1:-$here/../../build}" && pwd)
reps=${2:-3}
runner=$build/bin/bench_granular
[ -x "$runner" ] || { echo "no $runner: build the target bench_granular" >&2; exit 2; }
cache=$build/bench-granular
mkdir -p "$cache"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMP_NUM_THREADS=1
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
field() { sed -n "s/\(^\|.* \)$1 \([^ ]*\).*/\2/p"; }

if [ ! -s "$cache/pack.h5" ]; then
  echo "making the packing (once): $cache/pack.h5"
  (cd "$cache" && "$runner" "$here/pack.toml" | grep lubachevsky)
fi
cd "$work"
ln -s "$cache/pack.h5" pack.h5
"$runner" "$here/bridge.toml" --lammps-data "$work/config.data" >/dev/null

b=(); l=(); q=(); m=(); bc=(); lc=(); mc=(); bline=""; lline=""; mneigh=""
for r in $(seq "$reps"); do
  bline=$("$runner" "$here/bridge.toml" --warmup 1000)
  b+=("$(echo "$bline" | field ms_per_step)")
  bc+=("$(echo "$bline" | field cpu_ms_per_step)")
  lline=$("$runner" "$here/lj.toml" --warmup 1000)
  l+=("$(echo "$lline" | field ms_per_step)")
  q+=("$(echo "${b[-1]} / ${l[-1]}" | bc -l)")
  lc+=("$(echo "$lline" | field cpu_ms_per_step)")
  if command -v lmp >/dev/null; then
    out=$(lmp -in "$here/in.gran-history" -var data "$work/config.data" -log none -echo none)
    loop=$(echo "$out" | sed -n 's/^Loop time of \([0-9.e+-]*\) on .* for 2000 steps.*/\1/p' | tail -1)
    cpu=$(echo "$out" | sed -n 's/^\([0-9.]*\)% CPU use.*/\1/p' | tail -1)
    m+=("$(printf '%.4f' "$(echo "1000 * $loop / 2000" | bc -l)")")
    mc+=("$(printf '%.4f' "$(echo "1000 * $loop * $cpu / 100 / 2000" | bc -l)")")
    mneigh=$(echo "$out" | sed -n 's/^Total # of neighbors = \([0-9]*\).*/\1/p' | tail -1)
  fi
done
med() { printf '%s\n' "$@" | median; }
tb=$(med "${b[@]}"); tl=$(med "${l[@]}"); cb=$(med "${bc[@]}"); cl=$(med "${lc[@]}")
printf '\nN = %s, packing fraction 0.62, %s repeats, ms per step over steps 1001..3000, medians\n' \
  "$(echo "$bline" | field N)" "$reps"
printf '(wall: the machine is shared; cpu: process CPU time, LAMMPS: Loop time x %%CPU)\n'
printf '%-30s %9s %9s %10s %9s   %s\n' "code" "wall" "cpu" "pairs" "bridges" "runs (wall / cpu)"
printf '%-30s %9.3f %9.3f %10s %9s   %s / %s\n' "modmd capillary-bridge" "$tb" "$cb" "$(echo "$bline" | field pairs)" \
  "$(echo "$bline" | field bridges_per_particle)" "${b[*]}" "${bc[*]}"
printf '%-30s %9.3f %9.3f %10s %9s   %s / %s\n' "modmd lennard-jones rc 2.2" "$tl" "$cl" "$(echo "$lline" | field pairs)" \
  "-" "${l[*]}" "${lc[*]}"
if [ ${#m[@]} -gt 0 ]; then
  tm=$(med "${m[@]}"); cm=$(med "${mc[@]}")
  printf '%-30s %9.3f %9.3f %10s %9s   %s / %s\n' "LAMMPS gran/hooke/history" "$tm" "$cm" "$mneigh" "-" "${m[*]}" "${mc[*]}"
fi
printf '(pairs: modmd list radius 2.5 = 2.2 + skin 0.3, at the last step; LAMMPS "Total # of neighbors", radius 2 + 0.3)\n'
printf 'ratio bridge / LJ:      wall %.3f  cpu %.3f   (target <= 1.2; medians)\n' "$(echo "$tb / $tl" | bc -l)" "$(echo "$cb / $cl" | bc -l)"
printf 'ratio bridge / LJ per repeat (each pair back to back): median %.3f  (%s)\n' "$(med "${q[@]}")" "$(printf '%.3f ' "${q[@]}")"
if [ ${#m[@]} -gt 0 ]; then
  printf 'ratio bridge / LAMMPS:  wall %.3f  cpu %.3f   (target <= 1)\n' "$(echo "$tb / $tm" | bc -l)" "$(echo "$cb / $cm" | bc -l)"
else
  echo "LAMMPS (lmp) not installed: apt-get install lammps for the last ratio"
fi
