"""Progress lines of long CLI work: shown on a terminal or with --progress, absent otherwise.

  progress.py MODMD --examples DIR --work DIR

For `modmd run` (its step line, and the lubachevsky-stillinger and soft-compress packers while it
initializes), `modmd sweep` (runs done / total) and `modmd compare integrators` (run k of n), with
stderr
- a pipe: no carriage return on stderr (a log gets no progress line), sweep's plain per-run line;
- a pipe and --progress: the line with its counter, elapsed time and ETA;
- a pseudo-terminal: the same line without any flag;
- a pseudo-terminal and -q: nothing.
"""
import argparse
import os
import pty
import shutil
import subprocess
import sys

ap = argparse.ArgumentParser()
ap.add_argument("modmd")
ap.add_argument("--examples", required=True)
ap.add_argument("--work", required=True)
a = ap.parse_args()
shutil.rmtree(a.work, ignore_errors=True)
os.makedirs(a.work)
os.chdir(a.work)
failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def stderr_of(args, on_pty=False):
    """The command's stderr, from a pipe or from a pseudo-terminal (bytes decoded as they are: no
    newline translation, so that carriage returns stay)."""
    if not on_pty:
        p = subprocess.run([a.modmd, *args], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        return p.returncode, p.stderr.decode(errors="replace")
    master, slave = pty.openpty()
    p = subprocess.Popen([a.modmd, *args], stdout=subprocess.DEVNULL, stderr=slave)
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 4096)
        except OSError:  # EIO: the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    return p.wait(), b"".join(chunks).decode(errors="replace")


def write(name, text):
    with open(name, "w") as f:
        f.write(text)
    return name


PACKED = """
[system]
dimension = 2
seed = 4
[[init]]
plugin = "{packer}"
count = 300
packing_fraction = 0.5
quiet = true
[[init]]
plugin = "maxwell-boltzmann"
temperature = 1.0
[integrator]
plugin = "velocity-verlet"
dt = 0.001
[output]
file = "{packer}.h5"
[run]
steps = 300
"""
for packer, marker in [("lubachevsky-stillinger", "lubachevsky-stillinger: packing fraction"),
                       ("soft-compress", "soft-compress: radii at")]:
    scene = write(packer + ".toml", PACKED.format(packer=packer))
    runs = {
        "pipe": stderr_of(["run", scene, "--overwrite"]),
        "pipe --progress": stderr_of(["run", scene, "--overwrite", "--progress"]),
        "pty": stderr_of(["run", scene, "--overwrite"], on_pty=True),
        "pty -q": stderr_of(["run", scene, "--overwrite", "-q"], on_pty=True),
    }
    for how, (rc, err) in runs.items():
        check(rc == 0, f"{packer}: run ({how})")
    for how in ("pipe --progress", "pty"):
        err = runs[how][1]
        check("\rstep 300/300" in err and "steps/s" in err and "ETA" in err, f"{packer}, {how}: the run's step line")
        check("\r" + marker in err and "elapsed" in err, f"{packer}, {how}: the packer's progress line")
    for how in ("pipe", "pty -q"):
        err = runs[how][1]
        check("\r" not in err and marker not in err and "step 300/300" not in err,
              f"{packer}, {how}: no progress line ({err[:200]!r})")

# ---- sweep ----
base = write("sweep-base.toml", PACKED.format(packer="lubachevsky-stillinger").replace("count = 300", "count = 50"))
sweep = write("sweep.toml", f'''scene = "{base}"
set = ["run.steps=20"]
[[axis]]
key = "integrator.dt"
name = "dt"
values = [0.001, 0.002]
''')
rc, err = stderr_of(["sweep", sweep, "-o", "sw-pipe"])
check(rc == 0 and "\r" not in err and "modmd sweep: 1/2 done, 1 running, 0 failed, elapsed" in err,
      "sweep, pipe: a plain line per finished run")
rc, err = stderr_of(["sweep", sweep, "-o", "sw-flag", "--progress"])
check(rc == 0 and "\rmodmd sweep: 2/2 done, 0 running, 0 failed  elapsed" in err, "sweep, --progress: the line")
rc, err = stderr_of(["sweep", sweep, "-o", "sw-pty"], on_pty=True)
check(rc == 0 and "\rmodmd sweep: 2/2 done" in err, "sweep, pty: the line")
rc, err = stderr_of(["sweep", sweep, "-o", "sw-q", "-q"], on_pty=True)
check(rc == 0 and "done, " not in err, "sweep, pty -q: no progress")

# ---- compare ----
osc = os.path.join(a.examples, "harmonic-oscillator.toml")
cmp = ["compare", "integrators", osc, "--repeat", "1", "--time", "1", "--dt", "0.1,0.05",
       "--integrators", "velocity-verlet,leapfrog"]
rc, err = stderr_of(cmp + ["--progress"])
check(rc == 0 and "\rmodmd compare: run 4/4 (leapfrog, dt = 0.05)" in err, "compare, --progress: run k of n")
rc, err = stderr_of(cmp, on_pty=True)
check(rc == 0 and "\rmodmd compare: run 1/4 (velocity-verlet, dt = 0.1)" in err, "compare, pty: run k of n")
rc, err = stderr_of(cmp)
check(rc == 0 and "\r" not in err and "modmd compare: run" not in err, "compare, pipe: no progress line")

if failures:
    print(f"{len(failures)} check(s) failed")
    sys.exit(1)
print("all checks passed")
