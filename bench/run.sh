#!/usr/bin/env bash
# The benchmark suite (docs/performance.md): one table of modmd against LAMMPS, measured in
# the same run. Machines here are noisy: every figure is a median of REPEATS runs, and the
# ratios (computed within the run) are what to compare.
#
#   bench/run.sh [BUILD_DIR] [REPEATS] [--min-n N] [--max-n N] [--no-inlj] [--no-granular]
#
#   (--min-n / --max-n: only the LJ sizes within; --no-inlj, --no-granular: without those rows.
#   E.g. more repeats of the largest size alone: --min-n 5000000 --no-inlj --no-granular)
#
# Rows:
#   in.lj          32000 atoms, 500 steps (bench/lj): modmd 1 thread vs LAMMPS serial, and
#                  modmd 2 threads vs LAMMPS `mpirun -np 2` (where mpirun works), all four
#                  back to back in every repeat; the efficiency also per repeat, and also
#                  against the 1-thread run pinned to each processor (taskset; the mean of both);
#                  and 2 threads with `[run] balance = "measured"` beside the default split
#   on-demand      the same run without any analyzer, thermo every 100 and thermo every step:
#                  an unsampled step costs the same as in a run that samples nothing
#   lj N=...       LJ at 1.4e3 ... 1e7 atoms (fcc, rho 0.8442, T 1.44; from lattice order, with
#                  the cell list's default re-sorting into pencils), every size the same number
#                  of steps (--scaling-steps, default 100: the same melting and rebuild schedule
#                  per atom) and compared with in.lj's 32000 atoms over the same steps, run right
#                  before each run of the size (paired against the host's slow phases, +20 - 40 %
#                  at any size; the size's time against the median of all references is printed
#                  too; from 5e5 atoms on, the run is also stopped every 3 s for a reference,
#                  so that its references sample the host over the same minutes: matched_run):
#                  time per atom-step and peak memory; LAMMPS at the
#                  same size up to --lammps-max-n (default 1e6)
#                  (every size REPEATS runs, 10^7 too: one run of it is ~4 min)
#   granular       bench/granular/run.sh: capillary bridges vs LJ on the same list vs LAMMPS
#                  (in.lj and granular: REPEATS + 4 runs, like the sizes below 20000 atoms)
# atom-steps/s = atoms x steps / step-loop wall time; memory = peak resident set / atoms.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=$(cd "${1:-$here/../build}" && pwd)
reps=${2:-3}
shift $(( $# >= 2 ? 2 : $# )) || true
min_n=0
max_n=11000000
inlj=1
lammps_max_n=1100000
granular=1
scaling_steps=100
while [ $# -gt 0 ]; do
  case $1 in
    --scaling-steps) scaling_steps=$2; shift 2 ;;
    --min-n) min_n=$2; shift 2 ;;
    --max-n) max_n=$2; shift 2 ;;
    --no-inlj) inlj=0; shift ;;
    --lammps-max-n) lammps_max_n=$2; shift 2 ;;
    --no-granular) granular=0; shift ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
modmd=$build/bin/modmd
[ -x "$modmd" ] || { echo "no $modmd: build first (scripts/build.sh)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
med() { printf '%s\n' "$@" | median; }
have_lmp=0; command -v lmp >/dev/null && have_lmp=1
have_mpi=0
if [ $have_lmp = 1 ] && command -v mpirun >/dev/null &&
   mpirun -np 2 --oversubscribe lmp -h >/dev/null 2>&1; then have_mpi=1; fi

# modmd_lj NAME THREADS ARGS...: the LJ scene under /usr/bin/time, into $work/NAME.h5, its
# summary in $work/NAME.out and its peak memory in $work/NAME.time
# (PIN=CPU: the run pinned to that processor with taskset)
modmd_lj() {
  local name=$1 t=$2; shift 2
  local pin=(); [ -n "${PIN:-}" ] && pin=(taskset -c "$PIN")
  OMP_NUM_THREADS=$t "${pin[@]}" /usr/bin/time -f "rss %M" -o "$work/$name.time" \
    "$modmd" run "$here/lj/lj.toml" --overwrite -o "$work/$name.h5" --set run.threads="$t" "$@" > "$work/$name.out"
}
# modmd_run THREADS ARGS...: prints "seconds peak_kb" (step-loop wall time, peak RSS)
modmd_run() {
  modmd_lj lj "$@"
  echo "$(sed -n 's/.* in \([0-9.]*\) s .*/\1/p' "$work/lj.out") $(sed -n 's/rss //p' "$work/lj.time")"
}
# lammps_run NP CELLS STEPS: prints "loop_seconds peak_kb"
lammps_run() {
  local np=$1 c=$2 steps=$3
  sed -e "s/block 0 20 0 20 0 20/block 0 $c 0 $c 0 $c/" -e "s/^run 500/run $steps/" "$here/lj/in.lj" > "$work/in.lj"
  if [ "$np" = 1 ]; then
    OMP_NUM_THREADS=1 /usr/bin/time -f "rss %M" -o "$work/ltime.txt" lmp -in "$work/in.lj" -log none -echo none > "$work/lout.txt"
  else
    OMP_NUM_THREADS=1 /usr/bin/time -f "rss %M" -o "$work/ltime.txt" mpirun -np "$np" lmp -in "$work/in.lj" -log none -echo none > "$work/lout.txt"
  fi
  echo "$(sed -n 's/^Loop time of \([0-9.e+-]*\) .*/\1/p' "$work/lout.txt") $(sed -n 's/rss //p' "$work/ltime.txt")"
}
rate() { echo "$1 * $2 / $3" | bc -l; }  # atoms steps seconds -> atom-steps/s

load=$(cut -d' ' -f1 /proc/loadavg)
echo "machine: $(nproc) cores, load average $load at the start$(awk -v l="$load" 'BEGIN { if (l > 0.5) print " (other jobs are running: the 2-thread and 2-rank rows need idle cores)" }')"
printf '%-34s %10s %12s %9s %12s %10s %8s\n' "case" "atoms" "atom-steps/s" "ns/at-st" "bytes/atom" "LAMMPS a-s/s" "ratio"
row() {  # name atoms steps seconds rss_kb [lammps_seconds]
  local name=$1 n=$2 s=$3 t=$4 kb=$5 lt=${6:-}
  local r; r=$(rate "$n" "$s" "$t")
  if [ -n "$lt" ]; then
    printf '%-34s %10d %12.4g %9.1f %12.0f %10.4g %8.3f\n' "$name" "$n" "$r" "$(echo "1000000000 * $t / ($n * $s)" | bc -l)" \
      "$(echo "1024 * $kb / $n" | bc -l)" "$(rate "$n" "$s" "$lt")" "$(echo "$t / $lt" | bc -l)"
  else
    printf '%-34s %10d %12.4g %9.1f %12.0f %10s %8s\n' "$name" "$n" "$r" "$(echo "1000000000 * $t / ($n * $s)" | bc -l)" \
      "$(echo "1024 * $kb / $n" | bc -l)" "-" "-"
  fi
}

if [ $inlj = 1 ]; then  # (--no-inlj: without the in.lj and on-demand rows)
  # ---- in.lj, 1 and 2 threads ----
  # One repeat = modmd 1 thread, modmd 2 threads, LAMMPS serial, LAMMPS -np 2, back to back (the
  # two modmd runs next to each other, ~3 s, so that a repeat's ratio sees one phase of the host
  # more often; odd repeats run the 2-thread one first); the 2-thread efficiency is printed from
  # the medians and as the median of the per-repeat ratios (the host's slow phases change within
  # seconds: neither estimator is safe alone).
  # Each repeat also runs the 1-thread case pinned to each of the two processors (before and
  # after the pair, so that they bracket it): the cores of a shared virtual machine are often
  # unequal, which one is slower changing within minutes, and an unpinned 1-thread run lands on
  # either. The efficiency against the mean of the two pinned times (the
  # time of one average core) is printed beside the one against the unpinned run.
  # (REPEATS + 4 repeats: one takes ~30 s, and the host's noise is of the order of the effect)
  # Each repeat also runs 2 threads with `[run] balance = "measured"` (the rows'
  # split follows the threads' speeds; reproducible only up to the summation order), next to the
  # default 2-thread run, and its efficiency is printed against the same 1-thread runs.
  m1=(); k1=(); l1=(); m2=(); k2=(); l2=(); eff=(); p0=(); p1=(); effp=(); m2m=(); effm=(); effpm=()
  ncpu=$(nproc)
  for r in $(seq $((reps + 4))); do
    c0=""; c1=""
    if [ $((r % 2)) = 0 ]; then
      [ "$ncpu" -ge 2 ] && read -r c0 _ <<<"$(PIN=0 modmd_run 1)"
      read -r a kb1 <<<"$(modmd_run 1)"; read -r b kb2 <<<"$(modmd_run 2)"
      read -r bm _ <<<"$(modmd_run 2 --set run.balance=measured)"
      [ "$ncpu" -ge 2 ] && read -r c1 _ <<<"$(PIN=1 modmd_run 1)"
    else
      [ "$ncpu" -ge 2 ] && read -r c1 _ <<<"$(PIN=1 modmd_run 1)"
      read -r bm _ <<<"$(modmd_run 2 --set run.balance=measured)"
      read -r b kb2 <<<"$(modmd_run 2)"; read -r a kb1 <<<"$(modmd_run 1)"
      [ "$ncpu" -ge 2 ] && read -r c0 _ <<<"$(PIN=0 modmd_run 1)"
    fi
    m1+=("$a"); k1+=("$kb1"); m2+=("$b"); k2+=("$kb2"); m2m+=("$bm")
    effm+=("$(echo "50 * $a / $bm" | bc -l)")
    if [ -n "$c0" ]; then
      p0+=("$c0"); p1+=("$c1")
      effp+=("$(echo "25 * ($c0 + $c1) / $b" | bc -l)"); effpm+=("$(echo "25 * ($c0 + $c1) / $bm" | bc -l)")
    fi
    [ $have_lmp = 1 ] && { read -r t kb <<<"$(lammps_run 1 20 500)"; l1+=("$t"); }
    [ $have_mpi = 1 ] && { read -r t kb <<<"$(lammps_run 2 20 500)"; l2+=("$t"); }
    eff+=("$(echo "50 * $a / $b" | bc -l)")
  done
  lt=""; [ ${#l1[@]} -gt 0 ] && lt=$(med "${l1[@]}")
  row "in.lj, 1 thread$([ -n "$lt" ] && echo " vs LAMMPS serial")" 32000 500 "$(med "${m1[@]}")" "$(med "${k1[@]}")" "$lt"
  echo "  runs: modmd ${m1[*]}  LAMMPS ${l1[*]:-}" >&2
  lt=""; [ ${#l2[@]} -gt 0 ] && lt=$(med "${l2[@]}")
  row "in.lj, 2 threads$([ -n "$lt" ] && echo " vs LAMMPS -np 2")" 32000 500 "$(med "${m2[@]}")" "$(med "${k2[@]}")" "$lt"
  echo "  runs: modmd ${m2[*]}  LAMMPS ${l2[*]:-}" >&2
  t1=$(med "${m1[@]}"); t2=$(med "${m2[@]}")
  # One efficiency line: label, speed-up, what comes before and after the efficiency inside the
  # brackets ("" or "...; "), the efficiency from the medians (%), then the per-repeat ones (%).
  eff_line() {
    local label=$1 speedup=$2 before=$3 after=$4 from_medians=$5; shift 5
    printf '%-34s %.3f (%sparallel efficiency: %.0f %% from the medians, %.0f %% median of the repeats %s%s)\n' \
      "$label" "$speedup" "$before" "$from_medians" "$(med "$@")" "$(printf '%.0f ' "$@")" "$after"
  }
  eff_line "speed-up 2 threads / 1 thread" "$(echo "$t1 / $t2" | bc -l)" "" "" "$(echo "50 * $t1 / $t2" | bc -l)" "${eff[@]}"
  if [ ${#p0[@]} -gt 0 ]; then
    q0=$(med "${p0[@]}"); q1=$(med "${p1[@]}")
    echo "  runs: pinned to cpu 0 ${p0[*]}  to cpu 1 ${p1[*]}" >&2
    eff_line "speed-up 2 threads / 1 pinned core" "$(echo "($q0 + $q1) / (2 * $t2)" | bc -l)" "" \
      "; cpu 1 / cpu 0 $(printf '%.3f' "$(echo "$q1 / $q0" | bc -l)")" "$(echo "25 * ($q0 + $q1) / $t2" | bc -l)" "${effp[@]}"
  fi
  t2m=$(med "${m2m[@]}")
  echo "  runs: modmd 2 threads, balance = measured ${m2m[*]}" >&2
  eff_line "2 threads, balance = measured" "$t2m" \
    "vs LAMMPS -np 2: $([ -n "$lt" ] && printf '%.3f' "$(echo "$t2m / $lt" | bc -l)" || echo "-"); " "" \
    "$(echo "50 * $t1 / $t2m" | bc -l)" "${effm[@]}"
  if [ ${#p0[@]} -gt 0 ]; then
    eff_line "  ... / 1 pinned core" "$(echo "($q0 + $q1) / (2 * $t2m)" | bc -l)" "" "" \
      "$(echo "25 * ($q0 + $q1) / $t2m" | bc -l)" "${effpm[@]}"
  fi

  # ---- compute on demand ----
  a=(); b=(); c=()
  for r in $(seq "$reps"); do
    a+=("$(modmd_run 1 --set analyzer.every=1000000 | cut -d' ' -f1)")  # samples step 0 only
    b+=("$(modmd_run 1 | cut -d' ' -f1)")
    c+=("$(modmd_run 1 --set analyzer.every=1 | cut -d' ' -f1)")
  done
  ta=$(med "${a[@]}"); tb=$(med "${b[@]}"); tc=$(med "${c[@]}")
  printf '%-34s none %.3f s, every 100: %.3f s, every step: %.3f s -> unsampled steps %+.1f %%, sampling every step %+.1f %%\n' \
    "on-demand energy/virial (in.lj)" "$ta" "$tb" "$tc" "$(echo "100 * ($tb - $ta) / $ta" | bc -l)" \
    "$(echo "100 * ($tc - $ta) / $ta" | bc -l)"
fi

# ---- LJ from 10^3 to 10^7 atoms ----
# Every size runs the same steps from the same kind of start (fcc melting at T = 1.44), so the
# rebuilds per atom-step are the same; the reference is in.lj (32000 atoms) over those steps,
# run right before every run of a size (0.7 s): a size's ratio is the median of the per-repeat
# ratios, and its median time against the median of all references is printed as well.
steps=$scaling_steps
ref() { modmd_run 1 --set run.steps=$steps --set analyzer.every=1000000 | cut -d' ' -f1; }
# matched_run ARGS...: a 1-thread run of the size, stopped (SIGSTOP) every $pause_every s of its
# own time while a reference (in.lj, the same steps) runs, then continued. The references so
# sample the host's phases over the same minutes as the run itself, instead of one moment
# before it. The run's step loop (modmd --step-times) minus the pauses in it is its time; the
# references taken within the loop give the reference time as a harmonic mean (the run's time
# is total work over its mean rate, so the references' rates are averaged).
# Prints "loop_seconds peak_kb reference_seconds references".
pause_every=3
matched_run() {
  modmd_lj big 1 --step-times "$work/steps.txt" "$@" &
  local tp=$! pid="" a b t k
  # (the modmd process itself, not the subshell or /usr/bin/time around it)
  while [ -z "$pid" ] && kill -0 "$tp" 2>/dev/null; do pid=$(pgrep -n -f "^$modmd run .*$work/big.h5" || true); sleep 0.05; done
  : > "$work/pauses.txt"
  while [ -n "$pid" ]; do
    for k in $(seq $((pause_every * 10))); do kill -0 "$pid" 2>/dev/null || break 2; sleep 0.1; done
    kill -STOP "$pid" 2>/dev/null || break
    a=$(date +%s.%N); t=$(ref); b=$(date +%s.%N)
    kill -CONT "$pid"
    echo "$a $b $t" >> "$work/pauses.txt"
  done
  wait "$tp"
  awk -v kb="$(sed -n 's/rss //p' "$work/big.time")" '
    FNR == NR { if ($1 !~ /^#/) { if (s == "") s = $2; e = $2 } next }
    { a[++m] = $1; b[m] = $2; t[m] = $3 }
    END { p = 0; n = 0; inv = 0
          for (k = 1; k <= m; ++k) {
            lo = a[k] > s ? a[k] : s; hi = b[k] < e ? b[k] : e; if (hi > lo) p += hi - lo
            if (a[k] >= s && b[k] <= e) { n++; inv += 1 / t[k] } }
          printf "%.6f %s %.6f %d\n", e - s - p, kb, n ? n / inv : 0, n }' "$work/steps.txt" "$work/pauses.txt"
}
allref=(); sn=(); st=()
for c in 7 14 29 63 136; do
  n=$((4 * c * c * c))
  [ "$n" -le "$max_n" ] && [ "$n" -ge "$min_n" ] || continue
  m=(); mk=(); l=(); q=(); rr=(); qm=(); nm=()
  nrep=$reps; [ "$n" -lt 20000 ] && nrep=$((reps + 4))
  for r in $(seq "$nrep"); do
    t0=$(ref); rr+=("$t0"); allref+=("$t0")
    size=(--set "init.0.cells=[$c,$c,$c]" --set run.steps=$steps --set analyzer.every=1000000)
    if [ "$n" -ge 500000 ]; then  # runs of 20 s and more: references while it pauses as well
      read -r t kb tm nr <<<"$(matched_run "${size[@]}")"
      [ "$nr" -gt 0 ] && qm+=("$(echo "$t * 32000 / ($tm * $n)" | bc -l)") && nm+=("$nr")
    else
      read -r t kb <<<"$(modmd_run 1 "${size[@]}")"
    fi
    m+=("$t"); mk+=("$kb")
    q+=("$(echo "$t * 32000 / ($t0 * $n)" | bc -l)")
    if [ $have_lmp = 1 ] && [ "$n" -le "$lammps_max_n" ]; then
      read -r t kb <<<"$(lammps_run 1 "$c" "$steps")"; l+=("$t")
    fi
  done
  lt=""; [ ${#l[@]} -gt 0 ] && lt=$(med "${l[@]}")
  tm=$(med "${m[@]}")
  row "lj N=$n, $steps steps" "$n" "$steps" "$tm" "$(med "${mk[@]}")" "$lt"
  printf '  time per atom-step / in.lj value (same steps, paired): %.3f  (repeats %s; references %s s)\n' \
    "$(med "${q[@]}")" "$(printf '%.3f ' "${q[@]}")" "${rr[*]}"
  [ ${#qm[@]} -gt 0 ] && printf '  time per atom-step / in.lj value (references while it paused, every %d s): %.3f  (repeats %s; references per repeat %s)\n' \
    "$pause_every" "$(med "${qm[@]}")" "$(printf '%.3f ' "${qm[@]}")" "${nm[*]}"
  sn+=("$n"); st+=("$tm")
done
if [ ${#allref[@]} -gt 0 ]; then
  per32=$(echo "$(med "${allref[@]}") / (32000 * $steps)" | bc -l)
  printf '%-34s %.4g s per atom-step (in.lj, %d steps, median of all %d references)\n' \
    "scaling reference" "$per32" "$steps" ${#allref[@]}
  # the other estimator: each size's median time against the median of every reference
  for k in "${!sn[@]}"; do
    printf '  N=%s: time per atom-step / median reference %.3f\n' "${sn[$k]}" \
      "$(echo "${st[$k]} / (${sn[$k]} * $steps) / $per32" | bc -l)"
  done
fi

# ---- granular ----
if [ $granular = 1 ]; then
  if [ -x "$build/bin/bench_granular" ]; then
    echo "granular (bench/granular/run.sh, 32000 grains):"
    "$here/granular/run.sh" "$build" $((reps + 4)) | sed -n '/^code/,$p' | sed 's/^/  /'
  else
    echo "granular: no $build/bin/bench_granular (build the target bench_granular)"
  fi
fi
