#!/usr/bin/env bash
# bench/pair: the pair layer's forces against each other and against LAMMPS, in the same run.
#   bench/pair/run.sh [BUILD_DIR] [REPEATS] [--baseline OTHER_BUILD_DIR] [--no-granular]
# Rows (every figure a median of REPEATS runs, default 3; the runs of one repeat back to back):
#   in.lj (bench/lj/lj.toml, 32000 atoms, 500 steps): lennard-jones and the out-of-tree Morse
#     evaluator (examples/third-party-plugin, built here against this build's SDK; bench/pair/
#     morse.toml: the same cutoff and skin) on 1 and 2 threads; LAMMPS serial (and mpirun -np 2
#     where it runs). Step-loop wall time; Morse / LJ, LJ / LAMMPS, 2-thread efficiency t1 / 2 t2.
#   granular (bench/granular, 32000 grains at packing fraction 0.62, T = 0.5, steps 1001..3000):
#     capillary-bridge, hertz and willett-bridge on 1 and 2 threads: forces time per step
#     (RunSummary's force seconds), the ratios to capillary-bridge, 2-thread efficiency;
#     capillary-bridge also with the list walked by rows (MODMD_PAIR_TRAVERSAL=rows) instead of
#     the layer's choice for these short rows (by entries).
#   --baseline: the same rows for lennard-jones and capillary-bridge with another build (e.g. the
#     commit before a change), run right after each run of this build, and their ratio.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
build=$(cd "${1:-$root/build}" && pwd)
reps=${2:-3}
shift $(( $# >= 2 ? 2 : $# )) || true
base=""
granular=1
while [ $# -gt 0 ]; do
  case $1 in
    --baseline) base=$(cd "$2" && pwd); shift 2 ;;
    --no-granular) granular=0; shift ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
modmd=$build/bin/modmd
runner=$build/bin/bench_granular
[ -x "$modmd" ] && [ -x "$runner" ] || { echo "no $modmd or $runner: build first (scripts/build.sh)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
med() { printf '%s\n' "$@" | median; }
div() { echo "$1 / $2" | bc -l; }
field() { sed -n "s/\(^\|.* \)$1 \([^ ]*\).*/\2/p"; }

# ---- the out-of-tree Morse plugin, against this build's installed SDK ----------------------
echo "building examples/third-party-plugin against $build (installed into a scratch prefix)"
cmake --install "$build" --prefix "$work/prefix" >/dev/null
cmake -S "$root/examples/third-party-plugin" -B "$work/plugin" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_BUILD_TYPE=Release -DCONSTANT_FORCE_BUILD_TESTS=OFF >/dev/null
cmake --build "$work/plugin" >/dev/null
cd "$work"

loop_time() {  # BIN SCENE THREADS: the step-loop seconds modmd reports
  OMP_NUM_THREADS=$3 MODMD_PLUGIN_PATH=$work/plugin "$1" run "$2" --overwrite -o "$work/x.h5" \
    --set run.threads="$3" 2>&1 | sed -n 's/^modmd: .* in \([0-9.]*\) s .*/\1/p'
}
declare -A t
add() { t[$1]="${t[$1]:-} $2"; }
lmp_loop() { sed -n 's/^Loop time of \([0-9.e+-]*\) .*/\1/p'; }
mpi=0
if command -v mpirun >/dev/null && mpirun -np 2 true >/dev/null 2>&1; then mpi=1; fi
for r in $(seq "$reps"); do
  for n in 1 2; do
    add "lj$n" "$(loop_time "$modmd" "$root/bench/lj/lj.toml" $n)"
    add "morse$n" "$(loop_time "$modmd" "$here/morse.toml" $n)"
    [ -n "$base" ] && add "base-lj$n" "$(loop_time "$base/bin/modmd" "$root/bench/lj/lj.toml" $n)"
  done
  if command -v lmp >/dev/null; then
    add lmp1 "$(OMP_NUM_THREADS=1 lmp -in "$root/bench/lj/in.lj" -log none -echo none | lmp_loop)"
    [ $mpi = 1 ] && add lmp2 "$(OMP_NUM_THREADS=1 mpirun -np 2 lmp -in "$root/bench/lj/in.lj" -log none -echo none | lmp_loop)"
  fi
done
m() { med ${t[$1]}; }
row() { printf '%-34s %9.3f   runs: %s\n' "$1" "$(m "$2")" "${t[$2]# }"; }
printf '\nin.lj, 32000 atoms, 500 steps: step-loop wall seconds, medians of %s\n' "$reps"
row "lennard-jones, 1 thread" lj1
row "lennard-jones, 2 threads" lj2
row "morse (out of tree), 1 thread" morse1
row "morse (out of tree), 2 threads" morse2
[ -n "$base" ] && row "lennard-jones, baseline, 1 thread" base-lj1 && row "lennard-jones, baseline, 2 threads" base-lj2
[ -n "${t[lmp1]:-}" ] && row "LAMMPS serial" lmp1
[ -n "${t[lmp2]:-}" ] && row "LAMMPS mpirun -np 2" lmp2
printf 'morse / lennard-jones:  1 thread %.3f   2 threads %.3f   (target <= 1.3)\n' \
  "$(div "$(m morse1)" "$(m lj1)")" "$(div "$(m morse2)" "$(m lj2)")"
printf '2-thread efficiency:    lennard-jones %.1f %%   morse %.1f %%   (target >= 90 %%)\n' \
  "$(echo "100 * $(m lj1) / (2 * $(m lj2))" | bc -l)" "$(echo "100 * $(m morse1) / (2 * $(m morse2))" | bc -l)"
[ -n "${t[lmp1]:-}" ] && printf 'lennard-jones / LAMMPS serial: %.3f (target <= 0.36)\n' "$(div "$(m lj1)" "$(m lmp1)")"
[ -n "${t[lmp2]:-}" ] && printf 'lennard-jones 2 threads / LAMMPS -np 2: %.3f\n' "$(div "$(m lj2)" "$(m lmp2)")"
[ -n "$base" ] && printf 'lennard-jones / baseline: 1 thread %.3f   2 threads %.3f\n' \
  "$(div "$(m lj1)" "$(m base-lj1)")" "$(div "$(m lj2)" "$(m base-lj2)")"
[ $granular = 1 ] || exit 0

# ---- granular -------------------------------------------------------------------------------
cache=$build/bench-granular
mkdir -p "$cache"
if [ ! -s "$cache/pack.h5" ]; then
  echo "making the packing (once): $cache/pack.h5"
  (cd "$cache" && OMP_NUM_THREADS=1 "$runner" "$root/bench/granular/pack.toml" >/dev/null)
fi
ln -sf "$cache/pack.h5" pack.h5
forces() {  # BIN SCENE THREADS: forces seconds per 1000 steps over the whole run
  local line
  line=$(OMP_NUM_THREADS=$3 "$1" "$2" --warmup 1000 --set run.threads="$3")
  echo "$(echo "$line" | field force_s) $(echo "$line" | field steps)" | awk '{printf "%.4f", 1000 * $1 / $2}'
}
for r in $(seq "$reps"); do
  for n in 1 2; do
    for f in bridge hertz willett; do add "$f$n" "$(forces "$runner" "$root/bench/granular/$f.toml" $n)"; done
    [ $n = 1 ] && add "bridge-rows1" "$(MODMD_PAIR_TRAVERSAL=rows forces "$runner" "$root/bench/granular/bridge.toml" 1)"
    [ -n "$base" ] && add "base-bridge$n" "$(forces "$base/bin/bench_granular" "$root/bench/granular/bridge.toml" $n)"
  done
done
printf '\ngranular, 32000 grains, packing fraction 0.62: forces seconds per 1000 steps, medians of %s\n' "$reps"
for f in bridge hertz willett; do
  for n in 1 2; do row "$f, $n thread(s)" "$f$n"; done
done
row "capillary-bridge by rows, 1 thread" bridge-rows1
printf 'capillary-bridge by entries / by rows: %.3f\n' "$(div "$(m bridge1)" "$(m bridge-rows1)")"
[ -n "$base" ] && row "capillary-bridge, baseline, 1 thread" base-bridge1 && row "capillary-bridge, baseline, 2 threads" base-bridge2
printf 'hertz / capillary-bridge %.3f   willett-bridge / capillary-bridge %.3f   (1 thread; target <= 1.2)\n' \
  "$(div "$(m hertz1)" "$(m bridge1)")" "$(div "$(m willett1)" "$(m bridge1)")"
printf '2-thread efficiency: capillary-bridge %.1f %%   hertz %.1f %%   willett-bridge %.1f %%\n' \
  "$(echo "100 * $(m bridge1) / (2 * $(m bridge2))" | bc -l)" "$(echo "100 * $(m hertz1) / (2 * $(m hertz2))" | bc -l)" \
  "$(echo "100 * $(m willett1) / (2 * $(m willett2))" | bc -l)"
[ -n "$base" ] && printf 'capillary-bridge / baseline: 1 thread %.3f   2 threads %.3f\n' \
  "$(div "$(m bridge1)" "$(m base-bridge1)")" "$(div "$(m bridge2)" "$(m base-bridge2)")"
exit 0
