#!/usr/bin/python3
"""Whole-program checks of the minkowski analyzer and `modmd minkowski` (run by ctest).

usage: check_cli.py MODMD WORKDIR

1. A run with the minkowski analyzer (random points, 2D and 3D, step 0 only) writes the raw
   functionals; `modmd minkowski OUT.h5 --frame 0` on its output and on the same frame exported as
   extended XYZ must give the same numbers (1e-12 relative), with the documented CSV columns and
   STOP included.
2. phi_nu at small R is 1 (isolated grains) and V(R) is non-decreasing up to the filled box.
3. A radius column with equal radii r0 gives the functionals at R + r0; unequal radii are refused
   with a message; bad --radii is an error with exit status != 0.
"""
import csv
import io
import math
import os
import subprocess
import sys

import h5py
import numpy as np

modmd, work = sys.argv[1], sys.argv[2]
os.makedirs(work, exist_ok=True)
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def run(args, ok=True):
    p = subprocess.run([modmd] + args, capture_output=True, text=True)
    if ok and p.returncode != 0:
        print(p.stdout, p.stderr)
        raise SystemExit(f"modmd {' '.join(args)} failed with {p.returncode}")
    return p


def read_csv(text):
    rows = list(csv.reader(io.StringIO(text)))
    return rows[0], np.array([[float(v) for v in r] for r in rows[1:]])


for dim in (3, 2):
    scene = os.path.join(work, f"scene{dim}.toml")
    with open(scene, "w") as f:
        f.write(f"""[system]
seed = 5
dimension = {dim}
[[init]]
plugin = "random"
count = {300 if dim == 3 else 600}
density = 0.7
[[analyzer]]
plugin = "minkowski"
every = 1
r_start = 0.0
r_stop = 2.0
r_count = 21
[output]
trajectory_every = 1
[run]
steps = 0
""")
    out = os.path.join(work, f"out{dim}.h5")
    run(["run", scene, "-o", out, "--overwrite", "-q"])
    with h5py.File(out, "r") as h:
        obs = h["observables"]
        names = ["volume", "area", "mean_curvature", "euler"] if dim == 3 else ["area", "perimeter", "euler"]
        raw = np.array([obs[f"minkowski_{n}/value"][0] for n in names]).T
        radii = obs["minkowski_radius/value"][0]
        x = h["particles/all/position/value"][0]
        e = h["particles/all/box/edges"]
        e = np.array(e["value"][0] if isinstance(e, h5py.Group) else e)
        edges = np.diag(e) if e.ndim == 2 else e
        for nu in range(dim + 1):
            check(f"minkowski_phi{nu}_mean" in obs and f"minkowski_vbar{nu}_gauss" in obs
                  and f"minkowski_vbar{nu}_average_then_invert" in obs and f"minkowski_boolean_phi{nu}" in obs
                  and f"minkowski_vbar{nu}_gauss_sample" in obs,
                  f"{dim}D: finish observables for nu={nu}")
    check(len(radii) == 21 and radii[-1] == 2.0, f"{dim}D: STOP included in the plugin's radii")
    with h5py.File(out, "r") as h:
        obs = h["observables"]
        # one sample: the per-sample Gaussian approximation is the final one
        for nu in range(dim + 1):
            a_ = obs[f"minkowski_vbar{nu}_gauss_sample/value"][0]
            b_ = obs[f"minkowski_vbar{nu}_gauss/value"][-1]
            check(np.allclose(a_, b_, rtol=1e-12, atol=1e-14), f"{dim}D: per-sample and final Gaussian agree (nu={nu})")
            # phi of one sample equals the mean over the one sample
            check(np.allclose(obs[f"minkowski_phi{nu}/value"][0], obs[f"minkowski_phi{nu}_mean/value"][-1],
                              rtol=1e-14, equal_nan=True), f"{dim}D: phi mean of one sample")
    p = run(["minkowski", out, "--radii", "0:2:21", "--frame", "0"])
    head, tab = read_csv(p.stdout)
    want = ["radius", "volume", "area", "mean_curvature", "euler", "phi0", "phi1", "phi2", "phi3"] if dim == 3 else \
        ["radius", "area", "perimeter", "euler", "phi0", "phi1", "phi2"]
    check(head == want, f"{dim}D: CSV header {head}")
    check(tab.shape[0] == 21 and tab[-1, 0] == 2.0, f"{dim}D: 21 rows, STOP included")
    err = np.max(np.abs(tab[:, 1:dim + 2] - raw) / np.maximum(1.0, np.abs(raw)))
    print(f"{dim}D: plugin vs CLI on the H5MD output: max rel diff {err:.2e}")
    check(err < 1e-12, f"{dim}D: plugin and `modmd minkowski` agree ({err:.2e})")
    # the same frame as extended XYZ
    xyz = os.path.join(work, f"frame{dim}.xyz")
    with open(xyz, "w") as f:
        lat = " ".join(f"{edges[a] if a == b else 0.0:.17g}" for a in range(dim) for b in range(dim))
        f.write(f"{len(x)}\nLattice=\"{lat}\" Properties=species:S:1:pos:R:{dim} pbc=\"{' '.join(['T'] * dim)}\"\n")
        for p_ in x:
            f.write("A " + " ".join(f"{v:.17g}" for v in p_) + "\n")
    o = os.path.join(work, f"frame{dim}.csv")
    run(["minkowski", xyz, "--radii", "0:2:21", "-o", o])
    with open(o) as f:
        _, tab2 = read_csv(f.read())
    check(np.array_equal(np.isnan(tab2), np.isnan(tab)), f"{dim}D: NaN (phi at R = 0) in the same places")
    err2 = np.nanmax(np.abs(tab2 - tab) / np.maximum(1.0, np.abs(tab)))
    print(f"{dim}D: XYZ vs H5MD input: max rel diff {err2:.2e}")
    check(err2 < 1e-12, f"{dim}D: XYZ and H5MD inputs agree ({err2:.2e})")
    # isolated grains at R -> 0, monotonic V, filled box at R = 2 (rho = 0.7: eta large)
    p = run(["minkowski", xyz, "--radii", "0.001:3:300"])
    _, t = read_csv(p.stdout)
    phi = t[0, dim + 2:]
    check(np.all(np.abs(phi - 1) < 1e-9), f"{dim}D: phi_nu = 1 for isolated grains ({phi})")
    v = t[:, 1]
    check(np.all(np.diff(v) >= -1e-12 * np.prod(edges)), f"{dim}D: V(R) non-decreasing")
    check(abs(v[-1] - np.prod(edges)) < 1e-9 * np.prod(edges), f"{dim}D: filled box at R = 3")
    # radius column: equal radii r0 -> R + r0
    xyzr = os.path.join(work, f"frame{dim}r.xyz")
    with open(xyzr, "w") as f:
        lat = " ".join(f"{edges[a] if a == b else 0.0:.17g}" for a in range(dim) for b in range(dim))
        f.write(f"{len(x)}\nLattice=\"{lat}\" Properties=species:S:1:pos:R:{dim}:radius:R:1\n")
        for p_ in x:
            f.write("A " + " ".join(f"{v_:.17g}" for v_ in p_) + " 0.25\n")
    _, a = read_csv(run(["minkowski", xyzr, "--radii", "0.25:1.75:7"]).stdout)
    _, eq = read_csv(run(["minkowski", xyzr, "--radii", "0.5:2:7"]).stdout)
    _, b = read_csv(run(["minkowski", xyz, "--radii", "0.5:2:7"]).stdout)
    check(np.max(np.abs(a[:, 1:dim + 2] - b[:, 1:dim + 2]) / np.maximum(1, np.abs(b[:, 1:dim + 2]))) < 1e-12,
          f"{dim}D: radius column adds to R")
    _, pts = read_csv(run(["minkowski", xyzr, "--radii", "0.5:2:7", "--points"]).stdout)
    check(np.allclose(pts, b, rtol=1e-12, atol=0, equal_nan=True), f"{dim}D: --points ignores the radius column")
    with open(xyzr) as f:
        lines = f.readlines()
    lines[2] = lines[2].rsplit(" ", 1)[0] + " 0.3\n"
    with open(xyzr, "w") as f:
        f.writelines(lines)
    p = run(["minkowski", xyzr, "--radii", "0.5:2:7"], ok=False)
    if dim == 2:
        check(p.returncode != 0 and "different radii" in p.stderr, f"{dim}D: unequal radii refused: {p.stderr.strip()}")
    else:  # power diagram: one ball slightly larger than in the equal-radius case
        _, un = read_csv(p.stdout) if p.returncode == 0 else (None, None)
        check(p.returncode == 0 and np.all(un[:, 1] >= eq[:, 1] - 1e-9) and np.all(un[:, 1] - eq[:, 1] < 4 * np.pi * 2.3 ** 2 * 0.05),
              f"3D: unequal radii (power diagram) accepted and V slightly above the equal case: {p.stderr.strip()}")

p = run(["minkowski", os.path.join(work, "frame3.xyz"), "--radii", "1:0:3"], ok=False)
check(p.returncode != 0 and "radii" in p.stderr, "STOP < START refused")
p = run(["minkowski", os.path.join(work, "frame3.xyz"), "--radii", "0:1:4", "--frame", "3"], ok=False)
check(p.returncode != 0 and "frame" in p.stderr, "missing frame refused")
p = run(["minkowski", os.path.join(work, "missing.xyz"), "--radii", "0:1:4"], ok=False)
check(p.returncode != 0, "missing file refused")

if failures:
    print(f"{len(failures)} failures")
    sys.exit(1)
print("all checks passed")
