#!/usr/bin/python3
"""Broken scenes through the modmd command line.

Every case is run twice, as `modmd run scene.toml -q -o OUT.h5 [args]` and as
`modmd validate scene.toml [args]`, each in a fresh directory, and checked for:
  * the exit status (2: bad input, 1: the run failed, 0: fine),
  * regexes that stderr must match (which key / section / plugin is at fault, and where:
    scene.toml:LINE:COLUMN, or the --set option that introduced the problem),
  * "modmd: the scene has N problems:" agreeing with the number of diagnostics printed,
  * OUT.h5: absent, or present with root attribute complete = 0 (complete = 1 after a good run),
  * validate writing no .h5 file at all.

Usage: bad_scenes.py MODMD --plugin-root DIR --work DIR
Run by Debian's /usr/bin/python3 (it has h5py).
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
from types import SimpleNamespace

import h5py

from cli_common import run_cases

SCENE = "scene.toml"
OUT = "OUT.h5"

# A valid scene (checked by the "control" case). Every bad scene below is this one with one
# exact edit, so the edit is the only thing that can be wrong with it.
BASE = """\
[system]
dimension = 3
seed = 1

[[init]]
plugin = "lattice"
lattice = "fcc"
cells = [4, 4, 4]
density = 0.8

[neighbours]
plugin = "cell-list"
skin = 0.3

[[force]]
plugin = "lennard-jones"
cutoff = 2.5

[integrator]
plugin = "velocity-verlet"
dt = 0.005

[[analyzer]]
plugin = "thermo"
every = 5

[output]
trajectory_every = 5

[run]
steps = 10
"""

BASE_2D = """\
[system]
dimension = 2

[[init]]
plugin = "lattice"
lattice = "square"
cells = [4, 4]
density = 0.5

[[force]]
plugin = "only-3d"

[run]
steps = 0
"""


def edit(old, new, text=BASE):
    """text with `old` replaced by `new`; `old` must occur exactly once."""
    assert text.count(old) == 1, f"edit: {old!r} occurs {text.count(old)} times"
    return text.replace(old, new)


def at(text, needle, col=None, which=None):
    """Regex for the start of a diagnostic pointing at the line of `text` containing `needle`
    (which: index among several such lines; by default there must be exactly one).
    col: None (any column), an int, "key" (first non-blank character) or "value" (after '= ')."""
    lines = text.splitlines()
    hits = [i for i, l in enumerate(lines) if needle in l]
    if which is None:
        assert len(hits) == 1, f"at: {needle!r} is on {len(hits)} lines"
        which = 0
    line_no = hits[which]
    line = lines[line_no]
    if col == "key":
        col = len(line) - len(line.lstrip()) + 1
    elif col == "value":
        col = line.index("=") + 2
        while line[col - 1] == " ":
            col += 1
    c = r"\d+" if col is None else str(col)
    return rf"^{re.escape(SCENE)}:{line_no + 1}:{c}: error: "


def at_set(option):
    """Regex for the start of a diagnostic attributed to the option --set OPTION."""
    return rf"^--set {re.escape(option)}: error: "


AT_FILE = rf"^{re.escape(SCENE)}: error: "  # whole-file diagnostic: no line exists for an absence

CASES = []


def case(name, scene, patterns, code=2, args=(), vcode=None, plugin_dirs=(), min_diags=None, h5=None,
         max_stderr=None, absent=()):
    """vcode: expected exit status of validate (default: as run). h5: extra check of OUT.h5.
    max_stderr: the most characters stderr may have (a huge input must not make a huge message).
    absent: regexes that stderr must not match."""
    CASES.append(dict(name=name, scene=scene, patterns=patterns, absent=list(absent), code=code, args=list(args),
                      vcode=code if vcode is None else vcode, plugin_dirs=list(plugin_dirs),
                      min_diags=min_diags, h5=h5, max_stderr=max_stderr))


# ---- control: the base scene is valid and runs -----------------------------------------------
case("control-valid-scene", BASE, [], code=0)

# ---- TOML syntax -----------------------------------------------------------------------------
s = edit("seed = 1", "seed = = 1")
case("toml-syntax-error", s, [at(s, "seed = = 1") + r"TOML syntax error: "])
s = edit("cutoff = 2.5", "cutoff = 2.5\ncutoff = 3.0")
case("toml-duplicate-key", s, [at(s, "cutoff = 3.0") + r"TOML syntax error: .*cutoff"])

# ---- unknown sections and keys ---------------------------------------------------------------
s = BASE + "\n[bogus]\nx = 1\n"
case("unknown-section", s, [at(s, "[bogus]", 2) + r"unknown section \[bogus\]; sections are: .*\bintegrator\b.*\brun\b"])
s = edit("cutoff = 2.5", "cutoff = 2.5\ncutof = 3.0")
case("unknown-key-plugin", s, [at(s, "cutof = 3.0", "key") + r"force\[0\] \(lennard-jones\): unknown key 'cutof' "
                               r"\(did you mean 'cutoff'\?\); accepted keys: epsilon, sigma, cutoff, variant, "
                               r"tail_correction, plugin$"])
s = edit("steps = 10", "steps = 10\nstep = 3")
case("unknown-key-run", s, [at(s, "step = 3", "key") + r"\[run\]: unknown key 'step' \(did you mean 'steps'\?\); accepted keys: steps, threads, balance, max_temperature, max_energy_drift$"])
s = edit("trajectory_every = 5", "trajectory_every = 5\nfiel = \"x.h5\"")
case("unknown-key-output", s, [at(s, "fiel =", "key") + r"\[output\]: unknown key 'fiel' \(did you mean 'file'\?\); accepted keys: file, "
                               r"trajectory_every, velocities, author, checkpoint_every, checkpoint_seconds, fields, units, "
                               r"unit_scales, checkpoint$"])
s = edit("seed = 1", "seed = 1\ndim = 3")
case("unknown-key-system", s, [at(s, "dim = 3", "key") + r"\[system\]: unknown key 'dim'; accepted keys: dimension, seed$"],
     absent=[r"did you mean"])  # 'dim' is six edits from 'dimension': no suggestion
# "did you mean": the closest accepted key, section or plugin of the kind, only when it is close
s = edit("cutoff = 2.5", "cutoff = 2.5\ntail_corection = true")
case("did-you-mean-plugin-key", s, [at(s, "tail_corection", "key") + r"force\[0\] \(lennard-jones\): unknown key "
                                    r"'tail_corection' \(did you mean 'tail_correction'\?\); accepted keys: "])
s = edit("cutoff = 2.5", "cutoff = 2.5\nwobble = 1")
case("no-suggestion-far-plugin-key", s, [at(s, "wobble", "key") + r"force\[0\] \(lennard-jones\): unknown key "
                                         r"'wobble'; accepted keys: "], absent=[r"did you mean"])
s = edit("[neighbours]", "[neighbors]")
case("did-you-mean-section", s, [at(s, "[neighbors]", 2) + r"unknown section \[neighbors\] \(did you mean "
                                 r"\[neighbours\]\?\); sections are: "])
s = edit('plugin = "lennard-jones"', 'plugin = "quantum-foam"')
case("no-suggestion-far-plugin", s, [at(s, "quantum-foam", "value") + r"force\[0\] \(quantum-foam\): no plugin called "
                                     r"'quantum-foam'", r"^  available force plugins: "], absent=[r"did you mean"])

# ---- wrong types -----------------------------------------------------------------------------
s = edit("cutoff = 2.5", 'cutoff = "2.5"')
case("type-string-for-float", s, [at(s, "cutoff", "value") + r"force\[0\] \(lennard-jones\): 'cutoff' must be a number, "
                                  r'got string "2\.5"'])
s = edit("steps = 10", "steps = 10.0")
case("type-float-for-integer", s, [at(s, "steps", "value") + r"\[run\]: 'steps' must be an integer, got number 10"])
s = edit("cells = [4, 4, 4]", "cells = 4")
case("type-scalar-for-array", s, [at(s, "cells", "value") + r"init\[0\] \(lattice\): 'cells' must be an array of "
                                  r"integers, got integer 4"])
s = edit("[integrator]\n", "[[integrator]]\n")
case("type-integrator-as-array", s, [at(s, "[[integrator]]") + r"'integrator' must be a table: \[integrator\]"])

# ---- out of range ----------------------------------------------------------------------------
s = edit("cutoff = 2.5", "cutoff = -1.0")
case("range-negative-cutoff", s, [at(s, "cutoff", "value") + r"force\[0\] \(lennard-jones\): 'cutoff' = -1 is out of "
                                  r"range: allowed > 0"])
s = edit("dt = 0.005", "dt = 0.0")
case("range-dt-zero", s, [at(s, "dt =", "value") + r"\[integrator\] \(velocity-verlet\): 'dt' = 0 is out of range: "
                          r"allowed > 0"])
s = edit("dimension = 3", "dimension = 4")
case("range-dimension-4", s, [at(s, "dimension", "value") + r"\[system\]: 'dimension' = 4 is out of range: "
                              r"allowed >= 2 and <= 3"])
s = edit("steps = 10", "steps = -1")
case("range-steps-negative", s, [at(s, "steps", "value") + r"\[run\]: 'steps' = -1 is out of range: allowed >= 0"])
s = edit("steps = 10", "steps = 10\nthreads = 0")
case("range-threads-zero", s, [at(s, "threads", "value") + r"\[run\]: 'threads' = 0 is out of range: allowed >= 1 and <= 1024"])
s = edit("steps = 10", "steps = 10\nbalance = \"dynamic\"")
case("choice-balance", s, [at(s, "balance", "value") + r"\[run\]: 'balance' = \"dynamic\" is not allowed; choose one of: "
                           r"fixed, measured"])
s = edit("[run]", "[box]\nlengths = [10.0, -1.0, 10.0]\n\n[run]")
case("range-box-length-negative", s, [at(s, "lengths", "value") + r"\[box\]: 'lengths' must be positive"])

# ---- infinities: every float parameter is finite unless its spec allows inf ------------------
for name, old, new, key, label in [
    ("inf-dt", "dt = 0.005", "dt = inf", "dt", r"\[integrator\] \(velocity-verlet\)"),
    ("inf-epsilon", "cutoff = 2.5", "cutoff = 2.5\nepsilon = inf", "epsilon", r"force\[0\] \(lennard-jones\)"),
    ("inf-checkpoint-seconds", "trajectory_every = 5", "trajectory_every = 5\ncheckpoint_seconds = inf",
     "checkpoint_seconds", r"\[output\]"),
    ("minus-inf-cutoff", "cutoff = 2.5", "cutoff = -inf", "cutoff", r"force\[0\] \(lennard-jones\)"),
]:
    s = edit(old, new)
    case(name, s, [at(s, key + " =", "value") + label + rf": '{key}' must be finite, got {new.split()[-1]}$"])
# [box] lengths = inf used to end in "no box"; the lattice is replaced so that [box] counts
s = edit('plugin = "lattice"\nlattice = "fcc"\ncells = [4, 4, 4]\ndensity = 0.8\n', 'plugin = "random"\ncount = 10\n')
s = edit("[run]", "[box]\nlengths = [10.0, inf, 10.0]\n\n[run]", s)
case("inf-box-length", s, [at(s, "lengths", "value") + r"\[box\]: 'lengths' entries must be finite, got inf$",
                           r"^modmd: the scene has 1 problem:$"])
# cell-list's cell_size: refused before any cell is made, with the bound
s = edit("skin = 0.3", "skin = 0.3\ncell_size = 1e-6")
case("cell-size-too-small", s, [at(s, "cell_size", "value") + r"\[neighbours\] \(cell-list\): 'cell_size': 1e-06 gives "
                                r"stencils of about 8e\+18 cells, more than the 65536 supported in 3D: use "
                                r"cell_size >= 0\.0509$"])
s = edit('plugin = "only-3d"', 'plugin = "lennard-jones"', BASE_2D) + '\n[neighbours]\nplugin = "cell-list"\ncell_size = 0.005\n'
case("cell-size-too-small-2d", s, [at(s, "cell_size", "value") + r"\[neighbours\] \(cell-list\): 'cell_size': 0\.005 "
                                   r"gives stencils of about 1\.61e\+05 cells, more than the 65536 supported in 2D: use "
                                   r"cell_size >= 0\.0079$"])
s = edit("skin = 0.3", "skin = 0.3\ncell_size = 0.06")
case("control-cell-size-above-the-bound", s, [], code=0)
# and above: cells far beyond the list radius, where the stencil's derivation no longer holds
s = edit("skin = 0.3", "skin = 0.3\ncell_size = 100")
case("cell-size-too-large", s, [at(s, "cell_size", "value") + r"\[neighbours\] \(cell-list\): 'cell_size' = 100 is out of "
                                r"range: allowed > 0 and <= 16$"])
s = edit("skin = 0.3", "skin = 0.3\ncell_size = 16")
case("control-cell-size-at-the-upper-bound", s, [], code=0)

# ---- huge names: cut to 80 characters in every message ---------------------------------------
LONG = "x" * 1_000_000
CUT = "x" * 80 + r"\.\.\."
s = edit('plugin = "lennard-jones"', f'plugin = "{LONG}"')
case("huge-plugin-name", s, [at(s, LONG[:50], "value") + rf"force\[0\] \({CUT}\): no plugin called '{CUT}' \(looked "
                             rf"for modmd-{CUT}\.so in: "], max_stderr=3000)
s = edit("cutoff = 2.5", f"cutoff = 2.5\n{LONG} = 1")
case("huge-key", s, [at(s, LONG[:50], "key") + rf"force\[0\] \(lennard-jones\): unknown key '{CUT}'; accepted keys: "],
     max_stderr=3000)
s = edit('lattice = "fcc"', f'lattice = "{LONG}"')
case("huge-value", s, [at(s, "lattice =", "value") + rf"init\[0\] \(lattice\): 'lattice' = \"{CUT}\" is not allowed"],
     max_stderr=3000)
# (one argument may have at most 128 kB: Linux' MAX_ARG_STRLEN)
case("huge-set", BASE, [r"^--set " + CUT + r": error: unknown section \[" + CUT + r"\]; sections are: "],
     args=["--set", LONG[:100_000] + ".a=1"], max_stderr=3000)

# ---- array length, choices -------------------------------------------------------------------
s = edit("cells = [4, 4, 4]", "cells = [4, 4]")
case("array-length-cells-2-in-3d", s, [at(s, "cells", "value") + r"init\[0\] \(lattice\): 'cells' must have 3 entries "
                                       r"\(one per dimension\), got 2"])
s = edit('lattice = "fcc"', 'lattice = "foo"')
case("invalid-choice-lattice", s, [at(s, "lattice =", "value") + r"init\[0\] \(lattice\): 'lattice' = \"foo\" is not "
                                   r"allowed; choose one of: fcc, bcc, sc, square, hexagonal"])

# ---- missing keys ----------------------------------------------------------------------------
s = edit("cells = [4, 4, 4]\n", "")
case("missing-lattice-cells", s, [at(s, "[[init]]", 1) + r"init\[0\] \(lattice\): missing required key 'cells'"])
s = edit("dt = 0.005\n", "")
case("missing-integrator-dt", s, [at(s, "[integrator]", 1) + r"\[integrator\] \(velocity-verlet\): missing required "
                                  r"key 'dt' \(a number, unit time"])
s = edit("steps = 10\n", "")
case("missing-run-steps", s, [at(s, "[run]", 1) + r"\[run\]: missing required key 'steps'"])
# No [run] table at all: there is no line to point at, the diagnostic names the file.
s = edit("[run]\nsteps = 10\n", "")
case("missing-run-section", s, [AT_FILE + r"\[run\]: missing required key 'steps'"])
s = edit('plugin = "lennard-jones"\n', "")
case("missing-plugin-key", s, [at(s, "[[force]]", 1) + r"force\[0\]: missing required key 'plugin' \(the name of a "
                               r"force plugin; `modmd plugins --kind force` lists them\)"])

# ---- plugins: unknown, wrong kind, dimension -------------------------------------------------
s = edit('plugin = "lennard-jones"', 'plugin = "lenard-jones"')
case("unknown-plugin", s, [at(s, "lenard-jones", "value") + r"force\[0\] \(lenard-jones\): no plugin called "
                           r"'lenard-jones' \(looked for modmd-lenard-jones\.so in: ",
                           # the list holds the force plugins and nothing else
                           r"^  available force plugins: (?=.*\bharmonic-trap\b)(?=.*\blennard-jones\b)"
                           r"(?!.*\b(thermo|lattice|random|cell-list|velocity-verlet)\b)",
                           r"^  did you mean 'lennard-jones'\?$"])
s = edit('plugin = "lennard-jones"', 'plugin = "thermo"')
case("plugin-wrong-kind", s, [at(s, 'plugin = "thermo"', "value", which=0) + r"force\[0\] \(thermo\): 'thermo' is an? "
                              r"analyzer plugin, not an? force plugin \(it belongs in \[analyzer\]\)"])
case("plugin-lacks-dimension", BASE_2D, [at(BASE_2D, "only-3d", "value") + r"force\[0\] \(only-3d\): 'only-3d' does "
                                         r"not support dimension 2 \(\[system\] dimension\)"],
     plugin_dirs=["only-3d"])

# ---- lennard-jones: the removed key shift; tail corrections only with the truncated potential --
s = edit("cutoff = 2.5", "cutoff = 2.5\nshift = true")
case("lj-removed-key-shift", s, [at(s, "shift = true", "key") + r"force\[0\] \(lennard-jones\): 'shift' is no longer "
                                 r"accepted: write variant = \"shifted\" for shift = true; shift = false is variant = "
                                 r"\"truncated\", the default$"], absent=[r"unknown key"])
for variant in ("shifted", "force-shifted"):
    s = edit("cutoff = 2.5", f'cutoff = 2.5\nvariant = "{variant}"\ntail_correction = true')
    case(f"lj-tail-correction-{variant}", s, [at(s, "tail_correction", "value") + r"force\[0\] \(lennard-jones\): "
                                              rf"'tail_correction': tail corrections need variant = \"truncated\", not "
                                              rf"\"{variant}\": "])
case("control-lj-tail-correction-truncated", edit("cutoff = 2.5", "cutoff = 2.5\ntail_correction = true"), [], code=0)
case("control-lj-variant-shifted", edit("cutoff = 2.5", 'cutoff = 2.5\nvariant = "shifted"'), [], code=0)

# ---- combinations (checked in Simulation::initialize) ----------------------------------------
s = edit('[neighbours]\nplugin = "cell-list"\nskin = 0.3\n\n', "")
case("pair-force-without-neighbours", s, [at(s, "[[force]]", 1) + r"force\[0\] \(lennard-jones\) is a pair force "
                                          r"\(cutoff 2\.5\) and needs a \[neighbours\] section"])
s = edit('[integrator]\nplugin = "velocity-verlet"\ndt = 0.005\n\n', "")
case("steps-without-integrator", s, [at(s, "steps = 10", "value") + r"\[run\] steps = 10 needs an \[integrator\] section"])
s = edit("cells = [4, 4, 4]", "cells = [2, 2, 2]")  # L = 3.42 < 2 (2.5 + 0.3)
case("box-too-small-for-cutoff-skin", s,
     [at(s, "[neighbours]", 1) + r"\[neighbours\] \(cell-list\): the periodic box is 3\.4\d* long along axis " + ax +
      r", shorter than twice the list radius \(5\.6\)" for ax in "xyz"])
# No initializer at all: nothing to point at, both problems are reported against the file.
s = "[system]\ndimension = 3\n\n[run]\nsteps = 0\n"
case("no-particles-no-box", s, [AT_FILE + r"no box: add a \[box\] section", AT_FILE + r"the scene has no particles"])
s = edit('plugin = "lattice"\nlattice = "fcc"\ncells = [4, 4, 4]\ndensity = 0.8\n', 'plugin = "random"\ncount = 10\n')
case("no-box-random-without-density", s, [at(s, "[[init]]", 1) + r"init\[0\] \(random\): 'density': give 'density' "
                                          r"\(it sets the box\) or a \[box\] section"])
s = edit('plugin = "lattice"\nlattice = "fcc"\ncells = [4, 4, 4]\ndensity = 0.8\n',
         'plugin = "maxwell-boltzmann"\ntemperature = 1.0\n')
case("no-particles-velocities-only", s, [at(s, "[[init]]", 1) + r"init\[0\] \(maxwell-boltzmann\): no particles yet"])
s = edit('[[force]]\nplugin = "lennard-jones"\ncutoff = 2.5\n', "", "force = 3\n\n" + BASE)
case("force-as-scalar", s, [at(s, "force = 3", "value") + r"'force' must be written as \[\[force\]\] tables"])

# ---- several problems at once are all reported -----------------------------------------------
s = BASE
for old, new in [("steps = 10", "steps = 10\nfoo = 1"), ("cutoff = 2.5", "cutoff = -2.5"), ("dt = 0.005", 'dt = "x"'),
                 ('lattice = "fcc"', 'lattice = "foo"')]:
    s = edit(old, new, s)
case("multiple-errors", s, [r"^modmd: the scene has 4 problems:$",
                            at(s, "foo = 1", "key") + r"\[run\]: unknown key 'foo'",
                            at(s, "cutoff", "value") + r"force\[0\] \(lennard-jones\): 'cutoff' = -2\.5 is out of range",
                            at(s, "dt =", "value") + r"\[integrator\] \(velocity-verlet\): 'dt' must be a number",
                            at(s, "lattice =", "value") + r"init\[0\] \(lattice\): 'lattice' = \"foo\" is not allowed"],
     min_diags=3)

# ---- bad --set -------------------------------------------------------------------------------
for name, opt, msg in [
    ("set-unknown-section", "bogus.x=1", r"unknown section \[bogus\]; sections are: "),
    ("set-malformed-no-equals", "run.steps", r"expected section\.key=value$"),
    ("set-malformed-empty-path", "=3", r"expected section\.key=value$"),
    ("set-malformed-too-deep", "init.0.0.cells=1", r"expected section\.key=value or section\.N\.key=value$"),
    ("set-malformed-index-on-table", "run.0.steps=1", r"\[run\] is a single table: write run\.key=value$"),
    ("set-index-out-of-range", "force.5.cutoff=1.0", r"\[\[force\]\] has no entry 5 \(it has 1\)$"),
    ("set-index-not-a-number", "force.x.cutoff=1.0", r"'x' is not an entry number of \[\[force\]\]$"),
    ("set-no-such-array-entry", "thermostat.0.x=1", r"\[thermostat\] is a single table"),
    # --set making the valid base scene invalid: the diagnostic names the --set option
    ("set-makes-dt-negative", "integrator.dt=-1",
     r"\[integrator\] \(velocity-verlet\): 'dt' = -1 is out of range: allowed > 0$"),
    ("set-makes-steps-a-string", "run.steps=abc", r"\[run\]: 'steps' must be an integer, got string \"abc\"$"),
    ("set-adds-unknown-key", "force.cutof=2",
     r"force\[0\] \(lennard-jones\): unknown key 'cutof' \(did you mean 'cutoff'\?\); accepted keys: "),
    ("set-plugin-rejects-value", "init.lattice=square", r"init\[0\] \(lattice\): 'lattice': in 3D use fcc, bcc or sc$"),
    ("set-wrong-kind", "thermostat.plugin=velocity-verlet",
     r"\[thermostat\] \(velocity-verlet\): 'velocity-verlet' is an? integrator plugin, not an? thermostat plugin"),
    ("set-makes-dt-inf", "integrator.dt=inf", r"\[integrator\] \(velocity-verlet\): 'dt' must be finite, got inf$"),
]:
    case(name, BASE, [at_set(opt) + msg], args=["--set", opt])
# A --set value is exactly one TOML value: what follows it is refused, not dropped. The option
# is shown with its line breaks as '?'.
for name, opt, msg in [
    ("set-trailing-table", "integrator.dt=0.002\n[run]\nsteps = 100000",
     r"the value must be exactly one TOML value, but more TOML follows it \(defining 'run'\); quote a string that "
     r"holds line breaks$"),
    ("set-trailing-key", "run.steps=5\nthreads = 2",
     r"the value must be exactly one TOML value, but more TOML follows it \(defining 'threads'\)"),
    ("set-bare-string-across-lines", "output.author=a b\nc d",
     r"the value is not TOML and spans several lines: give one TOML value \(quote a string\)$"),
]:
    case(name, BASE, [at_set(opt.replace("\n", "?")) + msg], args=["--set", opt])
case("control-set-one-value-with-comment", BASE, [], code=0, args=["--set", "integrator.dt=0.004 # smaller"])

# ---- non-finite values during a run: exit 1, the file is left incomplete ---------------------
RANDOM_LJ = """\
[system]
seed = 7

[[init]]
plugin = "random"
count = 200
density = 0.8

[neighbours]
plugin = "cell-list"

[[force]]
plugin = "lennard-jones"

[integrator]
plugin = "velocity-verlet"
dt = 1e300

[run]
steps = 20
"""
NONFINITE_STEP1 = (r"^modmd: error: step 1: (non-finite (position|velocity) of particle id \d+ after \[integrator\] "
                   r"\(velocity-verlet\)|non-finite force on particle id \d+ from force\[0\] \(lennard-jones\))")


def last_good_state_saved(f):
    """The step-0 state is written before the run gives up."""
    pos = f.get("particles/all/position")
    if pos is None:
        return "no /particles/all/position (the last good state was not written)"
    steps = [int(x) for x in pos["step"][()]]
    if not steps or steps[-1] != 0:
        return f"/particles/all/position/step is {steps}, expected it to end with the last good step 0"
    if any(b <= a for a, b in zip(steps, steps[1:])):
        return f"/particles/all/position/step is {steps}: steps must increase (no frame written twice)"
    if pos["value"].shape[1:] != (200, 3):
        return f"/particles/all/position/value has shape {pos['value'].shape}"
    return None


# Overlapping random positions with Lennard-Jones and a huge time step: the first step overflows.
for name, scene in [("nonfinite-random-lj-huge-dt", RANDOM_LJ),
                    ("nonfinite-random-lj-huge-dt-with-trajectory",
                     RANDOM_LJ + "\n[output]\ntrajectory_every = 10\n")]:
    case(name, scene, [NONFINITE_STEP1,
                       rf"the last good state \(step 0\) was written to {re.escape(OUT)}; the state before "
                       rf"step 1 is in {re.escape(OUT[:-3])}\.failed\.ckpt\.h5$",
                       rf"^modmd: {re.escape(OUT)} is incomplete \(attribute complete = 0\)$"],
         code=1, vcode=0, h5=last_good_state_saved)
# A trap so stiff that the force overflows at step 0 (no integrator needed for steps = 0).
s = edit('[[force]]\nplugin = "lennard-jones"\ncutoff = 2.5\n', '[[force]]\nplugin = "harmonic-trap"\nk = 1e308\n')
s = edit("steps = 10", "steps = 0", s)
case("nonfinite-stiff-trap-step-0", s,
     [r"^modmd: error: step 0: non-finite force on particle id \d+ from force\[0\] \(harmonic-trap\)$",
      rf"^modmd: {re.escape(OUT)} is incomplete \(attribute complete = 0\)$"],
     code=1, vcode=0)


# ---- driver ----------------------------------------------------------------------------------
DIAG_LINE = re.compile(rf"^({re.escape(SCENE)}(:\d+:\d+)?|--set .*?): error: ", re.M)
HEADER = re.compile(r"^modmd: the scene has (\d+) problems?:$", re.M)


def h5_complete(path):
    with h5py.File(path, "r") as f:
        return int(f.attrs["complete"]) if "complete" in f.attrs else None


def check_case(c, modmd, work, base_env):
    problems = []
    env = dict(base_env)
    if c["plugin_dirs"]:
        env["MODMD_PLUGIN_PATH"] = ":".join(os.path.join(ARGS.plugin_root, d) for d in c["plugin_dirs"])
    for verb in ("run", "validate"):
        d = os.path.join(work, c["name"], verb)
        shutil.rmtree(d, ignore_errors=True)
        os.makedirs(d)
        with open(os.path.join(d, SCENE), "w") as f:
            f.write(c["scene"])
        cmd = [modmd, verb, SCENE] + (["-q", "-o", OUT] if verb == "run" else []) + c["args"]
        try:
            r = subprocess.run(cmd, cwd=d, env=env, capture_output=True, text=True, timeout=30)
        except subprocess.TimeoutExpired:
            problems.append(f"{verb}: timed out")
            continue
        want = c["code"] if verb == "run" else c["vcode"]
        tag = f"{verb}:"
        before = len(problems)
        if r.returncode != want:
            problems.append(f"{tag} exit status {r.returncode}, expected {want}")
        # The patterns describe the failure; validate shares it unless it is expected to pass
        # (a scene that is valid but fails while running).
        if verb == "run" or c["vcode"] == c["code"]:
            for p in c["patterns"]:
                if not re.search(p, r.stderr, re.M):
                    problems.append(f"{tag} stderr does not match {p!r}")
            for p in c["absent"]:
                if re.search(p, r.stderr, re.M):
                    problems.append(f"{tag} stderr matches {p!r}, which it must not")
        if c["max_stderr"] is not None and len(r.stderr) > c["max_stderr"]:
            problems.append(f"{tag} stderr has {len(r.stderr)} characters, at most {c['max_stderr']} expected")
            r.stderr = r.stderr[:c["max_stderr"]] + "..."
        if want == 2:
            m = HEADER.search(r.stderr)
            n = len(DIAG_LINE.findall(r.stderr))
            distinct = len(set(l for l in r.stderr.splitlines() if DIAG_LINE.match(l)))
            if not m:
                problems.append(f"{tag} no 'modmd: the scene has N problems:' line")
            elif int(m.group(1)) != n:
                problems.append(f"{tag} header says {m.group(1)} problems, {n} diagnostics printed")
            if n == 0:
                problems.append(f"{tag} no diagnostic line 'WHERE: error: ...'")
            if c["min_diags"] and distinct < c["min_diags"]:
                problems.append(f"{tag} {distinct} distinct diagnostics, expected at least {c['min_diags']}")
            if "valid" in r.stdout:
                problems.append(f"{tag} stdout says valid: {r.stdout.strip()!r}")
        if want == 0 and r.stderr.strip() and verb == "validate":
            problems.append(f"{tag} unexpected stderr")
        if verb == "validate":
            if want == 0 and r.stdout.strip() != f"{SCENE}: valid":
                problems.append(f"{tag} stdout {r.stdout.strip()!r}, expected '{SCENE}: valid'")
            made = [f for f in os.listdir(d) if f.endswith(".h5")]
            if made:
                problems.append(f"{tag} validate wrote {made}")
        else:
            out = os.path.join(d, OUT)
            if want == 0:
                if not os.path.exists(out):
                    problems.append(f"{tag} {OUT} was not written")
                elif h5_complete(out) != 1:
                    problems.append(f"{tag} {OUT} has complete = {h5_complete(out)}, expected 1")
            elif os.path.exists(out):
                comp = h5_complete(out)
                if comp != 0:
                    problems.append(f"{tag} {OUT} exists with complete = {comp}, expected 0")
            elif want == 1:
                problems.append(f"{tag} {OUT} does not exist (a failed run must leave it, marked incomplete)")
            if c["h5"] and os.path.exists(out):
                with h5py.File(out, "r") as f:
                    msg = c["h5"](f)
                if msg:
                    problems.append(f"{tag} {msg}")
        if len(problems) > before:
            problems.append(f"{tag} stderr was:\n       | " + "\n       | ".join(r.stderr.splitlines()))
    return problems


def main():
    global ARGS
    ap = argparse.ArgumentParser()
    ap.add_argument("modmd")
    ap.add_argument("--plugin-root", required=True, help="directory holding the test plugin directories")
    ap.add_argument("--work", required=True, help="scratch directory (wiped)")
    ARGS = ap.parse_args()
    modmd = os.path.abspath(ARGS.modmd)
    ARGS.plugin_root = os.path.abspath(ARGS.plugin_root)
    shutil.rmtree(ARGS.work, ignore_errors=True)
    os.makedirs(ARGS.work)
    base_env = {k: v for k, v in os.environ.items() if k != "MODMD_PLUGIN_PATH"}
    checks = [lambda _, c=c: SimpleNamespace(name=c["name"], problems=check_case(c, modmd, ARGS.work, base_env))
              for c in CASES]
    return run_cases(checks, None)


if __name__ == "__main__":
    sys.exit(main())
