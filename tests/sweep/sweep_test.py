#!/usr/bin/python3
"""Tests of `modmd sweep` and `modmd fit` (docs/shear-transition.md).

  sweep_test.py expand  MODMD --scene S --work DIR   axes, ranges, zip, sub-sweeps, replicas, seeds (--dry-run)
  sweep_test.py workers MODMD ...   1 worker, 2 workers and two --index/--of shares give the same table
  sweep_test.py resume  MODMD ...   SIGKILL mid-way, re-run: finished runs not repeated, table complete
  sweep_test.py mpi     MODMD ... --mpirun M   mpirun -n 2 gives the table of 1 worker, runs on both ranks
  sweep_test.py fit     MODMD ...   threshold-power fit recovers x_c and gamma of synthetic data
  sweep_test.py fit-window MODMD ... --window: fit near the threshold recovers the law a full-range fit misses
"""
import argparse, csv, math, os, random, shutil, signal, subprocess, sys, time

ap = argparse.ArgumentParser()
ap.add_argument("what")
ap.add_argument("modmd")
ap.add_argument("--scene", required=True)
ap.add_argument("--work", required=True)
ap.add_argument("--mpirun", default="mpirun")
a = ap.parse_args()
shutil.rmtree(a.work, ignore_errors=True)
os.makedirs(a.work)
fails = []


def check(cond, msg):
    print(("ok   " if cond else "FAIL ") + msg)
    if not cond:
        fails.append(msg)


def table(path):
    with open(path) as f:
        return list(csv.DictReader(f))


# a small wet granular scene: 200 grains, 200 steps (about a second per run)
SMALL = f'''scene = "{a.scene}"
set = ["init.0.count=200", "run.steps=200", "output.trajectory_every=0"]
replicas = 2
seed = 11
[[axis]]
key = "force.1.f0"
name = "f0"
values = [0.1, 0.6]
[reduce]
window = 0.5
mean = ["granular_temperature", "bridges_per_particle"]
last = ["diffusion_msd_transverse", "diffusion_abs"]
'''


def write(name, text):
    p = os.path.join(a.work, name)
    with open(p, "w") as f:
        f.write(text)
    return p


def sweep(sweep_file, *extra, check_rc=True):
    cmd = [a.modmd, "sweep", sweep_file, "-q", *extra]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if check_rc and r.returncode != 0:
        print(r.stdout, r.stderr)
    return r


PHYS = ["f0", "replica", "seed", "granular_temperature", "granular_temperature_error", "bridges_per_particle",
        "bridges_per_particle_error", "diffusion_msd_transverse", "diffusion_abs", "status", "output"]


def same_tables(t1, t2, what):
    check(len(t1) == len(t2), f"{what}: {len(t1)} and {len(t2)} rows")
    diff = [(r1["run"], k, r1[k], r2[k]) for r1, r2 in zip(t1, t2) for k in PHYS if r1[k] != r2[k]]
    check(not diff, f"{what}: identical parameters, seeds and reductions" + (f" (first difference {diff[0]})" if diff else ""))


if a.what == "expand":
    p = write("expand.toml", f'''scene = "{a.scene}"
replicas = 2
seed = 100
[[axis]]
key = "force.0.model"
values = ["harmonic", "constant"]
[[subsweep]]
set = ["init.0.count=100"]
[[subsweep.axis]]
key = "force.1.f0"
range = "0.1:0.3:3"
[[subsweep]]
mode = "zip"
[[subsweep.axis]]
keys = ["force.1.f0", "run.steps"]
values = [[0.5, 10], [0.7, 20]]
''')
    r = subprocess.run([a.modmd, "sweep", p, "--dry-run"], capture_output=True, text=True)
    print(r.stdout, r.stderr)
    lines = [l for l in r.stdout.splitlines() if l.startswith("r")]
    # subsweep 0: 2 models x 3 f0 x 2 replicas = 12; subsweep 1 zipped: model (2) zipped with 2 tuples = 2 x 2 = 4
    check(r.returncode == 0, "dry run exits 0")
    check(len(lines) == 16, f"16 runs listed (got {len(lines)})")
    check(all("--set init.0.count=100" in l for l in lines[:12]), "sub-sweep set in its runs only")
    check(not any("init.0.count" in l for l in lines[12:]), "other sub-sweep without it")
    f0s = [l.split("force.1.f0=")[1].split()[0] for l in lines[:12]]
    check(f0s == ["0.1", "0.1", "0.2", "0.2", "0.3", "0.3"] * 2, f"range 0.1:0.3:3 expanded, last axis fastest: {f0s}")
    check([l.split("seed=")[1].split()[0] for l in lines[:2]] == ["100", "101"], "replica seeds 100, 101")
    z = [(l.split('force.0.model=')[1].split()[0], l.split("force.1.f0=")[1].split()[0], l.split("run.steps=")[1].split()[0])
         for l in lines[12:] if "seed=100" in l]
    check(z == [('"harmonic"', "0.5", "10"), ('"constant"', "0.7", "20")], f"zipped axes: {z}")
    bad = write("bad.toml", f'scene = "{a.scene}"\n[[axis]]\nkey = "force.1.f0"\nrange = "0.1:0.3"\n')
    r = subprocess.run([a.modmd, "sweep", bad, "--dry-run"], capture_output=True, text=True)
    check(r.returncode == 2 and "start:stop:count" in r.stderr, "a bad range is an input error (exit 2)")

elif a.what == "workers":
    p = write("small.toml", SMALL)
    t = time.time()
    r1 = sweep(p, "--workers", "1", "-o", os.path.join(a.work, "w1"))
    t1 = time.time() - t
    t = time.time()
    r2 = sweep(p, "--workers", "2", "-o", os.path.join(a.work, "w2"))
    t2 = time.time() - t
    check(r1.returncode == 0 and r2.returncode == 0, f"both sweeps exit 0 ({t1:.1f} s with 1 worker, {t2:.1f} s with 2)")
    T1, T2 = table(os.path.join(a.work, "w1", "small.csv")), table(os.path.join(a.work, "w2", "small.csv"))
    check(len(T1) == 4, f"4 rows (2 amplitudes x 2 replicas), got {len(T1)}")
    same_tables(T1, T2, "1 vs 2 workers")
    # shares as in a Slurm array, then the collecting pass runs nothing
    d3 = os.path.join(a.work, "shares")
    ra = sweep(p, "--index", "0", "--of", "2", "-o", d3)
    rb = sweep(p, "--index", "1", "--of", "2", "-o", d3)
    check(ra.returncode == 0 and rb.returncode == 0, "both shares exit 0")
    check(len(table(os.path.join(d3, "small.0-of-2.csv"))) == 2, "share 0 has 2 rows")
    rc = sweep(p, "-o", d3)
    check("0 to do" in rc.stderr and "4 resumed" in rc.stdout, "collecting pass repeats nothing: " + rc.stdout.strip())
    same_tables(T1, table(os.path.join(d3, "small.csv")), "1 worker vs two shares")
    # the numbers mean something: the shear fluidises, replicas differ
    for k in ("granular_temperature", "bridges_per_particle", "diffusion_msd_transverse"):
        check(all(math.isfinite(float(r[k])) for r in T1), f"{k} finite in every row")
    lo = [float(r["granular_temperature"]) for r in T1 if r["f0"] == "0.1"]
    hi = [float(r["granular_temperature"]) for r in T1 if r["f0"] == "0.6"]
    check(max(lo) < min(hi), f"T_gran grows with the shear: f0 = 0.1 {lo}, f0 = 0.6 {hi}")
    check(lo[0] != lo[1], "replicas have different seeds and different results")
    # the reduction is the block average over the last half of the run's series
    import h5py
    sys.path.insert(0, os.path.dirname(__file__))
    with h5py.File(os.path.join(a.work, "w1", T1[0]["output"]), "r") as f:
        check(int(f.attrs["complete"]) == 1, "run output complete = 1")
        v = f["observables/granular_temperature/value"][:]
        check(f["parameters/scene"][()].decode().find("seed = 11") >= 0, "seed 11 in the run's resolved scene")
        d = f["observables/diffusion_msd_transverse/value"][-1]
    n = len(v)
    m = v[n - math.ceil(0.5 * n):].mean()
    check(abs(m - float(T1[0]["granular_temperature"])) <= 1e-9 * abs(m), f"mean over the last half {m:.6g} = table {T1[0]['granular_temperature']}")
    check(abs(d - float(T1[0]["diffusion_msd_transverse"])) <= 1e-9 * abs(d) + 1e-300, "last value of diffusion_msd_transverse")
    import h5py as _h
    with _h.File(os.path.join(a.work, "w1", "small.h5"), "r") as f:
        g = f["sweep"]
        check(list(g["f0"][:]) == [0.1, 0.1, 0.6, 0.6], "HDF5 table: f0 column")
        check(abs(g["granular_temperature"][0] - float(T1[0]["granular_temperature"])) < 1e-9 * m, "HDF5 table: reductions")
    check(not os.path.exists(os.path.join(a.work, "w1", "small.h5.tmp")), "the HDF5 table is renamed into place (no .tmp left)")

elif a.what == "resume":
    text = SMALL.replace("values = [0.1, 0.6]", "values = [0.1, 0.2, 0.3, 0.4, 0.5]").replace("replicas = 2", "replicas = 1")
    p = write("resume.toml", text)
    out = os.path.join(a.work, "r")
    proc = subprocess.Popen([a.modmd, "sweep", p, "-q", "--workers", "1", "-o", out], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, start_new_session=True)
    log = os.path.join(out, "runs.log")
    t0 = time.time()
    while time.time() - t0 < 120:
        if os.path.exists(log) and sum(l.startswith("done") for l in open(log)) >= 2:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    time.sleep(0.5)  # the killed run (PR_SET_PDEATHSIG) is gone
    done1 = [l.split()[1] for l in open(log) if l.startswith("done")]
    started1 = [l.split()[1] for l in open(log) if l.startswith("start")]
    check(2 <= len(done1) < 5, f"killed after {len(done1)} of 5 runs ({started1} started)")
    mt = {i: os.stat(os.path.join(out, "runs", i + ".h5")).st_mtime_ns for i in done1}
    r = sweep(p, "--workers", "2", "-o", out)
    check(r.returncode == 0, "the re-run exits 0: " + r.stdout.strip())
    lines = open(log).read().splitlines()
    restarted = [l.split()[1] for l in lines[len(done1) + len(started1):] if l.startswith("start")]
    check(not set(restarted) & set(done1), f"finished runs not started again (re-run started {restarted})")
    check(len(set(restarted) | set(done1)) == 5, f"every other run was: {sorted(set(restarted))}")
    check(all(os.stat(os.path.join(out, "runs", i + ".h5")).st_mtime_ns == mt[i] for i in done1),
          "outputs of finished runs untouched (mtime)")
    T = table(os.path.join(out, "resume.csv"))
    check(len(T) == 5 and all(x["status"] == "0" for x in T), f"final table complete: {len(T)} rows, all status 0")
    check(all(math.isfinite(float(x["granular_temperature"])) and math.isfinite(float(x["seconds"])) for x in T),
          "reductions and wall times of resumed runs in the table")
    # the same as an uninterrupted sweep
    r = sweep(p, "--workers", "2", "-o", os.path.join(a.work, "clean"))
    same_tables(T, table(os.path.join(a.work, "clean", "resume.csv")), "resumed vs uninterrupted")
    # a changed sweep file: the runs whose parameters changed are run again, the others are not
    p2 = write("resume.toml", text.replace("values = [0.1, 0.2, 0.3, 0.4, 0.5]", "values = [0.1, 0.2, 0.3, 0.45, 0.5]"))
    n0 = len(open(log).read().splitlines())
    r = sweep(p2, "--workers", "2", "-o", out)
    again = [l.split()[1] for l in open(log).read().splitlines()[n0:] if l.startswith("start")]
    check(r.returncode == 0 and again == ["r0003"], f"after changing f0 of r0003 only it is run again: {again}")
    T = table(os.path.join(out, "resume.csv"))
    check(T[3]["f0"] == "0.45" and T[3]["granular_temperature"] != table(os.path.join(a.work, "clean", "resume.csv"))[3]["granular_temperature"],
          "its row has the new parameter and new reductions")
    # an output with a non-empty journal next to it (its run was killed while a flush was being
    # applied: the file may be half-updated) is not read as finished: that run is done again
    jf = os.path.join(out, "runs", "r0001.h5.journal")
    open(jf, "wb").write(b"MODMDJ01 left by a killed run")
    n0 = len(open(log).read().splitlines())
    r = sweep(p2, "--workers", "2", "-o", out)
    again = [l.split()[1] for l in open(log).read().splitlines()[n0:] if l.startswith("start")]
    check(r.returncode == 0 and again == ["r0001"] and not os.path.exists(jf),
          f"an output with a journal left is run again ({again}), the journal is gone")

elif a.what == "mpi":
    p = write("small.toml", SMALL)
    r1 = sweep(p, "--workers", "1", "-o", os.path.join(a.work, "w1"))
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", OMPI_MCA_rmaps_base_oversubscribe="1")
    t = time.time()
    r2 = subprocess.run([a.mpirun, "-n", "2", a.modmd, "sweep", p, "-q", "-o", os.path.join(a.work, "mpi")],
                        capture_output=True, text=True, env=env, timeout=150)
    print(r2.stdout, r2.stderr[-2000:])
    check(r1.returncode == 0 and r2.returncode == 0, f"1-worker sweep and mpirun -n 2 exit 0 ({time.time() - t:.1f} s)")
    T1, T2 = table(os.path.join(a.work, "w1", "small.csv")), table(os.path.join(a.work, "mpi", "small.csv"))
    check(len(T2) == 4, f"4 rows from mpirun (got {len(T2)})")
    same_tables(T1, T2, "1 worker vs mpirun -n 2")
    log = open(os.path.join(a.work, "mpi", "runs.log")).read().splitlines()
    on1 = [l for l in log if l.startswith("start") and l.endswith("rank 1")]
    on0 = [l for l in log if l.startswith("start") and "rank" not in l]
    check(len(on1) >= 1 and len(on0) >= 1, f"runs on rank 0 ({len(on0)}) and rank 1 ({len(on1)})")
    check(r2.stdout.count("modmd sweep: 4 runs") == 1, "one summary (rank 0 writes, rank 1 only runs)")

elif a.what == "fit":
    # y = A (x - xc)^g above xc, 0 below, Gaussian noise sigma = 0.02 (given as yerr); 30 realisations
    xc, g, A, sig = 0.3, 0.5, 1.0, 0.02
    rng = random.Random(12345)
    p = os.path.join(a.work, "synthetic.csv")
    with open(p, "w") as f:
        f.write("realisation,x,y,y_error\n")
        for k in range(30):
            for i in range(16):
                x = 0.1 + 0.05 * i
                y = (A * (x - xc) ** g if x > xc else 0.0) + rng.gauss(0, sig)
                f.write(f"{k},{x:.6g},{y:.8g},{sig}\n")
    fo = os.path.join(a.work, "fits.csv")
    png = os.path.join(a.work, "fit.png")
    r = subprocess.run([a.modmd, "fit", p, "--x", "x", "--y", "y", "--yerr", "y_error", "--model", "threshold-power",
                        "--group", "realisation", "--out", fo, "--plot", png], capture_output=True, text=True)
    print(r.stdout[:2000], r.stderr)
    check(r.returncode == 0, "fit exits 0")
    F = table(fo)
    check(len(F) == 30, f"30 fits (got {len(F)})")
    pulls = {"x_c": [], "gamma": []}
    for row in F:
        pulls["x_c"].append((float(row["x_c"]) - xc) / float(row["x_c_error"]))
        pulls["gamma"].append((float(row["gamma"]) - g) / float(row["gamma_error"]))
    for k, v in pulls.items():
        within2 = sum(abs(z) < 2 for z in v) / len(v)
        rms = math.sqrt(sum(z * z for z in v) / len(v))
        mean_est = sum(float(row[k]) for row in F) / len(F)
        print(f"{k}: mean {mean_est:.4f}, rms pull {rms:.3f}, within 2 errors {within2:.2f}, max |pull| {max(map(abs, v)):.2f}")
        check(within2 >= 0.8, f"{k} within 2 reported errors in {within2:.0%} of 30 realisations (>= 80%)")
        check(0.6 < rms < 1.6, f"{k}: rms of (fit - true)/error = {rms:.3f} in (0.6, 1.6): errors calibrated")
        check(max(map(abs, v)) < 4.5, f"{k}: every realisation within 4.5 errors")
    chi = [float(row["chi2_dof"]) for row in F]
    check(0.7 < sum(chi) / len(chi) < 1.3, f"mean chi^2/dof {sum(chi) / len(chi):.3f} near 1")
    check(os.path.getsize(png) > 10000 if os.path.exists(png) else False, "plot written")
    # errors that are wrong by a factor 4 are seen: chi^2/dof ~ 1/16
    r = subprocess.run([a.modmd, "fit", p, "--x", "x", "--y", "y", "--model", "threshold-power", "--where",
                        "realisation=0"], capture_output=True, text=True)
    print(r.stdout)
    row = r.stdout.splitlines()[1].split()
    check(r.returncode == 0 and abs(float(row[1]) - xc) < 4 * float(row[2]), "unweighted fit (errors from chi^2) of realisation 0")
elif a.what == "fit-window":
    # --window E: the law y = (x - 0.3)^0.5 holds only near the threshold; above x = 0.5 a crossover
    # term 4 (x - 0.5)^2 is added (as D far above F_c rises faster than the critical law). The
    # reference is the generating law: a fit of all rows is biased by it, the windowed fit
    # (x <= x_c (1 + 0.5) = 0.45) sees only the critical law and must recover x_c and gamma.
    xc, g, E, sig = 0.3, 0.5, 0.5, 0.01
    rng = random.Random(777)
    p = os.path.join(a.work, "crossover.csv")
    xs = [0.1 + 0.025 * i for i in range(37)]  # 0.1 ... 1.0
    with open(p, "w") as f:
        f.write("realisation,x,y,y_error\n")
        for k in range(20):
            for x in xs:
                y = (x - xc) ** g if x > xc else 0.0
                y += 4 * (x - 0.5) ** 2 if x > 0.5 else 0.0
                f.write(f"{k},{x:.6g},{y + rng.gauss(0, sig):.8g},{sig}\n")
    runs = {}
    for name, extra in [("all", []), ("window", ["--window", str(E)])]:
        fo = os.path.join(a.work, f"fits-{name}.csv")
        r = subprocess.run([a.modmd, "fit", p, "--x", "x", "--y", "y", "--yerr", "y_error", "--model", "threshold-power",
                            "--group", "realisation", "--out", fo, *extra], capture_output=True, text=True)
        print(name, r.stdout[:1500], r.stderr)
        check(os.path.exists(fo), f"{name}: fits written (exit {r.returncode})")
        runs[name] = (r.returncode, table(fo) if os.path.exists(fo) else [])
    rc_w, W = runs["window"]
    _, F = runs["all"]
    check(rc_w == 0 and len(W) == 20, f"windowed fits exit 0, 20 fits (exit {rc_w}, {len(W)} fits)")
    # the full-range fit is biased (else this test could not tell the window from no window)
    bias = sorted(abs(float(r["gamma"]) - g) / float(r["gamma_error"]) for r in F)
    check(len(F) == 20 and bias[len(bias) // 2] > 5, f"full range: median |gamma - 0.5| = {bias[len(bias) // 2] if bias else 0:.1f} errors (> 5: biased)")
    for k, true in [("x_c", xc), ("gamma", g)]:
        z = [(float(r[k]) - true) / float(r[k + "_error"]) for r in W]
        within = sum(abs(v) < 2 for v in z) / max(1, len(z))
        print(f"window {k}: mean {sum(float(r[k]) for r in W) / max(1, len(W)):.4f}, within 2 errors {within:.2f}")
        check(within >= 0.75, f"window: {k} within 2 errors of {true} in {within:.0%} of the realisations (>= 75%)")
    # the window is self-consistent: every fitted row (x <= x_hi, the largest fitted x) lies within
    # x_c (1 + E) of the final fit, and the fitted rows are all rows up to x_hi
    xr = [float(f"{x:.6g}") for x in xs]
    for r in W:
        x_hi, xcf = float(r["x_hi"]), float(r["x_c"])
        n = sum(x <= x_hi + 1e-12 for x in xr)
        if not x_hi <= xcf * (1 + E) + 1e-9 or int(r["points"]) != n or "window x_c" not in r["note"]:
            check(False, f"realisation {r['realisation']}: x_hi {x_hi} vs x_c (1 + E) = {xcf * (1 + E):.4f}, points {r['points']} vs {n}")
            break
    else:
        check(len(W) > 0, "every window: fitted rows = the rows up to x_hi, all within x_c (1 + E) of the final fit")
else:
    sys.exit(f"unknown test {a.what}")

print("FAILED:" if fails else "all passed", *fails, sep="\n  ")
sys.exit(1 if fails else 0)
