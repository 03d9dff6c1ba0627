"""Physical check of the constant-force example plugin on an H5MD file written by modmd.

Free particles (no pair forces) under a constant force F move exactly on
    u(t) = u(0) + v(0) t + F t^2 / (2 m),   v(t) = v(0) + F t / m
(u: unwrapped position = position + image * box edges), and velocity Verlet reproduces that to
rounding error. The potential U = -sum_i F . u_i makes K + U a constant of motion, and thermo's
potential_energy must equal U / N. F and m are read from the resolved scene stored in the file
(/parameters/scene), so --set overrides are honoured.

usage: check_constant_force.py out.h5
"""
import sys
import tomllib

import h5py
import numpy as np

TOL = 1e-9


def fail(msg):
    print(f"check_constant_force: FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def box_lengths(edges, nframes):
    """Box edge lengths per frame, (frames, D), from /particles/all/box/edges: a static dataset
    or an H5MD time series, each entry a D-vector or the D x D matrix of edge vectors (which
    must be diagonal: modmd boxes are orthorhombic)."""
    e = edges["value"][()] if isinstance(edges, h5py.Group) else np.repeat(edges[()][None], nframes, 0)
    if e.ndim == 3:
        off = e - np.einsum("fij,ij->fij", e, np.eye(e.shape[1]))
        if np.any(off != 0.0):
            fail("box edges are not a diagonal matrix")
        e = np.einsum("fii->fi", e)
    if e.shape[0] != nframes:
        fail(f"{e.shape[0]} box frames for {nframes} position frames")
    return e


def main(path):
    with h5py.File(path, "r") as f:
        if f.attrs.get("complete") != 1:
            fail(f"{path} is not marked complete")
        scene = tomllib.loads(f["parameters/scene"][()].decode())
        forces = [c for c in scene.get("force", []) if c["plugin"] == "constant-force"]
        if len(forces) != 1 or len(scene["force"]) != 1:
            fail("expected exactly one [[force]], the constant-force plugin")
        inits = [c for c in scene["init"] if "mass" in c]
        if len(inits) != 1:
            fail("expected one initializer that sets the mass")
        F = np.array(forces[0]["field"], dtype=float)
        m = float(inits[0]["mass"])
        dim = scene["system"]["dimension"]
        if F.shape != (dim,):
            fail(f"field {F} does not have {dim} entries")
        if not np.any(F != 0.0):
            fail("the field is zero: nothing to check")

        pos = f["particles/all/position"]
        x = pos["value"][()]                      # (frames, N, D), wrapped into the box
        t = pos["time"][()]
        steps = pos["step"][()]
        img = f["particles/all/image/value"][()]  # (frames, N, D)
        L = box_lengths(f["particles/all/box/edges"], len(f["particles/all/position/step"]))
        v = f["particles/all/velocity/value"][()]
        ids = f["particles/all/id/value"][()]
        obs = f["observables"]
        pe_steps = obs["potential_energy/step"][()]
        pe = obs["potential_energy/value"][()]
        te = obs["total_energy/value"][()]

    nframes, n, d = x.shape
    if d != dim or n < 1 or nframes < 3:
        fail(f"unexpected trajectory shape {x.shape}")
    if not np.all(ids == ids[0]):
        fail("particle ids change between frames")
    if t[0] != 0.0 or steps[0] != 0:
        fail("the first frame is not step 0")

    u = x + img * L[:, None, :]
    tt = t[:, None, None]
    u_exact = u[0] + v[0] * tt + F * tt**2 / (2.0 * m)
    v_exact = v[0] + F * tt / m
    err_x = np.max(np.abs(u - u_exact))
    err_v = np.max(np.abs(v - v_exact))
    print(f"frames {nframes}, particles {n}, t_end {t[-1]}, F = {F}, m = {m}")
    print(f"max |u - u_exact| = {err_x:.3e}, max |v - v_exact| = {err_v:.3e}")
    if not err_x < TOL:
        fail(f"positions deviate from x0 + v0 t + F t^2 / 2m by {err_x:.3e} (tolerance {TOL})")
    if not err_v < TOL:
        fail(f"velocities deviate from v0 + F t / m by {err_v:.3e} (tolerance {TOL})")
    # The force must have moved the particles visibly, across the periodic boundary.
    drift = np.max(np.abs(F * t[-1] ** 2 / (2.0 * m)))
    if not drift > np.max(L[0]):
        fail(f"the field displaced the particles by only {drift} (< box edge): the test is too weak")
    if not np.any(img[-1] != 0):
        fail("no particle crossed the periodic boundary: the image counters were not exercised")

    # Potential energy per particle from thermo at the trajectory steps: U / N = -sum F . u / N.
    common = np.intersect1d(steps, pe_steps)
    if len(common) < 3:
        fail("thermo and the trajectory share fewer than 3 sample steps")
    for s in common:
        k = int(np.nonzero(steps == s)[0][0])
        j = int(np.nonzero(pe_steps == s)[0][0])
        u_pot = -np.sum(u[k] @ F) / n
        if not abs(pe[j] - u_pot) < TOL * max(1.0, abs(u_pot)):
            fail(f"step {s}: thermo potential_energy {pe[j]!r} != -sum F . u / N = {u_pot!r}")
    drift_e = np.max(np.abs(te - te[0]))
    print(f"total energy per particle {te[0]:.12g}, max drift {drift_e:.3e}")
    if not drift_e < TOL * max(1.0, abs(te[0])):
        fail(f"total energy drifts by {drift_e:.3e}: U = -F . u is not the potential of the force")
    print("check_constant_force: OK")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    main(sys.argv[1])
