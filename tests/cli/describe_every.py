#!/usr/bin/python3
"""`modmd describe` of an analyzer prints the `every` key with the default a scene gets.

A scene whose [[analyzer]] has no `every` is run for 0 steps; the resolved scene in its output
(/parameters/scene) carries the default the core filled in, and `modmd describe thermo` must
print that default on its `every` line.

Usage: describe_every.py MODMD --work DIR     (Debian's /usr/bin/python3)
"""
import argparse
import os
import re
import subprocess
import sys

import h5py

ap = argparse.ArgumentParser()
ap.add_argument("modmd")
ap.add_argument("--work", required=True)
a = ap.parse_args()
os.makedirs(a.work, exist_ok=True)
scene = os.path.join(a.work, "every.toml")
out = os.path.join(a.work, "every.h5")
with open(scene, "w") as f:
    f.write("""[system]
dimension = 3
[[init]]
plugin = "lattice"
lattice = "sc"
cells = [3, 3, 3]
density = 0.5
[[analyzer]]
plugin = "thermo"
[run]
steps = 0
""")
failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


r = subprocess.run([a.modmd, "run", scene, "-o", out, "--overwrite", "-q"], capture_output=True, text=True)
check(r.returncode == 0, f"the scene runs ({r.stderr.strip()})")
with h5py.File(out, "r") as h:
    text = h["parameters/scene"][()]
    text = text.decode() if isinstance(text, bytes) else str(text)
m = re.search(r"^\s*every\s*=\s*(\d+)", text, re.M)
check(m is not None, "the resolved scene has the analyzer's every")
d = subprocess.run([a.modmd, "describe", "thermo"], capture_output=True, text=True)
line = re.search(r"^\s*every\s+integer\s+(\S+)", d.stdout, re.M)
check(d.returncode == 0 and line is not None, f"describe prints an every line:\n{d.stdout}")
if m and line:
    check(line.group(1) == m.group(1), f"describe's default {line.group(1)} is the scene's {m.group(1)}")
print(f"{len(failures)} checks failed" if failures else "all checks passed")
sys.exit(1 if failures else 0)
