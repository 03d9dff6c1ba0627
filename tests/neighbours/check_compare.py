"""`modmd compare neighbours`: for a 2D and a 3D scene, every finder/geometry/mode row is present
with the documented CSV columns, every one found the same pairs per particle as brute force, no
finder examined fewer candidates than there are pairs, and a PNG is drawn."""
import csv
import os
import subprocess
import sys

modmd = sys.argv[1]
SCENE = """
[system]
dimension = {dim}
[[init]]
plugin = "lattice"
lattice = "{lattice}"
cells = {cells}
density = 0.5
[[init]]
plugin = "maxwell-boltzmann"
temperature = 1.0
[neighbours]
plugin = "cell-list"
[[force]]
plugin = "lennard-jones"
cutoff = 2.0
[integrator]
plugin = "velocity-verlet"
dt = 0.001
[run]
steps = 5
"""
COLUMNS = "finder,geometry,mode,cells,candidates_per_particle,pairs_per_particle,build_s,force_s,step_s,mem_bytes"
failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


for dim, lattice, cells, geoms in [(2, "hexagonal", "[30, 18]", ["square", "hexagonal", "triangular"]),
                                   (3, "fcc", "[7, 7, 7]", ["cubic", "hex-prism", "truncated-octahedral"])]:
    with open(f"nb{dim}.toml", "w") as f:
        f.write(SCENE.format(dim=dim, lattice=lattice, cells=cells))
    for ext in ("csv", "png"):
        if os.path.exists(f"nb{dim}.{ext}"):
            os.remove(f"nb{dim}.{ext}")
    p = subprocess.run([modmd, "compare", "neighbours", f"nb{dim}.toml", "--repeat", "1", "--steps", "3",
                        "--csv", f"nb{dim}.csv", "--plot", f"nb{dim}.png"], capture_output=True, text=True)
    print(p.stdout)
    check(p.returncode == 0, f"{dim}D: compare neighbours exits 0 ({p.stderr.strip()})")
    with open(f"nb{dim}.csv") as f:
        header = f.readline().strip()
    check(header.startswith(COLUMNS), f"{dim}D: CSV columns in the documented order")
    rows = list(csv.DictReader(open(f"nb{dim}.csv")))
    combos = {(r["finder"], r["geometry"], r["mode"]) for r in rows}
    want = {("brute-force", "-", "-")} | {("cell-list", g, m) for g in geoms for m in ("verlet", "cells")}
    check(combos == want, f"{dim}D: one row per finder, geometry and mode")
    pairs = {r["pairs_per_particle"] for r in rows}
    check(len(pairs) == 1 and float(pairs.pop()) > 0, f"{dim}D: every finder found the same pairs")
    # (the expectation assumes uniform random points;
    # plugins/neighbours/cell-list/tests/test_cell_geometries.cpp checks it to 3 % there. On a
    # lattice only the ordering is certain.)
    for r in rows:
        m, p_ = float(r["candidates_per_particle"]), float(r["pairs_per_particle"])
        check(m >= p_ and float(r["expected_candidates_per_particle"]) > 0,
              f"{dim}D {r['finder']} {r['geometry']} {r['mode']}: candidates {m:.1f} >= pairs {p_:.1f}")
    check(os.path.getsize(f"nb{dim}.png") > 10000, f"{dim}D: bar chart written")
print(f"{len(failures)} checks failed" if failures else "all compare-neighbours checks passed")
sys.exit(1 if failures else 0)
