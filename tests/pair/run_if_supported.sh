#!/usr/bin/env bash
# run_if_supported.sh LEVEL PROGRAM...: runs PROGRAM if this processor runs x86-64 LEVEL, else
# exits 77 (ctest: skipped).
level=$1
shift
case $level in
  x86-64) ;;
  x86-64-v3) grep -qw avx2 /proc/cpuinfo && grep -qw fma /proc/cpuinfo || exit 77 ;;
  x86-64-v4) grep -qw avx512f /proc/cpuinfo && grep -qw avx512vl /proc/cpuinfo && grep -qw avx512bw /proc/cpuinfo \
               && grep -qw avx512dq /proc/cpuinfo || exit 77 ;;
  *) echo "unknown level $level" >&2; exit 2 ;;
esac
exec "$@"
