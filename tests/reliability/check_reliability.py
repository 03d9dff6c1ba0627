#!/usr/bin/python3
"""Reliability of runs (docs/reliability.md): checkpoints, restarts, signals, write failures.

References: an uninterrupted run of the same scene (LJ with a Langevin thermostat, re-sorting,
and the rdf and minkowski analyzers, whose end-of-run results need their accumulated samples). Every interrupted-and-continued run must
produce an output file whose datasets are bit-identical to the uninterrupted one's, and the
same final state (the final checkpoints compared entry by entry).

  kill-9       20 runs killed (SIGKILL) at random times, continued with --continue
  kill-flush   runs killed inside the output's flush, at each point a kill can hit (the
               journal half written; complete and half applied; applied but not emptied:
               MODMD_TEST_KILL_IN_FLUSH), continued with --continue; no journal is left
  sigterm      SIGTERM: exit status 75, checkpoint written, output closed and not complete;
               the continued run is identical
  sigterm-x2   a second SIGTERM ends the process at once
  sigusr1      SIGUSR1 writes a checkpoint and the run goes on to complete
  disk-full    a file-size limit (RLIMIT_FSIZE) makes the output writes fail mid-run: exit 1,
               message naming the file, last checkpoint readable, the output readable as of it
               (not complete), and --continue goes on in it
  no-overwrite an existing output is not replaced without --overwrite
  failing      a plugin throws in step 150: the failure checkpoint holds the state before it
               (step 149, exact = 0), the regular one (step 100) restarts the fixed scene; a
               restart from the failure checkpoint computes the forces it does not hold
"""
import os, random, resource, signal, subprocess, time
import h5py, numpy as np

from harness import SCENE, check, datasets, enter, finish, parser, run, same, start, wait_for

ap = parser(__doc__)
ap.add_argument("--trials", type=int, default=20)
ap.add_argument("--plugin-root", help="tests/cli test plugins (misbehaving-force)")
args = ap.parse_args()
enter(args)

open("lj.toml", "w").write(SCENE)
def like_reference(c, out):
    """(ok, why, complete) of a finished continuation c into out: its datasets bit-identical to
    ref.h5's, and no journal left next to it."""
    if c.returncode != 0:
        return False, f"exit status {c.returncode}: {c.stderr.strip()}", None
    ok, why = same("ref.h5", out)
    _, complete = datasets(out)
    return ok and not os.path.exists(out + ".journal"), why, complete


# the reference
t0 = time.time()
r = run("lj.toml", "-q", "-o", "ref.h5")
t_ref = time.time() - t0
check(r.returncode == 0, f"reference run ({t_ref:.2f} s): {r.stderr.strip()}")
ref_out, ref_complete = datasets("ref.h5")
check(ref_complete == 1, "reference output complete")
check(not os.path.exists("ref.h5.journal"), "a finished run leaves no journal file")

# ---- kill -9 at random times ----
rng = random.Random(5)
hits = 0
for t in range(args.trials):
    out = f"k{t}.h5"
    p = start("lj.toml", "-q", "-o", out)
    dt_kill = rng.uniform(0.05, 0.95) * t_ref
    time.sleep(dt_kill)
    p.kill()
    p.wait()
    killed = p.returncode == -signal.SIGKILL
    hits += killed
    left = sorted(f for f in os.listdir(".") if f.startswith(f"k{t}."))
    if os.path.exists(out.replace(".h5", ".ckpt.h5")) or os.path.exists(out.replace(".h5", ".ckpt.prev.h5")):
        c = run("--continue", out, "-q")
        how = "continued"
    else:  # killed before the first checkpoint: nothing to continue, start again
        c = run("lj.toml", "-q", "-o", out, "--overwrite")
        how = "restarted from scratch"
    ok, why, complete = like_reference(c, out)
    # (on a failure: the kill time and the files it left, so that a rare case can be replayed)
    check(ok and complete == 1, f"kill -9 trial {t} ({'killed' if killed else 'had finished'}, {how}): "
          f"identical to the uninterrupted run {why}" +
          ("" if ok and complete == 1 else f" (complete = {complete}; killed after {dt_kill:.3f} s of {t_ref:.3f}; files then: {left})"))
check(hits >= args.trials // 2, f"{hits} of {args.trials} trials were really killed mid-run")

# ---- kill -9 inside the output's flush (the window in which the file was once left damaged) ----
# The journaled driver (core/src/journal_vfd.cpp) kills itself at the point named, in the k-th
# flush that writes a journal (one per checkpoint here: 30 of them); the continued run (without
# the hook) must apply or drop the journal and then be the uninterrupted run.
for point in ("journal", "applying", "applied"):
    for k in (2, 17):
        out = f"f_{point}_{k}.h5"
        env = dict(os.environ, MODMD_TEST_KILL_IN_FLUSH=f"{point}:{k}")
        p = subprocess.run([args.modmd, "run", "lj.toml", "-q", "-o", out], capture_output=True, text=True, env=env)
        jfile = out + ".journal"
        jsize = os.path.getsize(jfile) if os.path.exists(jfile) else -1
        # a complete journal is left where the file itself is (or may be) half-updated
        check(p.returncode == -signal.SIGKILL and jsize > 0,
              f"kill in flush {k} at '{point}': killed (status {p.returncode}), journal of {jsize} bytes left")
        c = run("--continue", out, "-q")
        ok, why, complete = like_reference(c, out)
        check(ok and complete == 1,
              f"kill in flush {k} at '{point}', continued: identical to the uninterrupted run, no journal left {why}")

# ---- SIGTERM ----
p = start("lj.toml", "-q", "-o", "term.h5")
wait_for("term.ckpt.h5")
p.send_signal(signal.SIGTERM)
_, err = p.communicate()
check(p.returncode == 75, f"SIGTERM: exit status 75 (got {p.returncode}): {err.strip()}")
check("checkpoint term.ckpt.h5" in err, "SIGTERM: the message names the checkpoint")
with h5py.File("term.ckpt.h5", "r") as f:
    stopped_at = int(f.attrs["step"])
_, complete = datasets("term.h5")
check(complete == 0, f"SIGTERM: output readable and not marked complete (stopped after step {stopped_at})")
c = run("--continue", "term.h5", "-q")
ok, why = same("ref.h5", "term.h5")
check(c.returncode == 0 and ok, f"SIGTERM: the continued run is identical {why} {c.stderr.strip()}")

# a second signal ends it at once: the process is stopped, gets SIGTERM and SIGINT (two
# different signals, so they do not merge into one), and is continued: it must honour the first
# (stop after the step) and die of the second at once
p = start("lj.toml", "-q", "-o", "term2.h5", "--set", "run.steps=200000")
wait_for("term2.ckpt.h5")
p.send_signal(signal.SIGSTOP)
p.send_signal(signal.SIGTERM)
p.send_signal(signal.SIGINT)
p.send_signal(signal.SIGCONT)
_, err = p.communicate()
check(p.returncode in (-signal.SIGTERM, -signal.SIGINT), f"two signals: the process ends at once, killed by the "
      f"second (status {p.returncode}) {err.strip()}")
_, complete = datasets("term2.h5")
check(complete == 0, "two signals: the output is not marked complete")

# ---- SIGUSR1: a checkpoint on request, the run goes on ----
p = start("lj.toml", "-q", "-o", "usr.h5", "--set", "output.checkpoint_every=0", "--set", "run.steps=20000")
time.sleep(0.3 * t_ref)
p.send_signal(signal.SIGUSR1)
wait_for("usr.ckpt.h5")
p.communicate()
_, complete = datasets("usr.h5")
with h5py.File("usr.ckpt.h5", "r") as f:
    step = int(f.attrs["step"])
check(p.returncode == 0 and complete == 1 and 0 < step < 20000,
      f"SIGUSR1: checkpoint at step {step}, run completed (status {p.returncode})")

# ---- write failure: a file-size limit stops the output mid-run ----
def limit():
    resource.setrlimit(resource.RLIMIT_FSIZE, (2_000_000, 2_000_000))

r = subprocess.run([args.modmd, "run", "lj.toml", "-q", "-o", "full.h5", "--set", "output.trajectory_every=2"],
                   capture_output=True, text=True, preexec_fn=limit)
check(r.returncode == 1 and "full.h5" in r.stderr and "File too large" in r.stderr,
      f"disk full: exit 1 naming the file and the system's reason: {r.stderr.strip()[:300]}")
ck_step = -1
try:
    with h5py.File("full.ckpt.h5", "r") as f:
        ck_step = int(f.attrs["step"])
    check(ck_step > 0, f"disk full: the last checkpoint (step {ck_step}) is readable")
except Exception as e:  # noqa: BLE001
    check(False, f"disk full: the last checkpoint is readable ({e})")
# the failed flush commits nothing (core/src/journal_vfd.cpp): the output is the last checkpoint's
try:
    _, complete = datasets("full.h5")
    with h5py.File("full.h5", "r") as f:
        frames = f["particles/all/position/step"][()]
    check(complete == 0 and frames[-1] == ck_step,
          f"disk full: the output is readable as of the last checkpoint (last frame {frames[-1]}, checkpoint "
          f"{ck_step}) and not marked complete ({complete})")
except Exception as e:  # noqa: BLE001
    check(False, f"disk full: the output is readable as of the last checkpoint ({type(e).__name__}: {e})")
c = run("--continue", "full.h5", "-q", "--set", "output.trajectory_every=2")
_, complete = datasets("full.h5") if c.returncode == 0 else (None, None)
check(c.returncode == 0 and complete == 1, f"disk full: with space again the run goes on from the checkpoint "
      f"in full.h5 {c.stderr.strip()[:200]}")
# and ends in the state of an uninterrupted run with the same output schedule
r = run("lj.toml", "-q", "-o", "full_ref.h5", "--set", "output.trajectory_every=2")
with h5py.File("full.ckpt.h5", "r") as a, h5py.File("full_ref.ckpt.h5", "r") as b:
    ok = all(np.array_equal(a["particles/" + k][()], b["particles/" + k][()]) for k in ("x", "v", "f", "id"))
    ok = ok and int(a.attrs["step"]) == int(b.attrs["step"]) == 3000
same_out, why = same("full_ref.h5", "full.h5") if c.returncode == 0 else (False, "")
check(ok and same_out, f"disk full: the continued run ends in the uninterrupted run's final state, and its output "
      f"is that run's (bit-identical) {why}")

# ---- output safety ----
r = run("lj.toml", "-q", "-o", "ref.h5")
check(r.returncode == 2 and "--overwrite" in r.stderr, "an existing output is not replaced without --overwrite")
r = run("lj.toml", "-q", "-o", "/nonexistent-dir/x.h5")
check(r.returncode != 0 and "/nonexistent-dir/x.h5" in r.stderr, f"unwritable output path named: {r.stderr.strip()}")

# ---- a failing plugin: the state before the failing step is checkpointed ----
if args.plugin_root:
    env = dict(os.environ, MODMD_PLUGIN_PATH=os.path.join(args.plugin_root, "misbehaving"))
    bad = SCENE + '\n[[force]]\nplugin = "misbehaving-force"\nmode = "throw"\nat_step = 150\n'
    open("bad.toml", "w").write(bad)
    r = run("bad.toml", "-q", "-o", "bad.h5", env=env)
    check(r.returncode == 1 and "force[1] (misbehaving-force)" in r.stderr and "bad.failed.ckpt.h5" in r.stderr,
          f"failing plugin: exit 1 naming it and the failure checkpoint: {r.stderr.strip()[:300]}")
    with h5py.File("bad.failed.ckpt.h5", "r") as f:
        fstep, exact = int(f.attrs["step"]), int(f.attrs["exact"])
    with h5py.File("bad.ckpt.h5", "r") as f:
        cstep = int(f.attrs["step"])
    check(fstep == 149 and exact == 0 and cstep == 100,
          f"failing plugin: failure checkpoint at step {fstep} (exact = {exact}), regular one at {cstep}")
    # the state before the failing step is that of the uninterrupted run at step 149 (trajectory
    # frames are every 20 steps: compare the failure checkpoint's positions with a run to 149)
    r = run("lj.toml", "-q", "-o", "to149.h5", "--set", "run.steps=149", "--set", "output.checkpoint_every=149")
    with h5py.File("bad.failed.ckpt.h5", "r") as a, h5py.File("to149.ckpt.h5", "r") as b:
        ok = all(np.array_equal(a["particles/" + k][()], b["particles/" + k][()]) for k in ("x", "v", "id"))
    check(ok, "failing plugin: the failure checkpoint holds the positions and velocities before the failing step")
    # the cause fixed (the plugin misbehaves only after the last step): go on from the checkpoint
    open("bad.toml", "w").write(bad.replace("at_step = 150", "at_step = 100000"))
    r = run("bad.toml", "--continue", "bad.h5", "-q", env=env)
    _, complete = datasets("bad.h5") if r.returncode == 0 else (None, None)
    check(r.returncode == 0 and complete == 1, f"failing plugin: the fixed scene goes on from the regular checkpoint "
          f"{r.stderr.strip()[:200]}")
    # a failure checkpoint holds no forces; a restart from it computes them at its positions.
    # Reference: the uninterrupted run's positions after step 150, which velocity Verlet makes
    # from x, v and f at step 149 alone (the thermostat acts on v after the position update).
    r = run("bad.toml", "--restart", "bad.failed.ckpt.h5", "-o", "fromfail.h5", "-q", "--set", "run.steps=150",
            "--set", "output.checkpoint_every=150", env=env)
    r2 = run("lj.toml", "-q", "-o", "to150.h5", "--set", "run.steps=150", "--set", "output.checkpoint_every=150")
    ok = r.returncode == 0 and r2.returncode == 0 and "written after a failure" in r.stderr
    if ok:
        with h5py.File("fromfail.ckpt.h5", "r") as a, h5py.File("to150.ckpt.h5", "r") as b:
            dx = np.max(np.abs(a["particles/x"][()] - b["particles/x"][()]))
            ok = int(a.attrs["step"]) == 150 and dx < 1e-12
    check(ok, f"failing plugin: a restart from the failure checkpoint (forces computed at its state) reaches the "
          f"uninterrupted run's positions at step 150: {r.stderr.strip()[:200]}")

finish()
