#!/usr/bin/python3
"""Packing fraction and Q6 against the growth rate from the output of sweep.sh.
usage: sweep.sh BUILD N > sweep.txt; plot_sweep.py sweep.txt OUT.png"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

rows = [l.split() for l in open(sys.argv[1]) if l[:1].isdigit()]
g = [float(r[0]) for r in rows]
phi = [float(r[1]) for r in rows]
q6 = [float(r[3]) for r in rows]
fig, ax = plt.subplots(figsize=(6, 4))
ax.semilogx(g, phi, "o-", label="packing fraction")
ax.set_xlabel("growth rate (d diameter / dt, thermal speed 1)")
ax.set_ylabel("packing fraction at Z = 1e12")
ax2 = ax.twinx()
ax2.semilogx(g, q6, "s--", color="C1", label="Q6 (global)")
ax2.set_ylabel("Q6 (global)")
ax.grid(alpha=0.3)
fig.legend(loc="upper center")
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=120)
