#!/usr/bin/python3
"""Neighbour count N(r) of packings beside the reference structure of random close packings
(docs/packing.md, thesis Fig. 3.13 / Mason 1968). Reads H5MD files written with the packing
analyzer (positions, radii, box; neighbour_count from the analyzer).
usage: plot_reference.py OUT.png LABEL=FILE.h5 [LABEL=FILE.h5 ...]
Left: N(r) (analyzer curve) with the isostatic contact number 6 and Bernal & Mason's (1960,
Nature 188, 910) ~6.4 contacts per sphere of a dense random ball packing. Right: pair counts in
shells of 0.02 d divided by 4 pi r^2 dr rho (g(r), computed here from the positions) with the
split second peak positions sqrt(3) d and 2 d of Mason (1968, Nature 217, 733)."""
import sys

import h5py
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def gofr(x, R, L, dr=0.02, rmax=3.0):
    n = len(R)
    d = 2 * R.mean()
    edges = np.arange(0, rmax + dr / 2, dr)
    h = np.zeros(len(edges) - 1)
    near = []
    for i in range(0, n, 256):  # rows in chunks
        dx = x[i:i + 256, None, :] - x[None, :, :]
        dx -= L * np.round(dx / L)
        r = np.sqrt((dx ** 2).sum(-1)) / d
        h += np.histogram(r[r > 0], bins=edges)[0]
        near.append(r[(r > 0) & (r < 1.1)])
    rho = n / np.prod(L) * d ** 3
    mid = 0.5 * (edges[1:] + edges[:-1])
    return mid, h / n / (4 * np.pi * mid ** 2 * dr * rho), np.sort(np.concatenate(near)), n


out = sys.argv[1]
fig, (a1, a3, a2) = plt.subplots(1, 3, figsize=(15, 4))
for arg in sys.argv[2:]:
    label, path = arg.rsplit("=", 1)
    with h5py.File(path, "r") as f:
        r = f["observables/neighbour_count_r/value"][0]
        nc = f["observables/neighbour_count/value"][0]
        phi = f["observables/packing_fraction/value"][0]
        x = f["particles/all/position/value"][-1]
        R = f["particles/all/radius/value"][-1]
        L = np.diag(f["particles/all/box/edges/value"][-1])
    a1.plot(r, nc, label=f"{label} (phi = {phi:.4f})")
    m, g, near, n = gofr(x, R, L)
    a2.plot(m, g, label=label)
    gap = np.maximum(near - 1, 1e-16)
    a3.step(gap, np.arange(1, len(gap) + 1) / n, where="post", label=label)
    print(f"{label}: N(r) passes 6 at r = {near[6 * n]:.5f} d, 6.4 at r = {near[int(6.4 * n)]:.5f} d, "
          + ", ".join(f"N({t} d) = {np.searchsorted(near, t) / n:.3f}" for t in (1.000001, 1.01, 1.05)))
    print("   "
          + ", ".join(f"N({t:.2f} d) = {nc[np.argmin(abs(r - t))]:.2f}" for t in (1.02, 1.04, 1.1, 1.2, 1.5, 2.0)))
    for lo, hi in ((1.70, 1.76), (1.80, 1.86), (1.96, 2.0), (2.0, 2.04)):
        sel = (m > lo) & (m < hi)
        print(f"   g({lo:.2f}..{hi:.2f} d) = {g[sel].mean():.3f}")
a1.axhline(6, color="k", ls="--", lw=0.8, label="isostatic, 6 per non-rattler")
a1.axhline(6.4, color="tab:red", ls=":", lw=1.2, label="Bernal & Mason 1960: ~6.4 contacts")
a1.set_xlim(0.9, 2.0)
a1.set_ylim(0, 45)
a1.set_xlabel("r / mean diameter")
a1.set_ylabel("N(r): mean number of centres within r")
a1.grid(alpha=0.3)
a1.legend(fontsize=8)
for v, t, y in ((np.sqrt(3), "sqrt(3) d", 2.7), (2.0, "2 d", 2.4)):
    a2.axvline(v, color="tab:red", ls=":", lw=1.2)
    a2.text(v + 0.01, y, t, color="tab:red", fontsize=8)
a3.axhline(6, color="k", ls="--", lw=0.8, label="isostatic 6")
a3.axhline(6.4, color="tab:red", ls=":", lw=1.2, label="Bernal & Mason 1960: ~6.4")
a3.set_xscale("log")
a3.set_xlim(1e-16, 0.1)
a3.set_ylim(0, 10)
a3.set_xlabel("r / mean diameter - 1 (gap)")
a3.set_ylabel("N(r) near contact (from positions)")
a3.grid(alpha=0.3)
a3.legend(fontsize=8)
a2.set_xlim(0.9, 3.0)
a2.set_ylim(0, 3)
a2.set_xlabel("r / mean diameter")
a2.set_ylabel("g(r) (shells of 0.02 d)")
a2.grid(alpha=0.3)
a2.legend(fontsize=8, loc="lower right")
fig.tight_layout()
fig.savefig(out, dpi=120)
