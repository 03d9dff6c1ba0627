#!/usr/bin/python3
"""Neighbour-count curves (thesis Fig. 3.13) from packing analyzer output files.
usage: plot.py OUT.png LABEL=FILE.h5 (split at the last =) [LABEL=FILE.h5 ...]"""
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

out = sys.argv[1]
fig, ax = plt.subplots(figsize=(6, 4))
for arg in sys.argv[2:]:
    label, path = arg.rsplit("=", 1)
    with h5py.File(path, "r") as f:
        r = f["observables/neighbour_count_r/value"][0]
        n = f["observables/neighbour_count/value"][0]
        phi = f["observables/packing_fraction/value"][0]
    ax.plot(r, n, label=f"{label} (phi = {phi:.4f})")
    for x in (1.0, 1.05, 1.1, 1.2, 1.5):
        i = min(range(len(r)), key=lambda k: abs(r[k] - x))
        print(f"{label}: N(r <= {r[i]:.2f} d) = {n[i]:.3f}")
ax.set_xlabel("r / mean diameter")
ax.set_ylabel("mean number of centres within r")
ax.set_xlim(0.8, 1.6)
ax.set_ylim(0, 20)
ax.grid(alpha=0.3)
ax.legend()
fig.tight_layout()
fig.savefig(out, dpi=120)
