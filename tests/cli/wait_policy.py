"""modmd chooses OpenMP's passive wait policy on a busy machine unless the environment chooses
one (modmd/wait_policy.hpp): the process that runs the scene has OMP_WAIT_POLICY=passive when
neither OMP_WAIT_POLICY nor GOMP_SPINCOUNT was set and the load average is at least half the
cores, none when the machine is idle, keeps the user's choice always, and the re-executed
program still does what its command line asks (same arguments, same output).
Reference: the environment of the running process, read from /proc/PID/environ, against the
load average read here before and after."""
import argparse
import os
import pathlib
import subprocess
import sys
import time

from bad_scenes import BASE
from cli_common import run_cases


def scene_text(steps):
    """bad_scenes.py's valid LJ scene on 4000 atoms and 2 threads, for `steps` steps."""
    return (BASE.replace("cells = [4, 4, 4]", "cells = [10, 10, 10]").replace("trajectory_every = 5", "trajectory_every = 0")
            .replace("steps = 10", f"steps = {steps}\nthreads = 2"))


class Case:
    def __init__(self, name):
        self.name = name
        self.problems = []


def environment_of(modmd, work, env, name):
    """Starts a long run with `env`, reads its environment once it has re-executed (or the run
    ended), stops it. Returns the environment as a dict."""
    scene = work / f"{name}.toml"
    scene.write_text(scene_text(100000))
    p = subprocess.Popen([modmd, "run", str(scene), "--overwrite", "-q", "-o", str(work / f"{name}.h5")],
                         env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    seen = {}
    try:
        deadline = time.time() + 20
        while time.time() < deadline and p.poll() is None:
            try:
                raw = pathlib.Path(f"/proc/{p.pid}/environ").read_bytes()
                exe = os.readlink(f"/proc/{p.pid}/exe")
            except OSError:
                break
            seen = dict(kv.split("=", 1) for kv in raw.decode(errors="replace").split("\0") if "=" in kv)
            # the run is going once the process is modmd itself and has loaded its plugins
            if pathlib.Path(exe).name == "modmd" and "modmd-lennard-jones" in pathlib.Path(f"/proc/{p.pid}/maps").read_text():
                break
            time.sleep(0.05)
    finally:
        p.kill()
        p.wait()
    return seen


def base_env():
    env = dict(os.environ)
    env.pop("OMP_WAIT_POLICY", None)
    env.pop("GOMP_SPINCOUNT", None)
    return env


def load_state():
    """'busy', 'idle' or None (near the rule's boundary: no expectation)."""
    load = float(pathlib.Path("/proc/loadavg").read_text().split()[0])
    cores = len(os.sched_getaffinity(0))
    if load >= 0.6 * cores:
        return "busy"
    if load <= 0.4 * cores:
        return "idle"
    return None


def case_default_by_load(a):
    c = Case("no choice in the environment: passive on a busy machine, the runtime's default on an idle one")
    before = load_state()
    seen = environment_of(a.modmd, a.work, base_env(), "default")
    after = load_state()
    got = seen.get("OMP_WAIT_POLICY")
    if before == after == "busy" and got != "passive":
        c.problems.append(f"busy machine: OMP_WAIT_POLICY in the run {got!r}, expected 'passive'")
    if before == after == "idle" and got is not None:
        c.problems.append(f"idle machine: OMP_WAIT_POLICY in the run {got!r}, expected none")
    if not seen:
        c.problems.append("the run's environment could not be read")
    return c


def case_user_policy_kept(a):
    c = Case("OMP_WAIT_POLICY=active given: kept")
    env = base_env()
    env["OMP_WAIT_POLICY"] = "active"
    seen = environment_of(a.modmd, a.work, env, "active")
    if seen.get("OMP_WAIT_POLICY") != "active":
        c.problems.append(f"OMP_WAIT_POLICY in the run: {seen.get('OMP_WAIT_POLICY')!r}")
    return c


def case_spincount_kept(a):
    c = Case("GOMP_SPINCOUNT given: no wait policy added")
    env = base_env()
    env["GOMP_SPINCOUNT"] = "1000"
    seen = environment_of(a.modmd, a.work, env, "spin")
    if "OMP_WAIT_POLICY" in seen or seen.get("GOMP_SPINCOUNT") != "1000":
        c.problems.append(f"environment in the run: OMP_WAIT_POLICY={seen.get('OMP_WAIT_POLICY')!r}, "
                          f"GOMP_SPINCOUNT={seen.get('GOMP_SPINCOUNT')!r}")
    return c


def case_same_result(a):
    c = Case("the run (re-executed on a busy machine) does what its arguments ask: same energies as with the policy given")
    outs = []
    for name, env in (("by the rule", base_env()), ("given", dict(base_env(), OMP_WAIT_POLICY="passive"))):
        scene = a.work / f"short-{name}.toml"
        scene.write_text(scene_text(50))
        r = subprocess.run([a.modmd, "run", str(scene), "--overwrite", "-o", str(a.work / f"short-{name}.h5")],
                           env=env, capture_output=True, text=True, timeout=120)
        if r.returncode != 0:
            c.problems.append(f"{name}: exit status {r.returncode}: {r.stderr.strip()[-300:]}")
        outs.append([line for line in r.stdout.splitlines() if "energy" in line or "temperature" in line])
    if not c.problems and (not outs[0] or outs[0] != outs[1]):
        c.problems.append(f"summaries differ or are empty: {outs[0]} / {outs[1]}")
    return c


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("modmd")
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    a.work = pathlib.Path(a.work)
    a.work.mkdir(parents=True, exist_ok=True)
    return run_cases([case_default_by_load, case_user_policy_kept, case_spincount_kept, case_same_result], a)


if __name__ == "__main__":
    sys.exit(main())
