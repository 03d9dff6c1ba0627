#!/usr/bin/python3
"""Deliberately bad plugins through `modmd run`.

The test plugins (tests/cli/plugins/misbehaving.cpp, in --plugin-root/misbehaving and
--plugin-root/only-3d):
  misbehaving-force       mode = throw | nan | nan-energy | missing-field | exit, from step at_step on
  misbehaving-thermostat  mode = throw | nan, from step at_step on
  only-3d                 a force with a 3D factory only, loaded in a 2D scene
Every case runs `modmd run scene.toml -q -o OUT.h5` in a fresh directory and checks:
  * a non-zero exit status (1: the run failed; 2: the scene was rejected before the run),
  * stderr naming the component by its scene label (e.g. "force[1] (misbehaving-force)") and,
    for failures during the run, the step ("step 3"),
  * no traceback-like noise: no "terminate called", no signal death,
  * OUT.h5 absent or with the root attribute complete = 0, and, for failures after step 0, its
    trajectory holding the steps before the failing one.
A control case (the same scene with mode chosen never to trigger) must exit 0 with complete = 1,
so a broken scene cannot make every case pass.

Usage: bad_plugins.py MODMD --plugin-root DIR --work DIR
Run by Debian's /usr/bin/python3 (it has h5py).
"""
import argparse
import os
import re
import shutil
import subprocess
import sys

import h5py

SCENE = """\
[system]
dimension = {dim}
seed = 5

[[init]]
plugin = "lattice"
lattice = "square"
cells = [5, 5]
density = 0.7

[neighbours]
plugin = "cell-list"

[[force]]
plugin = "lennard-jones"
{extra}
[integrator]
plugin = "velocity-verlet"
dt = 0.002
{thermostat}
[[analyzer]]
plugin = "thermo"
every = 1

[output]
trajectory_every = 1

[run]
steps = 8
"""

FAILURES = []


def scene(extra="", thermostat="", dim=2):
    return SCENE.format(dim=dim, extra=extra, thermostat=thermostat)


def bad_force(mode, at_step=3):
    return f'\n[[force]]\nplugin = "misbehaving-force"\nmode = "{mode}"\nat_step = {at_step}\n'


def bad_thermostat(mode, at_step=3):
    return f'\n[thermostat]\nplugin = "misbehaving-thermostat"\nmode = "{mode}"\nat_step = {at_step}\n'


def run_case(args, name, text, code, stderr_res, steps_before=None):
    work = os.path.join(args.work, name)
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    with open(os.path.join(work, "scene.toml"), "w") as f:
        f.write(text)
    env = {k: v for k, v in os.environ.items() if k != "MODMD_PLUGIN_PATH"}
    env["MODMD_PLUGIN_PATH"] = ":".join(os.path.join(args.plugin_root, d) for d in ("misbehaving", "only-3d"))
    problems = []
    try:
        r = subprocess.run([args.modmd, "run", "scene.toml", "-q", "-o", "OUT.h5"], cwd=work, env=env,
                           capture_output=True, text=True, timeout=60)
    except subprocess.TimeoutExpired:
        FAILURES.append(f"{name}: modmd run did not finish within 60 s")
        print(f"FAIL {name}: timeout")
        return
    if r.returncode != code:
        problems.append(f"exit status {r.returncode}, expected {code}")
    for rx in stderr_res:
        if not re.search(rx, r.stderr, re.M):
            problems.append(f"stderr does not match {rx!r}")
    for bad in ("terminate called", "Aborted", "Segmentation", "core dumped"):
        if bad in r.stderr:
            problems.append(f"stderr contains {bad!r}")
    out = os.path.join(work, "OUT.h5")
    if os.path.exists(out):
        try:
            with h5py.File(out, "r") as h:
                complete = int(h.attrs.get("complete", -1))
                want = 1 if code == 0 else 0
                if complete != want:
                    problems.append(f"OUT.h5 has complete = {complete}, expected {want}")
                if steps_before is not None:
                    steps = list(h["particles/all/position/step"][()])
                    if steps[: len(steps_before)] != steps_before or (steps and steps[-1] >= max(steps_before) + 1):
                        problems.append(f"OUT.h5 trajectory steps {steps}, expected {steps_before} "
                                        f"(the steps before the failing one)")
        except (OSError, KeyError) as e:
            problems.append(f"cannot read OUT.h5: {e}")
    elif code == 0:
        problems.append("no OUT.h5 after a good run")
    if problems:
        FAILURES.append(f"{name}: " + "; ".join(problems) + f"\n--- stderr:\n{r.stderr}")
        print(f"FAIL {name}: " + "; ".join(problems))
    else:
        errors = [l for l in r.stderr.splitlines() if "error" in l]
        print(f"ok   {name}: {errors[0] if errors else '(no error message)'}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("modmd")
    ap.add_argument("--plugin-root", required=True)
    ap.add_argument("--work", required=True)
    args = ap.parse_args()
    args.modmd = os.path.abspath(args.modmd)
    args.plugin_root = os.path.abspath(args.plugin_root)
    os.makedirs(args.work, exist_ok=True)

    force = re.escape("force[1] (misbehaving-force)")
    thermo = re.escape("[thermostat] (misbehaving-thermostat)")
    before3 = [0, 1, 2]  # trajectory frames written before step 3 fails

    # control: the plugins loaded, misbehaving only after the last step
    run_case(args, "control", scene(bad_force("throw", 100), bad_thermostat("throw", 100)), 0, [])
    run_case(args, "force-throws", scene(bad_force("throw")), 1,
             [force, r"step 3\b", "deliberate failure"], before3)
    run_case(args, "force-throws-at-step-0", scene(bad_force("throw", 0)), 1, [force, r"step 0\b"])
    run_case(args, "force-nan", scene(bad_force("nan")), 1, [force, r"step 3\b", "non-finite force"], before3)
    run_case(args, "force-nan-energy", scene(bad_force("nan-energy")), 1,
             [force, r"step 3\b", "non-finite potential energy"], before3)
    run_case(args, "force-reads-undeclared-field", scene(bad_force("missing-field")), 1,
             [force, r"step 3\b", "'charge'"], before3)
    # exit(0) inside a plugin during the run: not a success (main's exit hook: status 1)
    run_case(args, "force-calls-exit", scene(bad_force("exit")), 1,
             [r"^modmd: error: the process was ended by a call to exit\(\) before the command finished"], before3)
    run_case(args, "thermostat-throws", scene(thermostat=bad_thermostat("throw")), 1,
             [thermo, r"step 3\b", "deliberate failure"], before3)
    run_case(args, "thermostat-nan", scene(thermostat=bad_thermostat("nan")), 1,
             [thermo, r"step 3\b", "non-finite velocity"], before3)
    # a plugin with a 3D factory only, in a 2D scene: rejected before the run, with where
    run_case(args, "3d-only-in-2d", scene('\n[[force]]\nplugin = "only-3d"\n'), 2,
             [re.escape("force[1] (only-3d)"), "does not support dimension 2", r"scene\.toml:\d+:\d+"])

    if FAILURES:
        print(f"\n{len(FAILURES)} case(s) failed:\n")
        for f in FAILURES:
            print(f + "\n")
        return 1
    print("all cases passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
