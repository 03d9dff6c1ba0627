#!/usr/bin/python3
"""LJ fluid near the critical point: the Gaussian (two-point) approximation of the effective
functionals against the full effective functionals (run by ctest; the thesis' consistency check).

usage: check_lj.py MODMD WORKDIR [--cells N] [--steps S] [--csv OUT.csv]

The LJ fluid (truncated at 2.5, rho = 0.30, T = 1.25, Langevin) is sampled by the minkowski
analyzer. For R <= 0.35 sigma (2R below the core, where no two balls overlap) the two must agree
within 10% of vbar (they agree to first order in the density: both give eta/2 for vbar_0);
`--csv` writes R, vbar_nu (average then invert, its error, invert then average) and the Gaussian
approximation, for docs/minkowski.md.
"""
import argparse
import os
import subprocess
import sys

import h5py
import numpy as np

ap = argparse.ArgumentParser()
ap.add_argument("modmd")
ap.add_argument("work")
ap.add_argument("--cells", type=int, default=5)
ap.add_argument("--steps", type=int, default=6000)
ap.add_argument("--every", type=int, default=200)
ap.add_argument("--csv")
args = ap.parse_args()
os.makedirs(args.work, exist_ok=True)
scene = os.path.join(args.work, "lj.toml")
start = args.steps // 3
with open(scene, "w") as f:
    f.write(f"""[system]
seed = 11
[[init]]
plugin = "lattice"
lattice = "fcc"
cells = [{args.cells}, {args.cells}, {args.cells}]
density = 0.30
[[init]]
plugin = "maxwell-boltzmann"
temperature = 1.25
[neighbours]
plugin = "cell-list"
skin = 0.3
[[force]]
plugin = "lennard-jones"
cutoff = 2.5
[integrator]
plugin = "velocity-verlet"
dt = 0.005
[thermostat]
plugin = "langevin"
temperature = 1.25
friction = 1.0
[[analyzer]]
plugin = "minkowski"
every = {args.every}
start = {start}
r_start = 0.05
r_stop = 1.6
r_count = 32
[run]
steps = {args.steps}
""")
out = os.path.join(args.work, "lj.h5")
p = subprocess.run([args.modmd, "run", scene, "-o", out, "--overwrite", "-q"], capture_output=True, text=True)
if p.returncode != 0:
    print(p.stdout, p.stderr)
    sys.exit(1)
with h5py.File(out, "r") as h:
    o = h["observables"]
    R = o["minkowski_radius_final/value"][-1]
    full = np.array([o[f"minkowski_vbar{nu}_average_then_invert/value"][-1] for nu in range(4)])
    err = np.array([o[f"minkowski_vbar{nu}_average_then_invert_se/value"][-1] for nu in range(4)])
    inv = np.array([o[f"minkowski_vbar{nu}_invert_then_average/value"][-1] for nu in range(4)])
    gauss = np.array([o[f"minkowski_vbar{nu}_gauss/value"][-1] for nu in range(4)])
    phi = np.array([o[f"minkowski_phi{nu}_mean/value"][-1] for nu in range(4)])
    bphi = np.array([o[f"minkowski_boolean_phi{nu}/value"][-1] for nu in range(4)])
    ns = o["minkowski_samples/value"][-1]
print(f"{int(ns)} samples")
print("   R   " + "  ".join(f"vbar{nu}  (+-)    gauss{nu}" for nu in range(4)))
for i, r in enumerate(R):
    print(f"{r:5.3f} " + "  ".join(f"{full[nu, i]:+8.4f} {err[nu, i]:7.4f} {gauss[nu, i]:+8.4f}" for nu in range(4)))
if args.csv:
    with open(args.csv, "w") as f:
        f.write("radius," + ",".join(f"vbar{nu},vbar{nu}_se,vbar{nu}_invert_then_average,vbar{nu}_gauss,phi{nu},boolean_phi{nu}"
                                      for nu in range(4)) + "\n")
        for i, r in enumerate(R):
            f.write(f"{r:.6g}," + ",".join(f"{full[nu, i]:.8g},{err[nu, i]:.8g},{inv[nu, i]:.8g},{gauss[nu, i]:.8g},"
                                            f"{phi[nu, i]:.8g},{bphi[nu, i]:.8g}" for nu in range(4)) + "\n")
bad = []
for i, r in enumerate(R):
    if r > 0.35:
        continue
    for nu in range(3):  # vbar3 of isolated grains: chi is exactly N, both are ~ 0 +- noise
        if abs(full[nu, i] - gauss[nu, i]) > 0.1 * abs(full[nu, i]) + 3 * err[nu, i] + 1e-6:
            bad.append((r, nu, full[nu, i], gauss[nu, i]))
if bad:
    print("Gaussian approximation differs at small R:", bad)
    sys.exit(1)
print("Gaussian approximation matches the full effective functionals for R <= 0.35")
