#!/bin/sh
# Benchmark of the exact Minkowski functionals (one thread): Poisson points in a periodic box,
# 100 radii up to 99.9% coverage, N = 10^3 .. 10^5. Prints CPU and wall seconds, the ratio to
# the N log N growth from the smallest N and the fitted exponent of t ~ N^a (N log N over this range
# gives a ~ 1.1). The target: N = 4000 in 3D with 100 radii in at most 2 s.
# usage: bench/minkowski/run.sh [BUILD_DIR]   (default build-mink, then build)
set -e
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
build=${1:-}
if [ -z "$build" ]; then
  for b in "$root/build-mink" "$root/build"; do [ -x "$b/bin/bench_minkowski" ] && build=$b && break; done
fi
exe="$build/bin/bench_minkowski"
[ -x "$exe" ] || { echo "no bench_minkowski in $build (cmake --build <dir> --target bench_minkowski)"; exit 1; }
for D in 3 2; do
  echo "== D = $D"
  "$exe" $D 1000 2000 4000 8000 16000 32000 64000 100000 | tee /tmp/bench_minkowski_$D.txt
  /usr/bin/python3 - /tmp/bench_minkowski_$D.txt <<'PY'
import math, sys
rows = [l.split() for l in open(sys.argv[1]) if l.strip() and not l.startswith('#') and not l.lstrip().startswith('N')]
n = [float(r[0]) for r in rows]; t = [float(r[2]) for r in rows]
base = t[0] / (n[0] * math.log(n[0]))
print("      N   cpu_s   (t / N log N) / same at N=1000")
for a, b in zip(n, t):
    print(f"{int(a):7d} {b:7.3f}   {b / (a * math.log(a)) / base:6.3f}")
lx = [math.log(a) for a in n]; ly = [math.log(b) for b in t]
mx = sum(lx) / len(lx); my = sum(ly) / len(ly)
slope = sum((x - mx) * (y - my) for x, y in zip(lx, ly)) / sum((x - mx) ** 2 for x in lx)
nl = [math.log(a * math.log(a)) for a in n]; ml = sum(nl) / len(nl)
s2 = sum((x - ml) * (y - my) for x, y in zip(nl, ly)) / sum((x - ml) ** 2 for x in nl)
print(f"fitted exponent: t ~ N^{slope:.3f};  t ~ (N log N)^{s2:.3f}")
PY
done
