#!/usr/bin/python3
"""Makes the figures of docs/minkowski.md (Debian python3 + matplotlib).

usage: plot_docs.py BUILD_DIR OUT_IMG_DIR WORKDIR [--lj-csv lj.csv]

- minkowski-boolean.png: phi_nu(R) of Poisson points (`modmd minkowski` on 8 realisations, 3D
  and 2D) with the Boolean-model curves (the thesis' Fig. 5.12 layout)
- minkowski-voxel.png: relative errors of the voxel estimators (volume; 3D area, H; 2D area,
  perimeter) against the grid spacing (from test_minkowski_voxel; --only-voxel makes only this)
- minkowski-lj.png: vbar_nu(R) of the LJ fluid near the critical point (both averaging orders)
  with the Gaussian approximation (Figs. 5.13-5.15), from check_lj.py --csv
"""
import argparse
import io
import math
import os
import subprocess

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

ap = argparse.ArgumentParser()
ap.add_argument("build")
ap.add_argument("img")
ap.add_argument("work")
ap.add_argument("--lj-csv")
ap.add_argument("--only-voxel", action="store_true", help="make only minkowski-voxel.png")
args = ap.parse_args()
os.makedirs(args.img, exist_ok=True)
os.makedirs(args.work, exist_ok=True)
modmd = os.path.join(args.build, "bin", "modmd")
rng = np.random.default_rng(1)


def boolean_figure():


    def boolean(D, nu, rho, R):
        if D == 3:
            eta = rho * 4 * math.pi / 3 * R ** 3
            c = 3 * math.pi ** 2 / 32
            return [(1 - np.exp(-eta)) / eta, np.exp(-eta), (1 - c * eta) * np.exp(-eta),
                    (1 - 3 * eta + c * eta ** 2) * np.exp(-eta)][nu]
        eta = rho * math.pi * R ** 2
        return [(1 - np.exp(-eta)) / eta, np.exp(-eta), (1 - eta) * np.exp(-eta)][nu]


    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, D, n in ((axes[0], 3, 2000), (axes[1], 2, 4000)):
        rho = 1.0
        L = (n / rho) ** (1 / D)
        tabs = []
        for rep in range(8):
            m = rng.poisson(n)
            x = rng.uniform(0, L, size=(m, D))
            path = os.path.join(args.work, f"poisson{D}.xyz")
            with open(path, "w") as f:
                lat = " ".join(f"{L if a == b else 0.0:.17g}" for a in range(D) for b in range(D))
                f.write(f"{m}\nLattice=\"{lat}\" Properties=species:S:1:pos:R:{D} pbc=\"{' '.join(['T'] * D)}\"\n")
                for p in x:
                    f.write("A " + " ".join(f"{v:.17g}" for v in p) + "\n")
            rmax = 1.2 if D == 3 else 1.3
            out = subprocess.run([modmd, "minkowski", path, "--radii", f"0.02:{rmax}:60"], capture_output=True, text=True,
                                 check=True).stdout
            t = np.genfromtxt(io.StringIO(out), delimiter=",", names=True)
            # normalise with the intensity rho (not the realised N)
            tabs.append(np.array([t[f"phi{nu}"] * m / n for nu in range(D + 1)]))
            R = t["radius"]
        tabs = np.array(tabs)
        mean, se = tabs.mean(0), tabs.std(0, ddof=1) / math.sqrt(len(tabs))
        Rf = np.linspace(R[0], R[-1], 400)
        for nu in range(D + 1):
            ax.errorbar(R, mean[nu], yerr=se[nu], fmt="o", ms=3, label=f"phi{nu} exact union")
            ax.plot(Rf, boolean(D, nu, rho, Rf), "k-", lw=0.8)
        ax.axhline(0, color="0.7", lw=0.5)
        ax.set_xlabel("R")
        ax.set_title(f"Poisson points {D}D, rho = 1, 8 x {n}; lines: Boolean model", fontsize=9)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(args.img, "minkowski-boolean.png"), dpi=110)



if not args.only_voxel:
    boolean_figure()

# voxel error vs grid spacing (every functional)
out = subprocess.run([os.path.join(args.build, "bin", "test_minkowski_voxel")], capture_output=True, text=True).stdout
fig, (ax, ax3, ax2) = plt.subplots(1, 3, figsize=(15, 4))
block = None
data = {}
v3, p2 = [], []
for line in out.splitlines():
    if line.startswith("# R ="):
        block = float(line.split()[3])
        data[block] = []
    elif line.startswith("# voxel3"):
        block = "v3"
    elif line.startswith("# pixel2"):
        block = "p2"
    elif line.startswith("#"):
        if not line.startswith("#  "):
            block = None if block in ("v3", "p2") else block
    elif block == "v3" and line.strip():
        v3.append([float(w) for w in line.split()[:6]])
    elif block == "p2" and line.strip():
        p2.append([float(w) for w in line.split()[:3]])
    elif isinstance(block, float) and line.strip() and line.split()[0].isdigit():
        n, h, v, e = line.split()
        data[block].append((float(h), float(e)))
for R, rows in data.items():
    rows = np.array(rows)
    ax.loglog(rows[:, 0], rows[:, 1], "o-", label=f"R = {R}")
hh = np.array([0.015, 0.5])
ax.loglog(hh, 0.05 * (hh / 0.5) ** 2, "k--", lw=0.8, label="~ h^2")
ax.set_xlabel("grid spacing h")
ax.set_ylabel("|V_voxel - V_exact| / V_exact")
ax.set_title("volume: 60 balls, periodic L = 4")
ax.legend()
v3 = np.array(v3)
if len(v3):
    ax3.loglog(v3[:, 0], np.abs(v3[:, 1]), "o-", label="volume")
    ax3.errorbar(v3[:, 0], np.abs(v3[:, 2]), yerr=v3[:, 3], fmt="s-", label="area (Crofton, 8 rotations)")
    ax3.errorbar(v3[:, 0], np.abs(v3[:, 4]), yerr=v3[:, 5], fmt="^-", label="H (slice chi, 8 rotations)")
    ax3.set_xscale("log")
    ax3.set_yscale("log")
    ax3.loglog(v3[:, 0], 0.3 * v3[:, 0], "k:", lw=0.8, label="~ h")
    ax3.set_xlabel("grid spacing h")
    ax3.set_ylabel("relative error")
    ax3.set_title("3D: 14 balls R = 0.45, free space")
    ax3.legend(fontsize=8)
p2 = np.array(p2)
if len(p2):
    ax2.loglog(p2[:, 0], np.abs(p2[:, 1]), "o-", label="area")
    ax2.loglog(p2[:, 0], np.abs(p2[:, 2]), "s-", label="perimeter (Crofton, 32 directions)")
    ax2.loglog(p2[:, 0], 0.75 * p2[:, 0], "k:", lw=0.8, label="~ h")
    ax2.set_xlabel("grid spacing h")
    ax2.set_ylabel("relative error")
    ax2.set_title("2D: 40 discs R = 0.62, free space")
    ax2.legend(fontsize=8)
fig.tight_layout()
fig.savefig(os.path.join(args.img, "minkowski-voxel.png"), dpi=110)

if args.lj_csv and not args.only_voxel:
    t = np.genfromtxt(args.lj_csv, delimiter=",", names=True)
    fig, axes = plt.subplots(1, 4, figsize=(15, 3.8))
    for nu, ax in enumerate(axes):
        ok = np.isfinite(t[f"vbar{nu}"])
        ax.errorbar(t["radius"][ok], t[f"vbar{nu}"][ok], yerr=t[f"vbar{nu}_se"][ok], fmt="o", ms=3,
                    label="average, then invert")
        ax.plot(t["radius"][ok], t[f"vbar{nu}_invert_then_average"][ok], "x", ms=4, label="invert, then average")
        ax.plot(t["radius"], t[f"vbar{nu}_gauss"], "k-", label="Gaussian approximation")
        ax.axhline(0, color="0.7", lw=0.5)
        ax.set_xlabel("R / sigma")
        ax.set_title(f"vbar{nu}")
        lim = np.nanmax(np.abs(t[f"vbar{nu}"][ok][: max(1, int(ok.sum() * 0.8))])) * 1.5
        ax.set_ylim(-lim, lim)
    axes[0].legend(fontsize=8)
    fig.suptitle("LJ fluid, rho = 0.30, T = 1.25 (near the critical point): effective functionals")
    fig.tight_layout()
    fig.savefig(os.path.join(args.img, "minkowski-lj.png"), dpi=110)
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for nu in range(4):
        ax.plot(t["radius"], t[f"phi{nu}"], "o", ms=3, label=f"phi{nu} LJ")
        ax.plot(t["radius"], t[f"boolean_phi{nu}"], "k-", lw=0.7)
    ax.set_xlabel("R / sigma")
    ax.set_title("LJ rho = 0.30, T = 1.25: phi_nu; lines: Boolean model")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(args.img, "minkowski-lj-phi.png"), dpi=110)
print("figures written to", args.img)
