"""modmd plot's layout, from its functions (not its pixels), on an output file built here.

The file has the observables of the wet-granular example: thermo's energies, the bridges
analyzer's energy books and bridge-length histogram (with its bin centres), a plain series, and
one-sample results (diffusion coefficients, one with an error). Checks: the energies and the
energy books each share one panel; the histogram is a histogram panel over its bin centres (not
the bin index), drawn at the samples nearest the chosen times; the one-sample results are one
table with their values, errors and units; the grid is about square with at most 4 columns and
the figure 400 x 300 px per panel unless given; `modmd plot` writes a PNG of that size and
refuses --columns 0.
"""
import os
import subprocess
import sys

import h5py
import numpy as np

modmd, tools = sys.argv[1], sys.argv[2]
sys.path.insert(0, tools)
import modmd_plot as mp  # noqa: E402

failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def series(f, name, values, times, unit=""):
    g = f.create_group(f"observables/{name}")
    g["value"] = np.asarray(values, float)
    g["time"] = np.asarray(times, float)
    g["step"] = (np.asarray(times) * 100).astype(np.int64)
    if unit:
        g["value"].attrs["unit"] = unit
    return g


t = np.arange(11) * 0.5
with h5py.File("layout.h5", "w") as f:
    for n in ("kinetic_energy", "potential_energy", "total_energy", "bridge_energy", "dissipated_energy",
              "energy_balance"):
        series(f, n, np.cos(t), t, "energy")
    series(f, "temperature", np.sin(t), t, "energy")
    hist = np.arange(11)[:, None] * np.ones((11, 8))
    series(f, "bridge_length_histogram", hist, t)
    series(f, "bridge_length_bins", [0.5 + np.arange(8) / 16], [0.0])
    series(f, "diffusion_msd", [0.125], [5.0], "length^2/time")["error"] = 0.0  # as a run writes for one sample
    g = series(f, "diffusion_abs", [0.25], [5.0], "length^2/time")
    g["error"] = 0.01

f = h5py.File("layout.h5", "r")
names = mp.observables(f)
panels = mp.plan_panels(f, names)
kinds = [(p.kind, p.title) for p in panels]
print(kinds)
by_title = {p.title: p for p in panels}
check("energies" in by_title and by_title["energies"].names == ["kinetic_energy", "potential_energy",
                                                                 "total_energy"],
      "kinetic, potential and total energy share one panel")
check("energy books" in by_title and by_title["energy books"].names == ["kinetic_energy", "bridge_energy",
                                                                         "dissipated_energy", "energy_balance"],
      "K, U_b, E_diss and their balance share one panel")
check(all(p.title not in ("potential_energy", "bridge_energy") for p in panels), "grouped series get no panel of their own")
check(("series", "temperature") in kinds, "an ungrouped series gets its own panel")
h = by_title.get("bridge_length_histogram")
check(h is not None and h.kind == "histogram" and h.bins == "bridge_length_bins",
      "the bridge-length histogram is a histogram panel over bridge_length_bins")
check("bridge_length_bins" not in by_title and not any("bridge_length_bins" in p.names for p in panels),
      "the bin centres are no panel of their own")
tables = [p for p in panels if p.kind == "table"]
check(len(tables) == 1 and tables[0].names == ["diffusion_abs", "diffusion_msd"] and panels[-1] is tables[0],
      "the one-sample results are one table, last")
rows = mp.table_rows([("layout.h5", f)], tables[0].names)
check(rows == [["diffusion_abs", "0.25 +- 0.01", "length^2/time"], ["diffusion_msd", "0.125", "length^2/time"]],
      f"table rows: value, the error where the file has one above 0, unit ({rows})")
check(mp.sample_rows(t, None) == [0, 5, 10], "histograms by default at the first, middle and last sample")
check(mp.sample_rows(t, [1.2, 4.9]) == [2, 10], "histograms at the samples nearest the chosen times")

check(len(panels) == 5 and mp.grid_shape(len(panels)) == (2, 3), "5 panels: 2 rows x 3 columns")
check(mp.grid_shape(23) == (6, 4), "23 panels (the wet-granular example before grouping): 6 x 4, not 23 x 1")
check(mp.grid_shape(1) == (1, 1) and mp.grid_shape(2) == (1, 2) and mp.grid_shape(16) == (4, 4),
      "1, 2, 16 panels: 1x1, 1x2, 4x4")
check(mp.grid_shape(5, columns=1) == (5, 1) and mp.grid_shape(3, columns=8) == (1, 3), "--columns, capped at the panels")
check(mp.figure_px(6, 4) == (1600, 1800) and mp.figure_px(2, 3, 900, None) == (900, 600),
      "400 x 300 px per panel unless the width/height is given")
f.close()

p = subprocess.run([modmd, "plot", "layout.h5", "-o", "layout.png"], capture_output=True, text=True)
from PIL import Image  # noqa: E402

ok = p.returncode == 0 and os.path.exists("layout.png")
check(ok and Image.open("layout.png").size == (1200, 600), "modmd plot: a 1200 x 600 PNG for 2 x 3 panels")
p = subprocess.run([modmd, "plot", "layout.h5", "--times", "1", "--columns", "2", "-o", "layout2.png"],
                   capture_output=True, text=True)
check(p.returncode == 0 and Image.open("layout2.png").size == (800, 900), "--columns 2: 3 x 2 panels, 800 x 900")
p = subprocess.run([modmd, "plot", "layout.h5", "--columns", "0"], capture_output=True, text=True)
check(p.returncode == 2 and "--columns" in p.stderr, "--columns 0 is refused")

if failures:
    print(f"{len(failures)} check(s) failed")
    sys.exit(1)
print("all checks passed")
