#!/usr/bin/python3
"""Attacks on a run's files and on its numbers (docs/reliability.md): each starts runs, attacks
them, then checks what modmd did and what is left on disk.

  foreign      a checkpoint of another run (different N; same N, another scene; one left
               behind by an --overwrite run) put in place of the output's own: --continue refuses
               it naming both runs, and the output is untouched
  legacy       a version-1 checkpoint (no run id, no checksums): not appended to an output; a
               restart into a new output goes on with a warning
  damaged      the newest checkpoint changed on disk (bytes of /particles/x; a component's plugin
               attribute): --continue falls back to .prev, naming the damage, and the result is the
               uninterrupted run's; both damaged: refused, output untouched
  writers      a second run, an --overwrite run, --continue and --restart while a run writes: all
               refused at once naming its pid; the running run ends as if alone. Two runs started
               together on one new output: one runs, the other is refused
  names        --continue honours the scene's [output] checkpoint name; a new run does not replace
               the checkpoint of another run's output (not even with --overwrite)
  guard        an unstable harmonic trap and LJ at too large a time step: the divergence guard stops
               them (exit 1, step and observable named), the failure checkpoint is within the
               bound, the output is not marked complete; the same scenes at a sane step complete
  files        [output] file = "" refused; a full device (/dev/full) reported with the system's
               reason; a read-only directory reported as not writable
"""
import os, shutil, signal, time
import h5py

from harness import SCENE, check, datasets, enter, finish, parser, run, same, start, wait_for

enter(parser(__doc__).parse_args())

TRAP = os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../examples/harmonic-oscillator.toml")
open("lj.toml", "w").write(SCENE.replace("steps = 3000", "steps = 300"))
# 20 particles in a harmonic trap (omega = 1) filling a box of 4, with a checkpoint file
open("trap.toml", "w").write(open(TRAP).read().replace('file = "harmonic-oscillator.h5"',
                                                     "trajectory_every = 1\ncheckpoint_every = 50"))


def complete(path):
    return datasets(path)[1]


def short(r):
    return f"(status {r.returncode}) {r.stderr.strip()[:400]}"


def temperature(ckpt):
    """The guard's temperature of a checkpoint (unit masses): sum v^2 / (D N)."""
    with h5py.File(ckpt, "r") as f:
        v = f["particles/v"][()]
        return float((v ** 2).sum() / v.size), int(f.attrs["step"]), float(f["box/lengths"][()].min())


# references: uninterrupted runs of 300 and 400 steps
for steps in (300, 400):
    r = run("lj.toml", "-q", "-o", f"ref{steps}.h5", "--set", f"run.steps={steps}",
            "--set", f"output.checkpoint=ref{steps}.ckpt.h5")
    check(r.returncode == 0 and complete(f"ref{steps}.h5") == 1, f"reference run of {steps} steps {short(r)}")


def finished_run(out, *extra):
    r = run("lj.toml", "-q", "-o", out, *extra)
    check(r.returncode == 0, f"run into {out} {' '.join(extra)} {short(r)}")


# ---- foreign checkpoints ----
finished_run("a.h5")
own = "a.own.ckpt.h5"
shutil.copy("a.ckpt.h5", own)
finished_run("n500.h5", "--set", "init.0.cells=[5, 5, 5]")  # another N (500)
finished_run("other.h5", "--set", "system.seed=99")           # same N, another scene
for source, what, words in (("n500.ckpt.h5", "another N", ["500 particles", "256 particles"]),
                            ("other.ckpt.h5", "same N, another scene", ["scenes differ"])):
    shutil.copy(source, "a.ckpt.h5")
    r = run("--continue", "a.h5", "-q", "--set", "run.steps=400")
    ok, why = same("ref300.h5", "a.h5")
    check(r.returncode == 2 and "a.ckpt.h5" in r.stderr and "belongs to another run" in r.stderr and
          all(w in r.stderr for w in words), f"foreign checkpoint ({what}): --continue refused {short(r)}")
    check(ok and complete("a.h5") == 1, f"foreign checkpoint ({what}): the output is untouched {why}")
shutil.copy(own, "a.ckpt.h5")

# left behind: a new run into a.h5 (--overwrite) is killed before its first checkpoint; the
# checkpoint in place is the replaced run's
p = start("lj.toml", "-q", "-o", "a.h5", "--overwrite", "--set", "run.steps=1000000",
          "--set", "output.checkpoint_every=1000000")
wait_for("a.h5.lock")
time.sleep(0.5)
p.kill()
p.wait()
with h5py.File("a.ckpt.h5", "r") as f, h5py.File("a.h5", "r") as g:
    ids = (f.attrs["run_id"], g["parameters"].attrs["run_id"].decode())
r = run("--continue", "a.h5", "-q")
check(r.returncode == 2 and "belongs to another run" in r.stderr and ids[0] != ids[1] and
      all(i in r.stderr for i in ids), f"checkpoint left behind by the replaced run: --continue refused, naming "
      f"both run ids {short(r)}")
check(complete("a.h5") == 0, "checkpoint left behind: the killed run's output stays incomplete")

# ---- a checkpoint of format version 1 (no run id, no checksums) ----
finished_run("v1.h5")
with h5py.File("v1.ckpt.h5", "r+") as f:
    f.attrs["version"] = 1
    del f.attrs["run_id"]
r = run("--continue", "v1.h5", "-q", "--set", "run.steps=400")
check(r.returncode == 2 and "older modmd" in r.stderr and "-o NEW.h5" in r.stderr and complete("v1.h5") == 1,
      f"version-1 checkpoint: not appended to its output {short(r)}")
r = run("--restart", "v1.ckpt.h5", "-q", "-o", "v1-new.h5", "--set", "run.steps=400",
        "--set", "output.checkpoint=v1-new.ckpt.h5")
check(r.returncode == 0 and "older modmd" in r.stderr and complete("v1-new.h5") == 1,
      f"version-1 checkpoint: a restart into a new output goes on, with a warning {short(r)}")

# ---- a damaged newest checkpoint: --continue falls back to .prev ----
def damage_x(path):
    with h5py.File(path, "r") as f:
        at = f["particles/x"].id.get_offset()
    with open(path, "r+b") as g:
        g.seek(at + 96)
        b = g.read(8)
        g.seek(at + 96)
        g.write(bytes(x ^ 0x5A for x in b))


def damage_plugin(path):
    with h5py.File(path, "r+") as f:
        g = f["components/force[0]"]
        del g.attrs["plugin"]
        g.attrs["plugin"] = ""


for how, damage, part in (("bytes of /particles/x", damage_x, "/particles"),
                          ("a component's plugin attribute", damage_plugin, "/components/force[0]")):
    shutil.rmtree("d", ignore_errors=True)
    os.makedirs("d")
    finished_run("d/d.h5")
    damage("d/d.ckpt.h5")
    r = run("--continue", "d/d.h5", "-q", "--set", "run.steps=400")
    ok, why = same("ref400.h5", "d/d.h5") if r.returncode == 0 else (False, "")
    check(r.returncode == 0 and "d/d.ckpt.h5: is damaged" in r.stderr and part in r.stderr and
          "using the previous checkpoint d/d.ckpt.prev.h5" in r.stderr,
          f"damaged checkpoint ({how}): --continue names it and goes on from .prev {short(r)}")
    check(ok and complete("d/d.h5") == 1, f"damaged checkpoint ({how}): the result is the uninterrupted run's {why}")

shutil.rmtree("d", ignore_errors=True)
os.makedirs("d")
finished_run("d/d.h5")
damage_x("d/d.ckpt.h5")
damage_x("d/d.ckpt.prev.h5")
r = run("--continue", "d/d.h5", "-q", "--set", "run.steps=400")
ok, why = same("ref300.h5", "d/d.h5")
check(r.returncode == 2 and "no usable checkpoint" in r.stderr and r.stderr.count("is damaged") == 2 and ok and
      complete("d/d.h5") == 1, f"both checkpoints damaged: refused, the output untouched {why} {short(r)}")
r = run("--restart", "d/d.ckpt.h5", "-q", "-o", "d/e.h5")
check(r.returncode == 2 and "is damaged" in r.stderr and "d/d.ckpt.prev.h5" in r.stderr and
      not os.path.exists("d/e.h5"), f"--restart of a damaged checkpoint: refused, naming the previous one {short(r)}")

# ---- two writers ----
w = start("lj.toml", "-q", "-o", "w.h5", "--set", "run.steps=400")
wait_for("w.ckpt.h5")
w.send_signal(signal.SIGSTOP)  # holds its files while the attacks run
pid = str(w.pid)
for what, cmd in (("a second run", ["lj.toml", "-q", "-o", "w.h5"]),
                  ("a second run with --overwrite", ["lj.toml", "-q", "-o", "w.h5", "--overwrite"]),
                  ("--continue", ["--continue", "w.h5", "-q"]),
                  ("--restart", ["--restart", "w.ckpt.h5", "-q"])):
    t0 = time.time()
    r = run(*cmd)
    check(r.returncode == 2 and "in use by modmd process " + pid in r.stderr and time.time() - t0 < 10,
          f"{what} while a run writes: refused at once, naming its pid {short(r)}")
w.send_signal(signal.SIGCONT)
_, err = w.communicate()
ok, why = same("ref400.h5", "w.h5") if w.returncode == 0 else (False, "")
check(w.returncode == 0 and ok and complete("w.h5") == 1, f"the attacked run ends as if alone {why} {err.strip()}")
left = [f for f in ("w.h5.lock", "w.ckpt.h5.lock") if os.path.exists(f)]
check(not left, f"the run leaves no lock file: {left}")

# two runs started together on one new output (the check-then-create race): one writes it
for trial in range(3):
    out = f"race{trial}.h5"
    p1 = start("lj.toml", "-q", "-o", out, "--set", "run.steps=400")
    p2 = start("lj.toml", "-q", "-o", out, "--set", "run.steps=400")
    e1, e2 = p1.communicate()[1], p2.communicate()[1]
    codes = sorted([p1.returncode, p2.returncode])
    refused = e2 if p2.returncode == 2 else e1
    ok, why = same("ref400.h5", out) if codes == [0, 2] else (False, "")
    check(codes == [0, 2] and ("in use by modmd process" in refused or "the output file exists" in refused) and ok,
          f"two runs started together ({trial}): one runs (identical to the uninterrupted run {why}), the other "
          f"is refused (status {codes}): {refused.strip()[:200]}")

# ---- checkpoint names ----
finished_run("named.h5", "--set", "output.checkpoint=custom.ckpt.h5")
r = run("--continue", "named.h5", "-q", "--set", "run.steps=400")
with h5py.File("custom.ckpt.h5", "r") as f:
    step = int(f.attrs["step"])
ok, why = same("ref400.h5", "named.h5") if r.returncode == 0 else (False, "")
check(r.returncode == 0 and step == 400 and ok and not os.path.exists("named.ckpt.h5"),
      f"--continue without a scene file uses the checkpoint its scene names {why} {short(r)}")

finished_run("first.h5", "--set", "output.checkpoint=shared.ckpt.h5")
before = open("shared.ckpt.h5", "rb").read()
for extra in ([], ["--overwrite"]):
    r = run("lj.toml", "-q", "-o", "second.h5", "--set", "output.checkpoint=shared.ckpt.h5", *extra)
    check(r.returncode == 2 and "belongs to the output first.h5" in r.stderr and not os.path.exists("second.h5") and
          open("shared.ckpt.h5", "rb").read() == before,
          f"a new run {' '.join(extra)} does not replace the checkpoint of another run's output {short(r)}")
os.remove("first.h5")
r = run("lj.toml", "-q", "-o", "second.h5", "--set", "output.checkpoint=shared.ckpt.h5")
check(r.returncode == 2 and "checkpoint file exists" in r.stderr and "--overwrite" in r.stderr,
      f"a checkpoint whose output is gone is replaced only with --overwrite {short(r)}")

# ---- the divergence guard ----
def guard_case(name, scene, extra, bound):
    """A run that must trip the guard: exit 1 naming the step and the temperature, a failure
    checkpoint within `bound(L)` (the temperature of unit masses), output not complete."""
    out = name + ".h5"
    r = run(scene, "-q", "-o", out, *extra)
    ok = r.returncode == 1 and "the temperature" in r.stderr and "is above the bound" in r.stderr
    T, step, L = temperature(name + ".failed.ckpt.h5") if os.path.exists(name + ".failed.ckpt.h5") else (None, -1, 0)
    check(ok and f"step {step + 1}:" in r.stderr, f"{name}: the guard stops the run at step {step + 1} {short(r)}")
    check(T is not None and T <= bound(L), f"{name}: the failure checkpoint (step {step}) is within the bound: "
          f"T = {T} <= {bound(L) if T is not None else None}")
    with h5py.File(out, "r") as f:
        last = int(f["particles/all/position/step"][-1])
        check(int(f.attrs["complete"]) == 0 and last == step,
              f"{name}: the output is not complete and ends with the last state within the bound (step {last})")


guard_case("trap", "trap.toml", ["--set", "integrator.dt=2.01"], lambda L: (10 * L) ** 2 / 2.01 ** 2 / 3)
guard_case("trap100", "trap.toml", ["--set", "integrator.dt=2.01", "--set", "run.max_temperature=100",
                                    "--set", "output.checkpoint_every=0"], lambda L: 100)
guard_case("ljdt", "lj.toml", ["--set", "integrator.dt=0.05", "--set", "run.steps=3000"],
           lambda L: (10 * L) ** 2 / 0.05 ** 2 / 3)
r = run("trap.toml", "-q", "-o", "trapdrift.h5", "--set", "integrator.dt=2.01", "--set", "run.max_temperature=1e30",
        "--set", "run.max_energy_drift=1")
check(r.returncode == 1 and "max_energy_drift = 1" in r.stderr and complete("trapdrift.h5") == 0,
      f"trap: the energy bound stops the run when set {short(r)}")
for what, extra in (("the trap at dt = 0.1", ["trap.toml", "--set", "run.max_energy_drift=0.05"]),
                    ("LJ at dt = 0.004", ["lj.toml", "--set", "run.steps=2000"])):
    out = "sane-" + extra[0].replace(".toml", ".h5")
    r = run(*extra, "-q", "-o", out)
    check(r.returncode == 0 and complete(out) == 1, f"the guard lets {what} run to the end {short(r)}")

# ---- files ----
open("nofile.toml", "w").write(SCENE.replace("[output]\n", '[output]\nfile = ""\n'))
for how in (["nofile.toml"], ["lj.toml", "--set", 'output.file=""']):
    before = set(os.listdir("."))
    r = run(*how, "-q")
    check(r.returncode == 2 and "[output] file is empty" in r.stderr and set(os.listdir(".")) == before,
          f"an empty output name ({' '.join(how)}) is refused and nothing is written {short(r)}")

for target, extra in (("full.ckpt.h5.tmp", ["-o", "full.h5"]), ("full2.h5", ["-o", "full2.h5", "--overwrite"])):
    os.symlink("/dev/full", target)
    r = run("lj.toml", "-q", *extra)
    check(r.returncode == 1 and "No space left on device" in r.stderr,
          f"a full device ({target} on /dev/full): reported with the system's reason {short(r)}")

os.makedirs("ro")
finished_run("ro/r.h5")
os.chmod("ro", 0o555)
as_nobody = {"user": 65534, "group": 65534, "extra_groups": []} if os.geteuid() == 0 else {}
for what, cmd in (("--continue", ["--continue", "ro/r.h5", "-q", "--set", "run.steps=400"]),
                  ("a new run", ["lj.toml", "-q", "-o", "ro/new.h5"])):
    r = run(*cmd, **as_nobody)
    check(r.returncode == 2 and "the directory ro is not writable" in r.stderr and "damaged" not in r.stderr,
          f"a read-only directory ({what}) is reported as such {short(r)}")
os.chmod("ro", 0o755)
check(complete("ro/r.h5") == 1, "a read-only directory: the output in it is untouched")

finish()
