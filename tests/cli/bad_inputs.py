#!/usr/bin/python3
"""Hostile input files and huge scenes through the modmd command line.

Every case starts `modmd run` and/or `modmd validate` on a bad input in a fresh directory and
checks the exit status and the message (which file, what is wrong). A reader that blocks would
hang the test: every command runs under a timeout, and a timeout is a failure.
  * the scene is a FIFO, /dev/zero, a directory, a regular file over the 16 MiB limit;
  * the from-file input is a FIFO (extended XYZ and H5MD);
  * validate of a billion particles: within a few seconds and a few MB (peak RSS measured with
    wait4; an address-space limit makes a regression fail fast instead of swapping);
  * validate of a large scene (no particles created) still finds a box too small for the cutoff
    and an infinite time step;
  * an extended-XYZ input with a position far outside the box: refused, also with wrap = true
    (too far to wrap); positions just outside: refused without wrap, wrapped with it (the output
    holds them in the box, with the image counters);
  * huge and dilute boxes (1e4 with a few particles, 1e40, fcc at density 1e-100, an XYZ Lattice
    of 1e300 in 3D and 2D): valid, and run by cell-list within the timeout and 1 GB of address
    space to the energies brute-force gets; a particle at 1e308 on an open axis: a failed run
    naming it.

Usage: bad_inputs.py MODMD --work DIR
Run by Debian's /usr/bin/python3 (it has h5py).
"""
import argparse
import os
import re
import resource
import shutil
import subprocess
import sys
import time

import h5py

from bad_scenes import SCENE, at, edit
from cli_common import run_cases

TIMEOUT = 20  # seconds per command; a blocked reader fails the case
FAILURES = []

LATTICE = 'plugin = "lattice"\nlattice = "fcc"\ncells = [4, 4, 4]\ndensity = 0.8\n'


def scene(init, init_keys):
    """bad_scenes.py's valid LJ scene with another [[init]] entry."""
    return edit(LATTICE, f'plugin = "{init}"\n{init_keys}\n')


class Case:
    def __init__(self, args, name):
        self.name = name
        self.modmd = args.modmd
        self.cwd = os.path.join(args.work, name)
        shutil.rmtree(self.cwd, ignore_errors=True)
        os.makedirs(self.cwd)
        self.problems = []

    def path(self, name):
        return os.path.join(self.cwd, name)

    def write(self, name, text):
        with open(self.path(name), "w") as f:
            f.write(text)

    def cmd(self, *args, as_limit=None):
        """Runs modmd (as_limit: its address-space limit in bytes); returns (exit status, stdout,
        stderr, seconds) or None."""
        def limit():
            if as_limit:
                resource.setrlimit(resource.RLIMIT_AS, (as_limit, as_limit))
        t0 = time.monotonic()
        p = subprocess.Popen([self.modmd, *args], cwd=self.cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, preexec_fn=limit)
        try:
            out, err = p.communicate(timeout=TIMEOUT)
        except subprocess.TimeoutExpired:
            p.kill()
            p.communicate()
            self.problems.append(f"modmd {' '.join(args)}: no answer within {TIMEOUT} s (blocked?)")
            return None
        return p.returncode, out, err, time.monotonic() - t0

    def expect(self, args, code, stderr=(), stdout=(), **kw):
        r = self.cmd(*args, **kw)
        if r is None:
            return None
        status, out, err, _ = r
        label = "modmd " + " ".join(args)
        n = len(self.problems)
        if status != code:
            self.problems.append(f"{label}: exit status {status}, expected {code}")
        for p in stderr:
            if not re.search(p, err, re.M):
                self.problems.append(f"{label}: stderr does not match {p!r}")
        for p in stdout:
            if not re.search(p, out, re.M):
                self.problems.append(f"{label}: stdout does not match {p!r}")
        if len(self.problems) > n:
            self.problems.append(f"  stderr was:\n       | " + "\n       | ".join(err.splitlines()[:20]) +
                                 "\n     stdout was:\n       | " + "\n       | ".join(out.splitlines()[:20]))
        return r

    def run_and_validate(self, scene_file, code, stderr=()):
        self.expect(["run", scene_file, "-q", "-o", "OUT.h5"], code, stderr)
        self.expect(["validate", scene_file], code, stderr)
        if code != 0 and os.path.exists(self.path("OUT.h5")):
            self.problems.append("a refused input left OUT.h5")


CASES = []


def case(fn):
    CASES.append(fn)
    return fn


def not_regular(what):
    return rf"cannot read the scene file: is {re.escape(what)}, not a regular file$"


@case
def fifo_scene(args):
    c = Case(args, "fifo-scene")
    os.mkfifo(c.path(SCENE))  # nobody ever writes to it: opening it to read would block
    c.run_and_validate(SCENE, 2, [r"^scene\.toml: error: " + not_regular("a FIFO (named pipe)")])
    return c


@case
def device_scene(args):
    c = Case(args, "device-scene")
    c.run_and_validate("/dev/zero", 2, [r"^/dev/zero: error: " + not_regular("a character device")])
    return c


@case
def directory_scene(args):
    c = Case(args, "directory-scene")
    os.mkdir(c.path(SCENE))
    c.run_and_validate(SCENE, 2, [r"^scene\.toml: error: " + not_regular("a directory")])
    return c


@case
def oversized_scene(args):
    c = Case(args, "oversized-scene")
    with open(c.path(SCENE), "wb") as f:
        f.truncate(17 << 20)  # a sparse regular file of 17 MiB
    c.run_and_validate(SCENE, 2, [r"^scene\.toml: error: cannot read the scene file: is 17825792 bytes long; "
                                         r"the limit is 16777216 bytes$"])
    return c


@case
def fifo_from_file(args):
    c = Case(args, "fifo-from-file")
    for name in ("conf.xyz", "conf.h5"):
        os.mkfifo(c.path(name))
        text = scene("from-file", f'path = "{name}"')
        c.write(SCENE, text)
        c.run_and_validate(SCENE, 2, [at(text, "path", "value") + r"init\[0\] \(from-file\): 'path': cannot open "
                                      rf"'{re.escape(name)}' \(relative to the working directory .*\): is a FIFO "
                                      r"\(named pipe\), not a regular file$"])
    return c


@case
def validate_a_billion_particles(args):
    c = Case(args, "validate-a-billion-particles")
    c.write("small.toml", scene("random", "count = 1000\ndensity = 0.8"))
    c.write("huge.toml", scene("random", "count = 1000000000\ndensity = 0.8"))
    small = c.expect(["validate", "small.toml"], 0, stdout=[r"^small\.toml: valid$"])
    usage0 = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    # 1 GB of address space: creating the particles (3.2 GB) fails at once instead of swapping
    huge = c.expect(["validate", "huge.toml"], 0, stdout=[r"^huge\.toml: valid \(1000000000 particles, checked without "
                                                          r"creating them;"], as_limit=1 << 30)
    usage1 = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    if small and huge:
        if huge[3] > 5.0:
            c.problems.append(f"validate of 1e9 particles took {huge[3]:.2f} s (at most 5 s)")
        # RUSAGE_CHILDREN is the largest peak of all children so far: it may grow by what the
        # huge validate took beyond every earlier child
        if usage1 - usage0 > 30_000:
            c.problems.append(f"validate of 1e9 particles: peak RSS {usage1} kB, {usage1 - usage0} kB above the "
                              f"earlier commands' (at most 30 MB more)")
    # the plans are checked: the same scene with an infinite time step or another 3.2e6 particles in
    # a box too thin for the cutoff is refused without creating any particle
    c.expect(["validate", "huge.toml", "--set", "integrator.dt=inf"], 2, [r"'dt' must be finite, got inf$"],
             as_limit=1 << 30)
    c.write("thin.toml", scene("lattice", 'lattice = "fcc"\ncells = [2, 2, 200000]\ndensity = 0.8'))
    c.expect(["validate", "thin.toml"], 2,
             [r"^thin\.toml:\d+:\d+: error: \[neighbours\] \(cell-list\): the periodic box is 3\.4\d* long along axis "
              r"x, shorter than twice the list radius \(5\.6\)"], as_limit=1 << 30)
    return c


XYZ = 'Lattice="10 0 0 0 10 0 0 0 10" Properties=species:S:1:pos:R:3'


@case
def xyz_positions_outside_the_box(args):
    c = Case(args, "xyz-positions-outside-the-box")
    # far outside: wrapped, 1e17 would be any point of the box (it was E = 4e20 per particle)
    c.write("far.xyz", f"3\n{XYZ}\nA 1 1 1\nA 5 5 5\nA 1e17 2 2\n")
    text = scene("from-file", 'path = "far.xyz"')
    c.write(SCENE, text)
    c.run_and_validate(SCENE, 2, [at(text, "path", "value") + r"init\[0\] \(from-file\): 'path': far\.xyz:5: "
                                  r"particle 2 is outside the box: x = 1e\+17 is not in \[0, 10\) \(a periodic axis\); "
                                  r"set wrap = true to wrap positions into the box$"])
    c.write("wrap.toml", scene("from-file", 'path = "far.xyz"\nwrap = true'))
    c.run_and_validate("wrap.toml", 2, [r"far\.xyz:5: particle 2: x = 1e\+17 is 1e\+16 box lengths from the box, too "
                                        r"far to wrap \(its image counter would overflow\)$"])
    # just outside: refused, and with wrap = true wrapped, the image counters counting the crossings
    c.write("near.xyz", f"3\n{XYZ}\nA 1 1 1\nA 5 5 5\nA -3 12 10\n")
    c.write("near.toml", scene("from-file", 'path = "near.xyz"'))
    c.run_and_validate("near.toml", 2, [r"near\.xyz:5: particle 2 is outside the box: x = -3 is not in \[0, 10\)"])
    c.write("near-wrap.toml", scene("from-file", 'path = "near.xyz"\nwrap = true'))
    c.expect(["run", "near-wrap.toml", "-q", "-o", "OUT.h5"], 0)
    if os.path.exists(c.path("OUT.h5")):
        with h5py.File(c.path("OUT.h5"), "r") as f:
            x = f["particles/all/position/value"][0].tolist()
            image = f["particles/all/image/value"][0].tolist()
            complete = int(f.attrs["complete"])
        if complete != 1 or x[2] != [7.0, 2.0, 0.0] or image[2] != [-1, 1, 1] or image[:2] != [[0] * 3] * 2:
            c.problems.append(f"near-wrap: complete = {complete}, step-0 positions {x}, images {image}; expected "
                              f"particle 2 at [7, 2, 0] with images [-1, 1, 1]")
    else:
        c.problems.append("near-wrap: no OUT.h5")
    return c


def lj_scene(init, box="", dimension=3):
    """bad_scenes.py's valid LJ scene with the [[init]] entry (or entries) `init`, a [box]
    section (its keys) and the dimension."""
    s = edit(LATTICE, init)
    if box:
        s = edit("[run]", f"[box]\n{box}\n\n[run]", s)
    return edit("dimension = 3", f"dimension = {dimension}", s)


def with_finder(text, finder):
    """The scene with its cell-list replaced by `finder`."""
    return edit('plugin = "cell-list"\nskin = 0.3\n', f'plugin = "{finder}"\n', text)


# Boxes that validate accepts and that need far more cells of r/3 than the cap allows, or cells
# whose lengths squared overflow: each scene has a pair within the cutoff near the origin (in
# the 1e4 box also one across its face x = 0). Scene, extra files.
PAIR = "1, 1, 1, 1.9, 1.4, 1"
XYZ_1E300 = "big.xyz"
DILUTE = {
    "box-1e4": (lj_scene(f'plugin = "particles"\npositions = [{PAIR}, 0.5, 3, 3, 9999.5, 3, 3, 5000, 3000, 6000]\n',
                         "lengths = [1e4, 7e3, 1.3e4]"), {}),
    "box-1e40": (lj_scene(f'plugin = "particles"\npositions = [{PAIR}, 4e39, 3e39, 1e39]\n',
                          "lengths = [1e40, 1e40, 1e40]"), {}),
    "fcc-density-1e-100": (lj_scene('plugin = "lattice"\nlattice = "fcc"\ncells = [2, 2, 2]\ndensity = 1e-100\n\n'
                                    f'[[init]]\nplugin = "particles"\npositions = [{PAIR}]\n'), {}),
    "xyz-lattice-1e300": (lj_scene(f'plugin = "from-file"\npath = "{XYZ_1E300}"\n'),
                          {XYZ_1E300: '4\nLattice="1e300 0 0 0 1e300 0 0 0 1e300" Properties=species:S:1:pos:R:3\n'
                                      'A 1 1 1\nA 1.9 1.4 1\nA 5e299 5e299 5e299\nA 2e299 7e299 1e299\n'}),
    "xyz-lattice-1e300-2d": (lj_scene(f'plugin = "from-file"\npath = "{XYZ_1E300}"\n', dimension=2),
                             {XYZ_1E300: '3\nLattice="1e300 0 0 1e300" Properties=species:S:1:pos:R:2\n'
                                         'A 1 1\nA 1.9 1.4\nA 5e299 5e299\n'}),
}


@case
def huge_and_dilute_boxes(args):
    c = Case(args, "huge-and-dilute-boxes")
    # each command within TIMEOUT and 1 GB of address space; cell-list's energies are brute-force's
    for name, (text, files) in DILUTE.items():
        for f, content in files.items():
            c.write(f, content)
        c.write(f"{name}.toml", text)
        c.write(f"{name}-brute-force.toml", with_finder(text, "brute-force"))
        c.expect(["validate", f"{name}.toml"], 0, stdout=[rf"^{re.escape(name)}\.toml: valid"], as_limit=1 << 30)
        energies = {}
        for finder, scene_file in (("cell-list", f"{name}.toml"), ("brute-force", f"{name}-brute-force.toml")):
            out = f"{name}-{finder}.h5"
            r = c.expect(["run", scene_file, "-q", "-o", out], 0, as_limit=1 << 30)
            if r is None or r[0] != 0:
                continue  # (the problem is recorded)
            with h5py.File(c.path(out), "r") as h:
                if int(h.attrs["complete"]) != 1:
                    c.problems.append(f"{name}, {finder}: {out} is not complete")
                else:
                    energies[finder] = h["observables/potential_energy/value"][()].tolist()
        if len(energies) == 2:
            cl, bf = energies["cell-list"], energies["brute-force"]
            if len(cl) != len(bf) or any(abs(a - b) > 1e-12 * abs(b) for a, b in zip(cl, bf)) or not any(bf):
                c.problems.append(f"{name}: potential energy {cl} with cell-list, {bf} with brute-force (the same, "
                                  f"not all 0, expected)")
    return c


@case
def open_axis_beyond_the_cells(args):
    c = Case(args, "open-axis-beyond-the-cells")
    # a particle at 1e308 on an open axis: the grid's faces would not be finite doubles
    c.write(SCENE, lj_scene('plugin = "particles"\npositions = [1e308, 1, 1, 2, 2, 2]\n',
                            "lengths = [10, 10, 10]\nperiodic = [false, true, true]"))
    c.expect(["run", SCENE, "-q", "-o", "OUT.h5"], 1,
             [r"cell-list: a particle is at x = 1e\+308 on the open axis x; the cells cover positions within "
              r"\+-1\.12356e\+307$"], as_limit=1 << 30)
    if os.path.exists(c.path("OUT.h5")):
        with h5py.File(c.path("OUT.h5"), "r") as h:
            if int(h.attrs["complete"]) != 0:
                c.problems.append("the failed run left OUT.h5 marked complete")
    return c


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("modmd")
    ap.add_argument("--work", required=True)
    args = ap.parse_args()
    args.modmd = os.path.abspath(args.modmd)
    shutil.rmtree(args.work, ignore_errors=True)
    os.makedirs(args.work)
    return run_cases(CASES, args)


if __name__ == "__main__":
    sys.exit(main())
