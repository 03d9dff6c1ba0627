#!/usr/bin/python3
"""Plugin discovery and loading through the modmd command line.

The test plugins (tests/cli/plugins/) each live in their own directory under --plugin-root:
  abi/      modmd-abi-mismatch.so  modmd_plugin_abi() = MODMD_ABI_VERSION + 1000; its manifest
                                   function aborts, so it must never be called
  dup-a/    modmd-dup-force.so     a do-nothing force ...
  dup-b/    modmd-dup-force.so     ... built a second time from the same source
  renamed/  modmd-renamed.so       the same source, manifest name 'dup-force'
  broken/   modmd-broken.so        not an ELF file;  modmd-nosym.so: a .so without modmd symbols
  only-3d/  modmd-only-3d.so       a do-nothing force with a 3D factory only
  hostile/  modmd-hostile-{crash,abort,hang,exit}.so  forces whose static initializer raises
                                   SIGSEGV, aborts, sleeps until killed or calls exit(0)
A test puts exactly the directories it needs into MODMD_PLUGIN_PATH (or [plugins] path, or
--plugin-path). MODMD_PLUGIN_TIMEOUT is 2 s for every command, so a hanging plugin costs 2 s.

Usage: plugin_loading.py MODMD --plugin-root DIR --work DIR --abi-header core/include/modmd/abi.hpp
Run by Debian's /usr/bin/python3 (it has h5py).
"""
import argparse
import os
import re
import shutil
import subprocess
import sys

import h5py

from cli_common import run_cases

SCENE = "scene.toml"
OUT = "OUT.h5"

BASE = """\
[system]
dimension = 3
seed = 3

[[init]]
plugin = "lattice"
lattice = "fcc"
cells = [4, 4, 4]
density = 0.8

[neighbours]
plugin = "cell-list"

[[force]]
plugin = "lennard-jones"
{extra}
[integrator]
plugin = "velocity-verlet"
dt = 0.005

[[analyzer]]
plugin = "thermo"
every = 5

[run]
steps = 5
"""


def scene_with(extra="", replace=None, prefix=""):
    s = BASE.replace("{extra}", extra)
    if replace:
        old, new = replace
        assert s.count(old) == 1, old
        s = s.replace(old, new)
    return prefix + s


def force(name):
    return f'\n[[force]]\nplugin = "{name}"\n'


def line_of(text, needle, which=0):
    hits = [i + 1 for i, l in enumerate(text.splitlines()) if needle in l]
    return hits[which]


class Ctx:
    def __init__(self, args):
        self.modmd = os.path.abspath(args.modmd)
        self.root = os.path.abspath(args.plugin_root)
        self.work = os.path.abspath(args.work)
        m = re.search(r"#define\s+MODMD_ABI_VERSION\s+(\d+)", open(args.abi_header).read())
        self.abi = int(m.group(1))
        self.builtin = os.path.normpath(os.path.join(os.path.dirname(self.modmd), "..", "lib", "modmd", "plugins"))
        # the built-in directory as modmd spells it: <dir of libmodmd_core>/modmd/plugins, not normalized
        self.builtin_re = "(" + re.escape(self.builtin) + "|" + re.escape(
            os.path.join(os.path.dirname(self.modmd), "..", "lib", "modmd", "plugins")) + ")"
        self.builtin_names = sorted(f[len("modmd-"):-len(".so")] for f in os.listdir(self.builtin)
                                    if f.startswith("modmd-") and f.endswith(".so"))
        self.env = {k: v for k, v in os.environ.items() if k != "MODMD_PLUGIN_PATH"}

    def dir(self, name):
        return os.path.join(self.root, name)

    def file(self, d, name):
        return os.path.join(self.dir(d), f"modmd-{name}.so")


class Case:
    """Runs commands in a fresh directory and collects what went wrong."""

    def __init__(self, ctx, name, path_dirs=()):
        self.ctx = ctx
        self.name = name
        self.cwd = os.path.join(ctx.work, name)
        shutil.rmtree(self.cwd, ignore_errors=True)
        os.makedirs(self.cwd)
        self.env = dict(ctx.env)
        self.env["MODMD_PLUGIN_TIMEOUT"] = str(HANG_TIMEOUT)
        if path_dirs:
            self.env["MODMD_PLUGIN_PATH"] = ":".join(ctx.dir(d) for d in path_dirs)
        self.problems = []

    def write(self, text):
        with open(os.path.join(self.cwd, SCENE), "w") as f:
            f.write(text)
        self.text = text

    def cmd(self, *args):
        try:
            r = subprocess.run([self.ctx.modmd, *args], cwd=self.cwd, env=self.env, capture_output=True, text=True,
                               timeout=30)
        except subprocess.TimeoutExpired:
            self.problems.append(f"{' '.join(args)}: timed out")
            return None
        r.label = "modmd " + " ".join(args)
        return r

    def expect(self, r, code, stderr=(), stdout=(), not_stderr=(), not_stdout=()):
        if r is None:
            return
        n = len(self.problems)
        if r.returncode != code:
            self.problems.append(f"{r.label}: exit status {r.returncode}, expected {code}")
        for p in stderr:
            if not re.search(p, r.stderr, re.M):
                self.problems.append(f"{r.label}: stderr does not match {p!r}")
        for p in stdout:
            if not re.search(p, r.stdout, re.M):
                self.problems.append(f"{r.label}: stdout does not match {p!r}")
        for p in not_stderr:
            if re.search(p, r.stderr, re.M):
                self.problems.append(f"{r.label}: stderr matches {p!r}, it must not")
        for p in not_stdout:
            if re.search(p, r.stdout, re.M):
                self.problems.append(f"{r.label}: stdout matches {p!r}, it must not")
        if len(self.problems) > n:
            self.problems.append("  stderr was:\n       | " + "\n       | ".join(r.stderr.splitlines()) +
                                 "\n     stdout was:\n       | " + "\n       | ".join(r.stdout.splitlines()[:20]))

    def complete(self, want):
        out = os.path.join(self.cwd, OUT)
        if not os.path.exists(out):
            if want == 1:
                self.problems.append(f"{OUT} was not written")
            return
        with h5py.File(out, "r") as f:
            c = int(f.attrs["complete"])
        if c != want:
            self.problems.append(f"{OUT} has complete = {c}, expected {want}")

    def run_and_validate(self, code, stderr=(), not_stderr=()):
        """`run SCENE -q -o OUT.h5` and `validate SCENE` with the same expectations."""
        self.expect(self.cmd("run", SCENE, "-q", "-o", OUT), code, stderr, not_stderr=not_stderr)
        self.complete(1 if code == 0 else 0)
        self.expect(self.cmd("validate", SCENE), code, stderr, stdout=[rf"^{SCENE}: valid$"] if code == 0 else (),
                    not_stderr=not_stderr)

    def at(self, needle, which=0):
        return rf"^{re.escape(SCENE)}:{line_of(self.text, needle, which)}:\d+: error: "


CASES = []
HANG_TIMEOUT = 2  # seconds, MODMD_PLUGIN_TIMEOUT


def case(fn):
    CASES.append(fn)
    return fn


NO_ABORT = [r"modmd_plugin_manifest\(\) called"]  # printed by abi-mismatch if the loader calls it


def plugins_table_rows(stdout):
    """name -> file of every row of `modmd plugins`."""
    rows = {}
    for line in stdout.splitlines()[1:]:
        parts = line.split()
        if len(parts) >= 2:
            rows[parts[0]] = parts[-1]
    return rows


# ---- controls: the test plugins themselves load and work -------------------------------------
@case
def control_plugin_from_env_path(ctx):
    c = Case(ctx, "control-plugin-from-env-path", ["dup-a"])
    c.write(scene_with(force("dup-force")))
    c.run_and_validate(0)
    return c


@case
def control_plugin_from_scene_path(ctx):
    c = Case(ctx, "control-plugin-from-scene-path")
    rel = os.path.relpath(ctx.dir("dup-a"), c.cwd)  # [plugins] path is relative to the scene file
    c.write(scene_with(force("dup-force"), prefix=f'[plugins]\npath = ["{rel}"]\n\n'))
    c.run_and_validate(0)
    return c


@case
def control_same_directory_twice(ctx):
    c = Case(ctx, "control-same-directory-twice", ["dup-a", "dup-a"])
    c.write(scene_with(force("dup-force")))
    c.run_and_validate(0)
    return c


@case
def control_only_3d_in_3d(ctx):
    c = Case(ctx, "control-only-3d-in-3d", ["only-3d"])
    c.write(scene_with(force("only-3d")))
    c.run_and_validate(0)
    return c


# ---- unknown name, wrong kind ----------------------------------------------------------------
@case
def unknown_plugin_name(ctx):
    c = Case(ctx, "unknown-plugin-name", ["dup-a"])
    c.write(scene_with(force("no-such-force")))
    c.run_and_validate(2, [
        c.at('"no-such-force"') + r"force\[1\] \(no-such-force\): no plugin called 'no-such-force' \(looked for "
        r"modmd-no-such-force\.so in: " + ctx.builtin_re + ", " + re.escape(ctx.dir("dup-a")) + r"\)$",
        # all force plugins, the one from MODMD_PLUGIN_PATH included, and no other kind
        r"^  available force plugins: (?=.*\bdup-force\b)(?=.*\blennard-jones\b)(?=.*\bharmonic-trap\b)"
        r"(?!.*\b(thermo|lattice|cell-list|velocity-verlet)\b)"])
    return c


@case
def unknown_plugin_name_with_broken_libraries_around(ctx):
    c = Case(ctx, "unknown-plugin-name-with-broken-libraries", ["broken", "abi", "dup-a"])
    c.write(scene_with(force("no-such-force")))
    c.run_and_validate(2, [c.at('"no-such-force"') + r"force\[1\] \(no-such-force\): no plugin called 'no-such-force'",
                           r"^  available force plugins: (?=.*\bdup-force\b)(?=.*\blennard-jones\b)"
                           r"(?!.*\b(broken|nosym|abi-mismatch)\b)"], not_stderr=NO_ABORT)
    return c


@case
def wrong_kind_path_plugin(ctx):
    c = Case(ctx, "wrong-kind-path-plugin", ["dup-a"])
    c.write(scene_with(replace=('plugin = "velocity-verlet"', 'plugin = "dup-force"')))
    c.run_and_validate(2, [c.at('plugin = "dup-force"') + r"\[integrator\] \(dup-force\): 'dup-force' is an? force "
                           r"plugin, not an? integrator plugin \(it belongs in \[force\]\)$"])
    return c


@case
def wrong_kind_builtin_plugin(ctx):
    c = Case(ctx, "wrong-kind-builtin-plugin")
    c.write(scene_with(replace=('plugin = "cell-list"', 'plugin = "lennard-jones"')))
    c.run_and_validate(2, [c.at('plugin = "lennard-jones"', 0) + r"\[neighbours\] \(lennard-jones\): 'lennard-jones' "
                           r"is an? force plugin, not an? neighbour finder plugin \(it belongs in \[force\]\)$"])
    return c


# ---- ABI mismatch ----------------------------------------------------------------------------
def abi_message(ctx):
    return (re.escape(ctx.file("abi", "abi-mismatch")) + rf": built against modmd core ABI version {ctx.abi + 1000}, "
            rf"this core has ABI version {ctx.abi}\b")


@case
def abi_mismatch_in_scene(ctx):
    c = Case(ctx, "abi-mismatch-in-scene", ["abi"])
    c.write(scene_with(force("abi-mismatch")))
    c.run_and_validate(2, [c.at('"abi-mismatch"') + r"force\[1\] \(abi-mismatch\): " + abi_message(ctx)],
                       not_stderr=NO_ABORT)
    return c


@case
def abi_mismatch_describe(ctx):
    c = Case(ctx, "abi-mismatch-describe", ["abi"])
    c.expect(c.cmd("describe", "abi-mismatch"), 2, [abi_message(ctx)], not_stderr=NO_ABORT)
    return c


@case
def abi_mismatch_unreferenced(ctx):
    """An incompatible plugin nobody uses: scenes run, `modmd plugins` warns."""
    c = Case(ctx, "abi-mismatch-unreferenced", ["abi"])
    c.write(scene_with())
    c.run_and_validate(0, not_stderr=NO_ABORT)
    r = c.cmd("plugins")
    c.expect(r, 0, [r"^modmd: warning: " + abi_message(ctx)], [r"^lennard-jones\s+force\s"],
             not_stderr=NO_ABORT, not_stdout=[r"^abi-mismatch\s"])
    return c


# ---- one name, two files ---------------------------------------------------------------------
def dup_message(ctx, first, second):
    return (r"two plugins are called 'dup-force':\n    " + re.escape(ctx.file(first, "dup-force")) + r"\n    " +
            re.escape(ctx.file(second, "dup-force")) + r"\n")


@case
def duplicate_name_env_path(ctx):
    c = Case(ctx, "duplicate-name-env-path", ["dup-a", "dup-b"])
    c.write(scene_with(force("dup-force")))
    c.run_and_validate(2, [c.at('"dup-force"') + r"force\[1\] \(dup-force\): " + dup_message(ctx, "dup-a", "dup-b")])
    c.expect(c.cmd("plugins"), 0, [r"^modmd: warning: " + dup_message(ctx, "dup-a", "dup-b")],
             [r"^lennard-jones\s+force\s"])
    return c


@case
def duplicate_name_env_and_scene_path(ctx):
    c = Case(ctx, "duplicate-name-env-and-scene-path", ["dup-a"])
    rel = os.path.relpath(ctx.dir("dup-b"), c.cwd)
    c.write(scene_with(force("dup-force"), prefix=f'[plugins]\npath = ["{rel}"]\n\n'))
    # the scene's directories come after MODMD_PLUGIN_PATH; the file is listed as found there
    c.run_and_validate(2, [c.at('"dup-force"') + r"force\[1\] \(dup-force\): two plugins are called 'dup-force':\n"
                           r"    " + re.escape(ctx.file("dup-a", "dup-force")) + r"\n    .*dup-b/modmd-dup-force\.so\n"])
    return c


@case
def duplicate_name_unreferenced(ctx):
    """Two copies of a plugin the scene does not use do not stop it."""
    c = Case(ctx, "duplicate-name-unreferenced", ["dup-a", "dup-b"])
    c.write(scene_with())
    c.run_and_validate(0)
    return c


# ---- broken libraries ------------------------------------------------------------------------
@case
def broken_libraries_unreferenced(ctx):
    c = Case(ctx, "broken-libraries-unreferenced", ["broken"])
    c.write(scene_with())
    c.run_and_validate(0)
    r = c.cmd("plugins")
    c.expect(r, 0, [r"^modmd: warning: " + re.escape(ctx.file("broken", "broken")) + r": cannot be loaded: ",
                    r"^modmd: warning: " + re.escape(ctx.file("broken", "nosym")) + r": not a modmd plugin \(it "
                    r"exports no modmd_plugin_abi/modmd_plugin_manifest\)$"],
             [r"^name\s+kind\s+dims\s+version\s+description\s+file$"],
             not_stdout=[r"^(broken|nosym)\s"])
    if r is not None:
        rows = plugins_table_rows(r.stdout)
        for n in ctx.builtin_names:  # every good plugin is still listed, with its file
            if rows.get(n) is None or os.path.normpath(rows[n]) != os.path.join(ctx.builtin, f"modmd-{n}.so"):
                c.problems.append(f"modmd plugins: no row for built-in plugin {n!r} with its file (rows: {rows})")
    return c


@case
def broken_library_referenced(ctx):
    c = Case(ctx, "broken-library-referenced", ["broken"])
    c.write(scene_with(force("broken")))
    c.run_and_validate(2, [c.at('"broken"') + r"force\[1\] \(broken\): " + re.escape(ctx.file("broken", "broken")) +
                           r": cannot be loaded: "])
    return c


@case
def library_without_symbols_referenced(ctx):
    c = Case(ctx, "library-without-symbols-referenced", ["broken"])
    c.write(scene_with(force("nosym")))
    c.run_and_validate(2, [c.at('"nosym"') + r"force\[1\] \(nosym\): " + re.escape(ctx.file("broken", "nosym")) +
                           r": not a modmd plugin"])
    return c


@case
def file_name_differs_from_manifest(ctx):
    c = Case(ctx, "file-name-differs-from-manifest", ["renamed"])
    c.write(scene_with(force("renamed")))
    c.run_and_validate(2, [c.at('"renamed"') + r"force\[1\] \(renamed\): " + re.escape(ctx.file("renamed", "renamed")) +
                           r": the file name says 'renamed' but its manifest says 'dup-force'$"])
    return c


# ---- listing and describing ------------------------------------------------------------------
@case
def plugins_lists_path_plugins_by_kind(ctx):
    c = Case(ctx, "plugins-lists-path-plugins-by-kind", ["dup-a", os.path.join("does", "not", "exist")])
    r = c.cmd("plugins", "--kind", "force")
    c.expect(r, 0, stdout=[r"^dup-force\s+force\s+2,3\s+0\.1\s.*" + re.escape(ctx.file("dup-a", "dup-force")) + "$",
                           r"^lennard-jones\s+force\s"],
             not_stdout=[r"^(lattice|thermo|cell-list|velocity-verlet)\s"], not_stderr=[r"warning"])
    c.expect(c.cmd("describe", "dup-force"), 0, stdout=[r"^dup-force \(force plugin, version 0\.1, dimensions 2,3\)",
                                                       r"^\s+strength\s+float\s"])
    c.expect(c.cmd("describe", "no-such-plugin"), 2, [r"no plugin called 'no-such-plugin'"])
    return c


# ---- plugins that crash, abort, hang or exit while loaded -----------------------------------
HOSTILE = {  # name -> what the failure must say
    "hostile-crash": r"crashed while being loaded \(signal 11: Segmentation fault\)",
    "hostile-abort": r"crashed while being loaded \(signal 6: Aborted\)",
    "hostile-hang": rf"did not finish loading within {HANG_TIMEOUT} s \(MODMD_PLUGIN_TIMEOUT\); the process was killed",
    "hostile-exit": r"ended the process while being loaded \(it called exit\(\)\)",
}


def hostile_message(ctx, name):
    return re.escape(ctx.file("hostile", name)) + ": " + HOSTILE[name] + "$"


@case
def plugins_lists_around_hostile_plugins(ctx):
    """`modmd plugins` lists every good plugin and warns about each hostile one, naming its file."""
    c = Case(ctx, "plugins-lists-around-hostile-plugins", ["hostile", "dup-a"])
    r = c.cmd("plugins")
    c.expect(r, 0, [r"^modmd: warning: " + hostile_message(ctx, n) for n in HOSTILE],
             [r"^dup-force\s+force\s", r"^lennard-jones\s+force\s", r"^thermo\s+analyzer\s"],
             not_stdout=[r"^hostile-"])
    if r is not None:  # the good plugins after the hostile ones in the listing are there too
        rows = plugins_table_rows(r.stdout)
        missing = [n for n in ctx.builtin_names + ["dup-force"] if n not in rows]
        if missing:
            c.problems.append(f"modmd plugins: no row for {missing}")
    return c


@case
def describe_hostile_plugins(ctx):
    c = Case(ctx, "describe-hostile-plugins", ["hostile", "dup-a"])
    for n in HOSTILE:
        c.expect(c.cmd("describe", n), 2, [r"^modmd: " + hostile_message(ctx, n)], not_stdout=[r"\S"])
    c.expect(c.cmd("describe", "dup-force"), 0, stdout=[r"^dup-force \(force plugin, version 0\.1"])
    return c


@case
def unknown_plugin_name_with_hostile_plugins_around(ctx):
    """The list of available plugins in the message is made around the hostile ones."""
    c = Case(ctx, "unknown-plugin-name-with-hostile-plugins", ["hostile", "dup-a"])
    c.write(scene_with(force("no-such-force")))
    c.run_and_validate(2, [c.at('"no-such-force"') + r"force\[1\] \(no-such-force\): no plugin called 'no-such-force'",
                           r"^  available force plugins: (?=.*\bdup-force\b)(?=.*\blennard-jones\b)(?!.*\bhostile-)"])
    return c


@case
def run_with_a_plugin_that_exits_while_loaded(ctx):
    """exit(0) in a plugin's static initializer during run or validate: status 2, the file named."""
    c = Case(ctx, "run-with-a-plugin-that-exits-while-loaded", ["hostile"])
    c.write(scene_with(force("hostile-exit")))
    msg = (r"^modmd: error: " + re.escape(ctx.file("hostile", "hostile-exit")) +
           r": the plugin ended the process while it was being loaded \(it called exit\(\)\)")
    c.run_and_validate(2, [msg])
    return c


@case
def run_with_a_plugin_that_crashes_while_loaded(ctx):
    """A crash in the modmd process cannot be caught, but it is never a success."""
    c = Case(ctx, "run-with-a-plugin-that-crashes-while-loaded", ["hostile"])
    for n, sig in (("hostile-crash", 11), ("hostile-abort", 6)):
        c.write(scene_with(force(n)))
        r = c.cmd("run", SCENE, "-q", "-o", OUT)
        if r is not None and r.returncode != -sig:
            c.problems.append(f"run with {n}: exit status {r.returncode}, expected death by signal {sig}")
        c.complete(0)
    return c


# ---- --plugin-path, describe --scene, and where a missing plugin was looked for ---------------
@case
def plugin_path_option(ctx):
    c = Case(ctx, "plugin-path-option")
    d = ctx.dir("dup-a")
    c.expect(c.cmd("plugins", "--plugin-path", d, "--kind", "force"), 0,
             stdout=[r"^dup-force\s+force\s+2,3\s+0\.1\s.*" + re.escape(ctx.file("dup-a", "dup-force")) + "$"])
    c.expect(c.cmd("plugins", "--kind", "force"), 0, not_stdout=[r"^dup-force\s"])
    c.expect(c.cmd("describe", "dup-force", "--plugin-path", d), 0,
             stdout=[r"^dup-force \(force plugin, version 0\.1, dimensions 2,3\)", r"^\s+strength\s+float\s"])
    # the scene's [plugins] path, relative to the scene file
    rel = os.path.relpath(d, c.cwd)
    c.write(f'[plugins]\npath = ["{rel}"]\n')
    c.expect(c.cmd("describe", "dup-force", "--scene", SCENE), 0, stdout=[r"^dup-force \(force plugin"])
    # not found: the directories looked in and MODMD_PLUGIN_PATH are named
    c.expect(c.cmd("describe", "dup-force"), 2,
             [r"^modmd: no plugin called 'dup-force' \(looked for modmd-dup-force\.so in: " + ctx.builtin_re + r"\)$",
              r"^  MODMD_PLUGIN_PATH is not set; add the directory of modmd-dup-force\.so to it"])
    c.env["MODMD_PLUGIN_PATH"] = ctx.dir("abi")
    c.expect(c.cmd("describe", "dup-force", "--plugin-path", ctx.dir("broken")), 2,
             [r"looked for modmd-dup-force\.so in: " + ctx.builtin_re + ", " + re.escape(ctx.dir("abi")) + ", " +
              re.escape(ctx.dir("broken")) + r"\)$",
              r"^  MODMD_PLUGIN_PATH is \"" + re.escape(ctx.dir("abi")) + r"\";"])
    # a broken [plugins] section is reported like in any scene
    c.write('[plugins]\npath = "not-an-array"\n')
    c.expect(c.cmd("describe", "dup-force", "--scene", SCENE), 2,
             [rf"^{re.escape(SCENE)}:2:\d+: error: \[plugins\]: 'path' must be an array of strings"])
    return c


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("modmd")
    ap.add_argument("--plugin-root", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--abi-header", required=True)
    ctx = Ctx(ap.parse_args())
    shutil.rmtree(ctx.work, ignore_errors=True)
    os.makedirs(ctx.work)
    return run_cases(CASES, ctx)


if __name__ == "__main__":
    sys.exit(main())
