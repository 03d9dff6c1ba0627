#!/usr/bin/env bash
# Instructions per atom-step by function (valgrind's callgrind), the instruction-count profile
# of docs/performance.md:
#
#   bench/callgrind.sh [BUILD_DIR] [STEPS] [TOP]
#
# in.lj (bench/lj/lj.toml: 32000 atoms, OMP_NUM_THREADS=1) runs STEPS + 1 steps (default 50 + 1) and 1
# step under callgrind; the difference of the two (setup and the step-0 build cancel), over
# STEPS x 32000, is printed for the whole program and for the TOP (default 12) functions.
# Instruction counts do not depend on the host's load, so two builds can be compared on a busy
# machine. valgrind emulates a processor without AVX-512: modmd's dispatch takes the portable
# kernels under it (MODMD_NO_AVX512=1 is set as well), so these are the portable path's counts.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=$(cd "${1:-$here/../build}" && pwd)
steps=${2:-50}
top=${3:-12}
modmd=$build/bin/modmd
[ -x "$modmd" ] || { echo "no $modmd: build first (scripts/build.sh)" >&2; exit 2; }
command -v valgrind >/dev/null && command -v callgrind_annotate >/dev/null ||
  { echo "needs valgrind (Debian: apt-get install valgrind)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for s in 1 $((steps + 1)); do
  MODMD_NO_AVX512=1 OMP_NUM_THREADS=1 valgrind --tool=callgrind --callgrind-out-file="$work/cg$s.out" \
    "$modmd" run "$here/lj/lj.toml" --overwrite -o "$work/cg$s.h5" --set run.steps=$s \
    --set analyzer.every=1000000 > "$work/cg$s.log" 2>&1 || { cat "$work/cg$s.log" >&2; exit 1; }
  # self cost per function: "N (p%)  file:function [object]" -> "N<TAB>function"
  callgrind_annotate --threshold=100 "$work/cg$s.out" | awk '
    /PROGRAM TOTALS/ { gsub(",", "", $1); print $1 "\tTOTAL"; next }
    $2 ~ /^\(/ && $1 ~ /^[0-9,]+$/ {
      n = $1; gsub(",", "", n); f = $0
      sub(/^[^)]*\)[ \t]+/, "", f); sub(/^[^:]*:/, "", f); sub(/ \[[^]]*\]$/, "", f)
      gsub(/\(anonymous namespace\)::/, "", f); sub(/\(.*/, "", f)
      print n "\t" f }' > "$work/f$s.txt"
done
builds=$(sed -n 's/.* \([0-9]*\) neighbour-list builds.*/\1/p' "$work/cg$((steps + 1)).log")
echo "in.lj, 32000 atoms, 1 thread, portable kernels: instructions per atom-step over $steps steps ($((builds - 1)) list builds)"
awk -F'\t' -v per=$((steps * 32000)) -v top="$top" '
  FNR == NR { a[$2] += $1; next } { b[$2] += $1 }
  END { for (k in b) d[k] = (b[k] - a[k]) / per
        printf "%10.0f  total\n", d["TOTAL"]; delete d["TOTAL"]
        for (i = 0; i < top; ++i) { best = ""; for (k in d) if (best == "" || d[k] > d[best]) best = k
                                    if (best == "") break; printf "%10.1f  %s\n", d[best], best; delete d[best] } }' \
  "$work/f1.txt" "$work/f$((steps + 1)).txt"
