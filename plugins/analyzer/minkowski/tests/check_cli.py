#!/usr/bin/python3
"""Whole-program checks of the minkowski analyzer and `modmd minkowski` (run by ctest).

usage: check_cli.py MODMD WORKDIR

1. A run with the minkowski analyzer (random points, 2D and 3D, step 0 only) writes the raw
   functionals; `modmd minkowski OUT.h5 --frame 0` on its output and on the same frame exported as
   extended XYZ must give the same numbers (1e-12 relative), with the documented CSV columns and
   STOP included.
2. phi_nu at small R is 1 (isolated grains) and V(R) is non-decreasing up to the filled box.
3. A radius column with equal radii r0 gives the functionals at R + r0; unequal radii (power
   diagram, 2D and 3D) give a slightly larger union; 12 polydisperse discs in free space agree
   with an exposed-arc reference written here (area, perimeter, chi by Gauss-Bonnet) at 7 radii;
   bad --radii is an error with exit status != 0.
4. The analyzer with add_particle_radius in 2D (two unequal discs) gives the closed-form lens.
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
                  and f"minkowski_vbar{nu}_average_then_invert" in obs and f"minkowski_vbar{nu}_average_then_invert_jackknife" in obs and f"minkowski_boolean_phi{nu}" in obs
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
    # power diagram: one ball (disc) slightly larger than in the equal-radius case
    _, un = read_csv(p.stdout) if p.returncode == 0 else (None, None)
    dmax = 4 * np.pi * 2.3 ** 2 * 0.05 if dim == 3 else 2 * np.pi * 2.3 * 0.05
    check(p.returncode == 0 and np.all(un[:, 1] >= eq[:, 1] - 1e-9) and np.all(un[:, 1] - eq[:, 1] < dmax),
          f"{dim}D: unequal radii (power diagram) accepted and V slightly above the equal case: {p.stderr.strip()}")


def discs_reference(c, s):
    """Union of discs of radii s (free space) from the exposed arcs, independent of modmd: perimeter,
    area (Green's theorem) and chi (Gauss-Bonnet: exposed arc angles minus the corner angles)."""
    area = per = turn = 0.0
    n = len(c)
    for i in range(n):
        cov = []
        for j in range(n):
            if j == i:
                continue
            d = c[j] - c[i]
            dn = math.hypot(*d)
            k = (s[i] ** 2 + dn ** 2 - s[j] ** 2) / (2 * s[i] * dn)
            if k >= 1:
                continue
            w = math.pi if k <= -1 else math.acos(k)
            a0 = (math.atan2(d[1], d[0]) - w) % (2 * math.pi)
            cov += [(a0, a0 + 2 * w)] if a0 + 2 * w <= 2 * math.pi else [(a0, 2 * math.pi), (0.0, a0 + 2 * w - 2 * math.pi)]
        cov.sort()
        cur, iv = 0.0, []
        for a_, b_ in cov:
            if a_ > cur:
                iv.append((cur, a_))
            cur = max(cur, b_)
        if cur < 2 * math.pi:
            iv.append((cur, 2 * math.pi))
        for a_, b_ in iv:
            turn += b_ - a_
            per += s[i] * (b_ - a_)
            area += 0.5 * (s[i] ** 2 * (b_ - a_) + s[i] * (c[i][0] * (math.sin(b_) - math.sin(a_)) + c[i][1] * (math.cos(a_) - math.cos(b_))))
        for j in range(n):
            if j == i:
                continue
            d = c[j] - c[i]
            dn = math.hypot(*d)
            if not (abs(s[i] - s[j]) < dn < s[i] + s[j]):
                continue
            a_ = (dn ** 2 + s[i] ** 2 - s[j] ** 2) / (2 * dn)
            h = math.sqrt(max(0.0, s[i] ** 2 - a_ ** 2))
            e = d / dn
            th = math.acos(max(-1.0, min(1.0, (s[i] ** 2 + s[j] ** 2 - dn ** 2) / (2 * s[i] * s[j]))))
            for sg in (-1, 1):
                q = c[i] + a_ * e + sg * h * np.array([-e[1], e[0]])
                if not any(np.hypot(*(q - c[k])) < s[k] for k in range(n) if k not in (i, j)):
                    turn -= 0.5 * th
    return area, per, turn / (2 * math.pi)


# 2D polydisperse discs in free space (no Lattice): the radius column against the exposed-arc
# reference above, at several R
rng = np.random.default_rng(3)
c2 = rng.uniform(0, 3, (12, 2))
r2 = rng.uniform(0.1, 0.6, 12)
xyzp = os.path.join(work, "poly2.xyz")
with open(xyzp, "w") as f:
    f.write(f"{len(c2)}\nProperties=species:S:1:pos:R:2:radius:R:1\n")
    for p_, r_ in zip(c2, r2):
        f.write(f"A {p_[0]:.17g} {p_[1]:.17g} {r_:.17g}\n")
_, t = read_csv(run(["minkowski", xyzp, "--radii", "0:0.6:7"]).stdout)
for row in t:
    ar, pe, chi = discs_reference(c2, r2 + row[0])
    check(abs(row[1] - ar) < 1e-10 * ar and abs(row[2] - pe) < 1e-10 * pe and abs(row[3] - chi) < 1e-8,
          f"2D polydisperse R = {row[0]}: modmd {row[1:4]} vs exposed arcs {(ar, pe, chi)}")
    m1 = [np.mean(np.pi * (r2 + row[0]) ** 2), np.mean(2 * np.pi * (r2 + row[0])), 1.0]
    check(np.allclose(row[4:7], row[1:4] / (len(c2) * np.array(m1)), rtol=1e-12),
          f"2D polydisperse R = {row[0]}: phi normalised by the mean single-disc values")
print("2D polydisperse chi:", [int(round(v)) for v in t[:, 3]])

# the analyzer in a run with add_particle_radius, 2D, two discs of radii 1 and 0.5 at distance 1.2
# (the centre of the small one lies outside its power cell at R = 0): closed-form lens
scene = os.path.join(work, "scene2r.toml")
with open(scene, "w") as f:
    f.write("""[system]
seed = 5
dimension = 2
[box]
lengths = [10.0, 10.0]
[[init]]
plugin = "particles"
positions = [3.0, 3.0, 4.2, 3.0]
radii = [1.0, 0.5]
[[analyzer]]
plugin = "minkowski"
every = 1
radii = [0.0, 0.1, 0.3]
add_particle_radius = true
[run]
steps = 0
""")
out = os.path.join(work, "out2r.h5")
run(["run", scene, "-o", out, "--overwrite", "-q"])
with h5py.File(out, "r") as h:
    obs = h["observables"]
    val = {k: np.array(obs[k]["value"][0] if isinstance(obs[k], h5py.Group) else obs[k])
           for k in ["minkowski_radius", "minkowski_area", "minkowski_perimeter", "minkowski_euler"]}
for i, R in enumerate(val["minkowski_radius"]):
    r1, r2, d = 1 + R, 0.5 + R, 1.2
    d1 = (d * d + r1 * r1 - r2 * r2) / (2 * d)
    d2 = d - d1
    t1, t2 = math.acos(d1 / r1), math.acos(d2 / r2)
    area = math.pi * (r1 * r1 + r2 * r2) - (r1 * r1 * t1 - d1 * math.sqrt(r1 * r1 - d1 * d1) + r2 * r2 * t2 - d2 * math.sqrt(r2 * r2 - d2 * d2))
    per = 2 * math.pi * (r1 + r2) - 2 * r1 * t1 - 2 * r2 * t2
    check(abs(val["minkowski_area"][i] - area) < 1e-11 * area and abs(val["minkowski_perimeter"][i] - per) < 1e-11 * per
          and val["minkowski_euler"][i] == 1, f"plugin 2D unequal radii R = {R}: {val['minkowski_area'][i]}, "
          f"{val['minkowski_perimeter'][i]} vs lens {area}, {per}")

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
