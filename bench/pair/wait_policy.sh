#!/usr/bin/env bash
# bench/pair/wait_policy.sh: OpenMP's wait policy on a machine that other work shares.
#   bench/pair/wait_policy.sh [BUILD_DIR] [REPEATS]
# capillary-bridge on the bench/granular packing (32000 grains), whole run (total_s of
# bench_granular), on 1 and 2 threads, with the program's own choice (modmd/wait_policy.hpp:
# passive on a busy machine, else the runtime's default) and with OMP_WAIT_POLICY=active
# (threads spin while they wait), first on an otherwise idle machine, then beside as many busy
# processes as there are cores (started a minute before, so that the load average shows them).
# Medians of REPEATS (default 3); ratios against the 1-thread run in the same condition.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
build=$(cd "${1:-$root/build}" && pwd)
reps=${2:-3}
runner=$build/bin/bench_granular
cache=$build/bench-granular
[ -s "$cache/pack.h5" ] || { echo "no $cache/pack.h5: run bench/pair/run.sh once first" >&2; exit 2; }
cd "$cache"
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
total() {  # THREADS [ENV...]: total seconds of one run
  local n=$1; shift
  env -u OMP_WAIT_POLICY -u GOMP_SPINCOUNT "$@" OMP_NUM_THREADS="$n" "$runner" "$root/bench/granular/bridge.toml" --warmup 1000 --set run.threads="$n" |
    sed -n 's/.* total_s \([^ ]*\).*/\1/p'
}
measure() {  # LABEL: the four rows of one condition
  local a1="" a2="" p2="" r
  for r in $(seq "$reps"); do
    a1="$a1 $(total 1)"
    p2="$p2 $(total 2)"
    a2="$a2 $(total 2 OMP_WAIT_POLICY=active)"
  done
  local m1 mp ma
  m1=$(printf '%s\n' $a1 | median); mp=$(printf '%s\n' $p2 | median); ma=$(printf '%s\n' $a2 | median)
  printf '%-28s 1 thread %7.3f s   2 threads, own choice %7.3f s (%.2fx)   2 threads, active %7.3f s (%.2fx)\n' \
    "$1" "$m1" "$mp" "$(echo "$mp / $m1" | bc -l)" "$ma" "$(echo "$ma / $m1" | bc -l)"
}
measure "idle machine"
busy=()
for _ in $(seq "$(nproc)"); do (while :; do :; done) & busy+=($!); done
trap 'kill "${busy[@]}" 2>/dev/null || true' EXIT
sleep 60  # the load average (a one-minute mean) catches up with the busy processes
measure "beside $(nproc) busy processes"
