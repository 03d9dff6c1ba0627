"""H5MD output read back with h5py and with MDAnalysis' H5MD reader (where installed).

Runs a short LJ scene with modmd, then checks the H5MD 1.1 layout (de Buyl et al. 2014), the
resolved scene in /parameters, the `complete` attribute, and physical consistency of what was
written: unwrapped positions (position + image * edges) move by at most v_max * dt * interval
between frames, and the observables match a direct recomputation from the stored velocities.
"""
import os
import subprocess
import sys
import tomllib

import h5py
import numpy as np

modmd = sys.argv[1]
scene = """
[system]
seed = 5
[[init]]
plugin = "lattice"
lattice = "fcc"
cells = [4, 4, 4]
density = 0.8
[[init]]
plugin = "maxwell-boltzmann"
temperature = 2.0
[neighbours]
plugin = "cell-list"
[[force]]
plugin = "lennard-jones"
[integrator]
plugin = "velocity-verlet"
dt = 0.005
[[analyzer]]
plugin = "thermo"
every = 10
[output]
trajectory_every = 10
[run]
steps = 200
"""
failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


with open("h5md_scene.toml", "w") as f:
    f.write(scene)
if os.path.exists("h5md_out.h5"):
    os.remove("h5md_out.h5")
subprocess.run([modmd, "run", "h5md_scene.toml", "-q", "-o", "h5md_out.h5", "--set", "output.author=Tester"],
               check=True)

with h5py.File("h5md_out.h5", "r") as f:
    check(f.attrs["complete"] == 1, "root attribute complete = 1 after a finished run")
    check(list(f["h5md"].attrs["version"]) == [1, 1], "/h5md version 1.1")
    check(f["h5md/creator"].attrs["name"] == b"modmd" or f["h5md/creator"].attrs["name"] == "modmd",
          "/h5md/creator name")
    author = f["h5md/author"].attrs["name"]
    check((author.decode() if isinstance(author, bytes) else author) == "Tester", "/h5md/author from --set")
    part = f["particles/all"]
    n = 256
    for name, shape in [("position", (21, n, 3)), ("velocity", (21, n, 3)), ("image", (21, n, 3)), ("id", (21, n))]:
        check(name in part and part[name + "/value"].shape == shape, f"{name}/value shape {shape}")
        check(list(part[name + "/step"][:]) == list(range(0, 201, 10)), f"{name}/step 0..200 by 10")
        check(np.allclose(part[name + "/time"][:], 0.005 * np.arange(0, 201, 10)), f"{name}/time")
    box = part["box"]
    check(box.attrs["dimension"] == 3, "box dimension 3")
    check([b.decode() if isinstance(b, bytes) else b for b in box.attrs["boundary"]] == ["periodic"] * 3,
          "box boundary periodic")
    check(box["edges/value"].shape == (21, 3, 3), "box edges: a 3x3 matrix per frame")
    L = np.diag(box["edges/value"][0])
    check(np.allclose(L, (256 / 0.8) ** (1 / 3)), "box edges from the lattice density")
    pos = part["position/value"][:]
    img = part["image/value"][:]
    vel = part["velocity/value"][:]
    ids = part["id/value"][:]
    check((ids == np.arange(n)).all(), "particles stored in id order")
    check((pos >= 0).all() and (pos < L).all(), "positions wrapped into the box")
    unwrapped = pos + img * L
    step_disp = np.abs(np.diff(unwrapped, axis=0)).max()
    vmax = np.abs(vel).max()
    check(step_disp < 2 * vmax * 0.05 + 1e-9, f"unwrapped positions continuous (max jump {step_disp:.3f})")
    obs = f["observables"]
    for name in ["kinetic_energy", "potential_energy", "total_energy", "temperature", "pressure"]:
        check(name in obs and obs[name + "/value"].shape == (21,), f"observable {name}")
    ke = 0.5 * (vel ** 2).sum(axis=(1, 2)) / n
    check(np.allclose(obs["kinetic_energy/value"][:], ke, rtol=1e-12), "kinetic_energy = sum v^2 / 2N")
    check(np.allclose(obs["temperature/value"][:], 2 * ke * n / (3 * (n - 1)), rtol=1e-12),
          "temperature = 2K / (3 (N-1))")
    e = obs["total_energy/value"][:]
    check(np.ptp(e[5:]) < 5e-3 * abs(e.mean()), "total energy conserved to 0.5 %")
    text = f["parameters/scene"][()]
    text = text.decode() if isinstance(text, bytes) else text
    resolved = tomllib.loads(text)
    check(resolved["force"][0]["variant"] == "truncated" and resolved["force"][0]["cutoff"] == 2.5,
          "/parameters/scene holds defaults (variant, cutoff)")
    check(resolved["output"]["author"] == "Tester", "/parameters/scene holds the --set override")

try:
    import MDAnalysis as mda
except ImportError:
    print("skip MDAnalysis (python3-mdanalysis not installed)")
else:
    import warnings
    warnings.filterwarnings("ignore")
    from MDAnalysis.coordinates.H5MD import H5MDReader
    r = H5MDReader("h5md_out.h5", convert_units=False)
    check(r.n_frames == 21 and r.n_atoms == 256, "MDAnalysis H5MDReader: 21 frames of 256 atoms")
    ts = r[3]
    with h5py.File("h5md_out.h5", "r") as f:
        want = f["particles/all/position/value"][3]
        L = np.diag(f["particles/all/box/edges/value"][3])
    check(np.allclose(ts.positions, want, atol=1e-4), "MDAnalysis positions of frame 3")
    check(np.allclose(ts.dimensions[:3], L, atol=1e-4), "MDAnalysis box of frame 3")
    check(abs(ts.time - 0.15) < 1e-6, "MDAnalysis time of frame 3")

if failures:
    print(f"{len(failures)} checks failed")
    sys.exit(1)
print("all H5MD checks passed")
