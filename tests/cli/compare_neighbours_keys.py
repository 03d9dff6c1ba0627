#!/usr/bin/python3
"""`modmd compare neighbours` on scenes whose [neighbours] has the keys of one finder.

Each finder under test replaces the scene's [neighbours]: brute force gets none of the cell
list's keys (skin, cell_size, ...), a cell list keeps the scene's cell-list keys with the geometry
and mode under test. What is checked:
  - a realistic cell-list scene (skin, cell_size, sort_every, rebuild, geometry, mode given)
    compares: exit status 0, one row per finder, geometry and mode, the same pairs everywhere;
  - the scene's cell-list keys reach the cell-list rows: a larger cell_size (--set) gives fewer
    cells in every cell-list row;
  - a brute-force scene compares too (the cell lists take their defaults).

Usage: compare_neighbours_keys.py MODMD --work DIR     (Debian's /usr/bin/python3)
"""
import argparse
import csv
import os
import subprocess
import sys

ap = argparse.ArgumentParser()
ap.add_argument("modmd")
ap.add_argument("--work", required=True)
a = ap.parse_args()
os.makedirs(a.work, exist_ok=True)

SCENE = """\
[system]
dimension = 3
seed = 3
[[init]]
plugin = "lattice"
lattice = "fcc"
cells = [5, 5, 5]
density = 0.8442
[[init]]
plugin = "maxwell-boltzmann"
temperature = 1.44
[neighbours]
{neighbours}
[[force]]
plugin = "lennard-jones"
cutoff = 2.5
[integrator]
plugin = "velocity-verlet"
dt = 0.005
[[analyzer]]
plugin = "thermo"
every = 10
[output]
file = "never-written.h5"
[run]
steps = 100
"""
CELL_LIST = SCENE.format(neighbours="""plugin = "cell-list"
skin = 0.4
cell_size = 0.5
sort_every = 10
rebuild = "half-skin"
geometry = "hex-prism"
mode = "verlet"
""")
BRUTE = SCENE.format(neighbours='plugin = "brute-force"')
GEOMETRIES = ["cubic", "hex-prism", "truncated-octahedral"]
failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def compare(name, text, *extra):
    scene = os.path.join(a.work, name + ".toml")
    table = os.path.join(a.work, name + ".csv")
    with open(scene, "w") as f:
        f.write(text)
    if os.path.exists(table):
        os.remove(table)
    p = subprocess.run([a.modmd, "compare", "neighbours", scene, "--repeat", "1", "--steps", "2", "--csv", table,
                        *extra], capture_output=True, text=True, cwd=a.work)
    print(p.stdout)
    check(p.returncode == 0, f"{name}: exit status 0 (got {p.returncode}: {p.stderr.strip()})")
    if p.returncode != 0:
        return []
    rows = list(csv.DictReader(open(table)))
    combos = {(r["finder"], r["geometry"], r["mode"]) for r in rows}
    want = {("brute-force", "-", "-")} | {("cell-list", g, m) for g in GEOMETRIES for m in ("verlet", "cells")}
    check(combos == want, f"{name}: one row per finder, geometry and mode")
    pairs = {r["pairs_per_particle"] for r in rows}
    check(len(pairs) == 1 and float(next(iter(pairs))) > 0, f"{name}: every finder found the same pairs {pairs}")
    check(not os.path.exists(os.path.join(a.work, "never-written.h5")), f"{name}: no output file written")
    return rows


def cells(rows):
    return {(r["geometry"], r["mode"]): int(r["cells"]) for r in rows if r["finder"] == "cell-list"}


fine = cells(compare("cell-list", CELL_LIST))
coarse = cells(compare("cell-list-coarse", CELL_LIST, "--set", "neighbours.cell_size=1.0"))
check(len(fine) == 6 and fine.keys() == coarse.keys() and all(coarse[k] < fine[k] for k in fine),
      f"the scene's cell_size reaches the cell-list rows: cells {fine} (0.5) vs {coarse} (1.0)")
compare("brute-force", BRUTE)

print(f"{len(failures)} checks failed" if failures else "all checks passed")
sys.exit(1 if failures else 0)
