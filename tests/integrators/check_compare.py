#!/usr/bin/env python3
"""Whole-program checks of `modmd compare integrators` (docs/integrators.md).

  check_compare.py MODMD EXAMPLES_DIR WORKDIR orders|stability|lj [lj options]

orders:    observed orders (slopes of log error vs log dt) on the oscillator and on Kepler, against
           the exact solutions: Euler and symplectic Euler 1 +- 0.1, velocity Verlet and leapfrog
           2 +- 0.1, RK4 and the 4th-order compositions 4 +- 0.3; the CSV has exactly the columns
           docs/integrators.md lists; the plot is a PNG.
stability: dt_max from --stability on the oscillator within one growth step of the theoretical
           limits (omega dt < 2 for VV, leapfrog, symplectic Euler; 2.828 for RK4; the computed
           limits of the compositions); Euler has no limit, its dt_max is where
           (1 + omega^2 dt^2)^n exceeds the threshold.
lj:        on a Lennard-Jones liquid the gsl-ode reference's own error estimate is far (x100) below
           every error it judges.
"""
import csv, math, os, re, subprocess, sys

modmd, examples, work, what = sys.argv[1:5]
extra = sys.argv[5:]
os.makedirs(work, exist_ok=True)
failures = []


def check(cond, msg):
    print(("ok   " if cond else "FAIL ") + msg)
    if not cond:
        failures.append(msg)


def compare(scene, *opts):
    cmd = [modmd, "compare", "integrators", os.path.join(examples, scene), "--repeat", "1", *opts]
    r = subprocess.run(cmd, capture_output=True, text=True)
    print(" ".join(cmd))
    print(r.stdout, r.stderr)
    if r.returncode != 0:
        sys.exit("compare failed with status %d" % r.returncode)
    return r.stdout


def orders(out):
    return {m.group(1): float(m.group(2)) for m in re.finditer(r"^order (\S+)\s+([-0-9.e+]+)$", out, re.M)}


def slope(rows):
    lx = [math.log(float(r["dt"])) for r in rows]
    ly = [math.log(float(r["pos_error"])) for r in rows]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx)


COLUMNS = ["integrator", "dt", "steps", "force_evals", "wall_s", "pos_error", "energy_error", "drift_rate"]
EXPECT = {"euler": (1, 0.1), "symplectic-euler": (1, 0.1), "velocity-verlet": (2, 0.1), "leapfrog": (2, 0.1),
          "rk4": (4, 0.3), "yoshida4": (4, 0.3), "forest-ruth": (4, 0.3), "omelyan4": (4, 0.3)}
EVALS = {"euler": 1, "symplectic-euler": 1, "velocity-verlet": 1, "leapfrog": 2, "rk4": 4, "yoshida4": 3,
         "forest-ruth": 4, "omelyan4": 4}

if what == "orders":
    P = 2 * math.pi
    cases = [  # scene, time, dt list, integrators: dt ranges in the asymptotic regime, above round-off
        ("harmonic-oscillator.toml", 10.0, [0.02, 0.01, 0.005, 0.0025], ["euler", "symplectic-euler"]),
        ("harmonic-oscillator.toml", 10.0, [0.1, 0.05, 0.025, 0.0125],
         ["velocity-verlet", "leapfrog", "rk4", "yoshida4", "forest-ruth", "omelyan4"]),
        ("kepler.toml", P / 10, [P / 1e4, P / 2e4, P / 4e4], ["euler", "symplectic-euler"]),
        ("kepler.toml", 2 * P, [P / 1000, P / 2000, P / 4000],
         ["velocity-verlet", "leapfrog", "rk4", "yoshida4", "forest-ruth", "omelyan4"]),
    ]
    for i, (scene, T, dts, names) in enumerate(cases):
        out_csv = os.path.join(work, "orders%d.csv" % i)
        png = os.path.join(work, "orders%d.png" % i)
        out = compare(scene, "--time", repr(T), "--dt", ",".join(repr(d) for d in dts),
                      "--integrators", ",".join(names), "--csv", out_csv, "--plot", png)
        check("reference: exact" in out, "%s: the exact solution is the reference" % scene)
        with open(out_csv) as f:
            header = f.readline().strip().split(",")
        check(header == COLUMNS, "%s: CSV columns %s" % (scene, header))
        rows = list(csv.DictReader(open(out_csv)))
        check(len(rows) == len(dts) * len(names), "%s: one row per integrator and dt" % scene)
        with open(png, "rb") as f:
            check(f.read(8) == b"\x89PNG\r\n\x1a\n", "%s: the plot is a PNG" % scene)
        got = orders(out)
        for n in names:
            p, tol = EXPECT[n]
            rs = [r for r in rows if r["integrator"] == n]
            s = slope(rs)
            check(abs(s - p) <= tol, "%s: %s observed order %.3f (expected %g +- %g)" % (scene, n, s, p, tol))
            check(abs(got[n] - s) < 1e-3, "%s: %s order printed %.3f" % (scene, n, got[n]))
            for r in rs:
                st = int(r["steps"])
                check(int(r["force_evals"]) == 1 + EVALS[n] * st,
                      "%s: %s dt=%s: %s force evaluations for %d steps" % (scene, n, r["dt"], r["force_evals"], st))
elif what == "stability":
    growth = 1.05
    out = compare("harmonic-oscillator.toml", "--stability", "--dt", "0.05", "--growth", str(growth),
                  "--integrators", "euler,symplectic-euler,velocity-verlet,leapfrog,rk4,yoshida4,forest-ruth,omelyan4")
    rows = {}
    for line in out.splitlines():
        f = line.split()
        if len(f) >= 5 and f[0] in EXPECT:
            rows[f[0]] = f
    theory = {"symplectic-euler": 2.0, "velocity-verlet": 2.0, "leapfrog": 2.0, "rk4": 2 * math.sqrt(2)}
    for n, f in rows.items():
        wdt = float(f[2])  # omega = 1
        if n == "euler":
            check(f[3] == "none", "euler: no theoretical limit")
            # (1 + z^2)^2000 = 1 + threshold: where 2000 steps exceed the energy threshold 1e6
            z = math.sqrt(math.exp(math.log(1e6 + 1) / 2000) - 1)
            check(wdt <= z < wdt * growth, "euler: dt_max %.5f, (1+z^2)^n reaches 1e6 at z = %.5f" % (wdt, z))
            continue
        lim = float(f[3])
        if n in theory:
            check(abs(lim - theory[n]) < 1e-3, "%s: theoretical limit %.4f (textbook %.4f)" % (n, lim, theory[n]))
        check(wdt <= lim < wdt * growth, "%s: omega dt_max %.4f within one growth step below the limit %.4f" % (n, wdt, lim))
    check(len(rows) == 8, "all eight integrators reported")
elif what == "lj":
    out_csv = os.path.join(work, "lj.csv")
    out = compare("lj-integrators.toml", "--csv", out_csv, *extra)
    m = re.search(r"its error estimate \(distance to the run at tolerance [0-9.e+-]+\): ([0-9.e+-]+)", out)
    check(m is not None, "the reference reports its own error estimate")
    est = float(m.group(1))
    rows = list(csv.DictReader(open(out_csv)))
    worst = min(float(r["pos_error"]) for r in rows)
    check(est * 100 < worst, "reference error estimate %.3e is < 1/100 of the smallest error judged %.3e" % (est, worst))
else:
    sys.exit("unknown check " + what)

if failures:
    sys.exit("%d check(s) failed" % len(failures))
print("all checks passed")
