"""What the reliability tests share: the command line, the work directory, checks, running modmd
and comparing outputs dataset by dataset."""
import argparse, os, shutil, subprocess, sys, time
import h5py, numpy as np

MODMD = None  # the modmd binary (set by enter())
failures = []

# The reliability tests' scene: 256 LJ atoms with a Langevin thermostat (random numbers),
# re-sorting every 4 list builds, g(r) and Minkowski accumulation, trajectory every 20 steps and
# checkpoints every 100.
SCENE = """
[system]
dimension = 3
seed = 17
[[init]]
plugin = "lattice"
lattice = "fcc"
cells = [4, 4, 4]
density = 0.8
[[init]]
plugin = "maxwell-boltzmann"
temperature = 1.2
[neighbours]
plugin = "cell-list"
skin = 0.3
sort_every = 4
[[force]]
plugin = "lennard-jones"
cutoff = 2.5
[integrator]
plugin = "velocity-verlet"
dt = 0.004
[thermostat]
plugin = "langevin"
temperature = 1.0
[[analyzer]]
plugin = "thermo"
every = 10
[[analyzer]]
plugin = "rdf"
every = 100
r_max = 3.0
[[analyzer]]
plugin = "minkowski"
every = 500
r_count = 6
r_stop = 1.0
[output]
trajectory_every = 20
checkpoint_every = 100
[run]
steps = 3000
"""


def parser(doc):
    ap = argparse.ArgumentParser(description=doc)
    ap.add_argument("--modmd", required=True)
    ap.add_argument("--work", required=True)
    return ap


def enter(args):
    """A fresh work directory, which becomes the current one."""
    global MODMD
    MODMD = args.modmd
    work = os.path.abspath(args.work)
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    os.chdir(work)


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)
    return ok


def finish():
    print(f"\n{len(failures)} check(s) failed" if failures else "\nall checks passed")
    sys.exit(1 if failures else 0)


def run(*a, **kw):
    return subprocess.run([MODMD, "run", *a], capture_output=True, text=True, **kw)


def start(*a, **kw):
    return subprocess.Popen([MODMD, "run", *a], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def datasets(path):
    """Every dataset of an output but /parameters, and its `complete` attribute."""
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset) and not name.startswith("parameters"):
                out[name] = obj[()]
        f.visititems(visit)
        complete = int(f.attrs["complete"]) if "complete" in f.attrs else None
    return out, complete


def same(path_a, path_b):
    """(bit-identical, the first difference) of two outputs: every dataset's shape, type and bytes
    (so that NaN equals NaN, as the continuation guarantee means it)."""
    a, _ = datasets(path_a)
    b, _ = datasets(path_b)
    if set(a) != set(b):
        return False, f"datasets differ: {sorted(set(a) ^ set(b))[:5]}"
    for k in a:
        x, y = np.asarray(a[k]), np.asarray(b[k])
        if x.shape != y.shape or x.dtype != y.dtype or x.tobytes() != y.tobytes():
            return False, f"{k} differs"
    return True, ""


def wait_for(path, timeout=30):
    t1 = time.time()
    while not os.path.exists(path) and time.time() - t1 < timeout:
        time.sleep(0.01)
    return os.path.exists(path)
