#!/usr/bin/python3
"""`modmd run --step-times FILE`: the wall-clock time of the step loop's start and of every step.

What is checked, against the run itself (its summary line and its own clock):
  - a header line, then one line per step: the step before the first (loop start), then every
    step in order, each with a Unix time that never decreases;
  - the span from the first to the last line is the step loop's wall time of the summary line
    (within 5 ms, of a loop of ~0.2 s: the summary's clock starts right after the first line
    and stops right after the last), and the times lie within this script's clock around the run;
  - the summary's split of the loop (neighbour lists, forces, the rest) covers the loop alone;
  - a continued run (--continue) starts its lines at the checkpoint's step;
  - a file that cannot be written is an error (exit status 2) that names the file and writes
    no output file.

Usage: step_times.py MODMD --work DIR     (Debian's /usr/bin/python3)
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import time

SCENE = """\
[system]
dimension = 3
seed = 5

[[init]]
plugin = "lattice"
lattice = "fcc"
cells = [6, 6, 6]
density = 0.8442

[[init]]
plugin = "maxwell-boltzmann"
temperature = 1.44

[neighbours]
plugin = "cell-list"

[[force]]
plugin = "lennard-jones"

[integrator]
plugin = "velocity-verlet"
dt = 0.005

[[analyzer]]
plugin = "thermo"
every = 10

[output]
file = "out.h5"
checkpoint_every = 100

[run]
steps = 200
"""

failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def read_times(path):
    with open(path) as f:
        lines = f.read().splitlines()
    check(lines and lines[0].startswith("#"), f"{path}: a header line")
    rows = [l.split() for l in lines[1:]]
    return [int(r[0]) for r in rows], [float(r[1]) for r in rows]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("modmd")
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    os.chdir(a.work)
    with open("scene.toml", "w") as f:
        f.write(SCENE)

    before = time.time()
    r = subprocess.run([a.modmd, "run", "scene.toml", "--step-times", "t1.txt"], capture_output=True, text=True)
    after = time.time()
    check(r.returncode == 0, f"run with --step-times exits 0 ({r.returncode}: {r.stderr.strip()})")
    steps, t = read_times("t1.txt")
    check(steps == list(range(0, 201)), f"lines for the loop start (step 0) and steps 1 ... 200 in order ({steps[:3]} ... {steps[-2:]})")
    check(all(b >= a_ for a_, b in zip(t, t[1:])), "the times never decrease")
    check(before <= t[0] and t[-1] <= after, f"the times lie within the run as seen from outside ({before:.3f} <= {t[0]:.3f}, {t[-1]:.3f} <= {after:.3f})")
    m = re.search(r"in ([0-9.]+) s", r.stdout)
    loop = float(m.group(1)) if m else -1.0
    check(m is not None and abs((t[-1] - t[0]) - loop) < 0.005,
          f"first to last line {t[-1] - t[0]:.4f} s = the summary's step-loop time {loop:.3f} s (within 5 ms)")

    # the summary's split of the loop: the list and the forces measured inside it (the first
    # build with its stencil setup and step 0's evaluation come before the loop: counting them
    # would leave "the rest" negative), the rest the difference
    m = re.search(r"step loop: neighbour lists ([0-9.]+) s, forces ([0-9.]+) s, the rest (-?[0-9.]+) s", r.stdout)
    check(m is not None, "the summary splits the step loop into neighbour lists, forces and the rest")
    if m:
        nb, fo, rest = (float(g) for g in m.groups())
        check(nb > 0 and fo > 0 and rest >= 0 and nb + fo <= loop + 0.002,
              f"the split is of the loop alone: {nb} + {fo} + {rest} s within the loop's {loop} s, each part > 0")

    # a continued run: extend the finished one to 240 steps; its lines start at its checkpoint (200)
    r = subprocess.run([a.modmd, "run", "--continue", "out.h5", "--set", "run.steps=240", "--step-times", "t2.txt"],
                       capture_output=True, text=True)
    check(r.returncode == 0, f"continued run exits 0 ({r.returncode}: {r.stderr.strip()})")
    steps, t = read_times("t2.txt")
    check(steps == list(range(200, 241)), f"continued: lines for steps 200 (loop start) ... 240 ({steps[:2]} ... {steps[-1:]})")

    # an unwritable file: exit 2 before anything runs, the message names the file
    r = subprocess.run([a.modmd, "run", "scene.toml", "-o", "bad.h5", "--step-times", "no-such-dir/t.txt"],
                       capture_output=True, text=True)
    check(r.returncode == 2, f"an unwritable --step-times file: exit status 2 ({r.returncode})")
    check("no-such-dir/t.txt" in r.stderr and "--step-times" in r.stderr, f"the error names the option and the file ({r.stderr.strip()})")
    check(not os.path.exists("bad.h5"), "no output file is written")

    print(f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
