#!/usr/bin/env bash
# bench/lj: modmd against LAMMPS on the in.lj workload, in the same run.
#   bench/lj/run.sh [BUILD_DIR] [REPEATS]
# Prints the median wall time of the step loop (modmd) and of the LAMMPS "Loop time", seconds per
# atom-step, and the ratio modmd / LAMMPS; and the saving of compute-on-demand (thermo every
# step vs every 100 steps). Medians of REPEATS runs (default 3): machines here are noisy.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=$(cd "${1:-$here/../../build}" && pwd)
reps=${2:-3}
modmd=$build/bin/modmd
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
export OMP_NUM_THREADS=1
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
modmd_time() {  # the step-loop seconds modmd reports
  "$modmd" run "$here/lj.toml" --overwrite -o "$work/lj.h5" "$@" | sed -n 's/.* in \([0-9.]*\) s .*/\1/p'
}
atom_steps=$((32000 * 500))
m100=(); m1=(); l=()
for r in $(seq "$reps"); do
  m100+=("$(modmd_time)")
  m1+=("$(modmd_time --set analyzer.every=1)")
  if command -v lmp >/dev/null; then
    l+=("$(lmp -in "$here/in.lj" -log none -echo none | sed -n 's/^Loop time of \([0-9.e+-]*\) .*/\1/p')")
  fi
done
t100=$(printf '%s\n' "${m100[@]}" | median)
t1=$(printf '%s\n' "${m1[@]}" | median)
printf 'modmd  in.lj (thermo every 100): %s s  (%.3g s per atom-step)   runs: %s\n' "$t100" \
  "$(echo "$t100 / $atom_steps" | bc -l)" "${m100[*]}"
printf 'modmd  in.lj (thermo every 1):   %s s  -> compute-on-demand saves %.1f %%\n' "$t1" \
  "$(echo "100 * ($t1 - $t100) / $t1" | bc -l)"
if [ ${#l[@]} -gt 0 ]; then
  tl=$(printf '%s\n' "${l[@]}" | median)
  printf 'LAMMPS in.lj:                    %s s  (%.3g s per atom-step)   runs: %s\n' "$tl" \
    "$(echo "$tl / $atom_steps" | bc -l)" "${l[*]}"
  printf 'ratio modmd / LAMMPS (wall time of the step loop): %.3f\n' "$(echo "$t100 / $tl" | bc -l)"
else
  echo "LAMMPS (lmp) not installed: apt-get install lammps to print the ratio"
fi
