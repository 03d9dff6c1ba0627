"""modmd plot / render / export, checked from outside.

- plot and render write PNGs of the documented pixel size for 2D and 3D outputs, and fail with a
  clear message for a missing observable / field;
- a render of a known two-particle configuration has the particles' colours (viridis of their
  ids) at the expected pixels, found from the drawn box outline, and white where nothing is;
- exported extended XYZ reads back with ASE (python3-ase) with the same positions and cell; the
  LAMMPS dump reads back in LAMMPS (read_dump) where lmp is installed.
"""
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np

modmd = sys.argv[1]
failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def run(*args, expect=0):
    p = subprocess.run([modmd, *args], capture_output=True, text=True)
    if p.returncode != expect:
        print(p.stdout, p.stderr)
    return p


def png_size(path):
    from PIL import Image
    with Image.open(path) as im:
        return im.size


SCENE3 = """
[[init]]
plugin = "lattice"
lattice = "fcc"
cells = [4, 4, 4]
density = 0.8
[[init]]
plugin = "maxwell-boltzmann"
temperature = 1.0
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
steps = 50
"""
SCENE2 = "[system]\ndimension = 2\n" + SCENE3.replace('lattice = "fcc"\ncells = [4, 4, 4]',
                                                       'lattice = "hexagonal"\ncells = [6, 4]')
for name, text in [("s3", SCENE3), ("s2", SCENE2)]:
    with open(name + ".toml", "w") as f:
        f.write(text)
    for ext in (".h5", ".png", ".gif", ".xyz", ".dump"):
        if os.path.exists(name + ext):
            os.remove(name + ext)
    r = run("run", name + ".toml", "-q", "--overwrite")
    check(r.returncode == 0, f"{name}: run")

# ---- plot ----
for name in ("s3", "s2"):
    r = run("plot", name + ".h5", "-o", name + "-plot.png")
    check(r.returncode == 0 and png_size(name + "-plot.png") == (800, 600),
          f"{name}: plot of 5 observables (the energies on one panel, temperature, pressure) is 2 x 2 panels, 800 x 600")
    r = run("plot", name + ".h5", "--obs", "temperature", "pressure", "--width", "600", "-o", name + "-tp.png")
    check(r.returncode == 0 and png_size(name + "-tp.png") == (600, 300), f"{name}: plot of 2 observables is 600 x 300")
r = run("plot", "s3.h5", "s3.h5", "--obs", "total_energy", "-o", "overlay.png")
check(r.returncode == 0 and os.path.exists("overlay.png"), "plot overlays two files")
r = run("plot", "s3.h5", "--obs", "bridge_energy", "-o", "x.png", expect=2)
check(r.returncode == 2 and "no observable 'bridge_energy'" in r.stderr and "temperature" in r.stderr,
      "plot of a missing observable fails naming it and listing the available ones")
r = run("plot", "no-such.h5", expect=2)
check(r.returncode == 2 and "no-such.h5" in r.stderr, "plot of a missing file fails naming it")

# ---- render ----
for name in ("s3", "s2"):
    with h5py.File(name + ".h5") as f:
        L = np.diag(f["particles/all/box/edges/value"][-1])
    r = run("render", name + ".h5", "--color-by", "kinetic_energy", "-o", name + "-render.png")
    aw = 800 - 70 - 130
    want = (800, int(round(aw * L[1] / L[0])) + 55 + 35)
    check(r.returncode == 0 and png_size(name + "-render.png") == want, f"{name}: render is {want[0]} x {want[1]}")
r = run("render", "s3.h5", "--slab", "z:0:2", "--color-by", "layer", "-o", "slab.png")
check(r.returncode == 0 and os.path.exists("slab.png"), "3D render of a slab, coloured by initial layer")
r = run("render", "s3.h5", "--color-by", "bridges", "-o", "b.png", expect=2)
check(r.returncode == 2 and "bridges" in r.stderr, "render by a missing field fails with a message")
r = run("render", "s2.h5", "--frames", "0:3:1", "-o", "movie.gif")
if r.returncode == 0:
    from PIL import Image
    with Image.open("movie.gif") as im:
        check(im.n_frames == 3, "GIF movie of frames 0:3:1 has 3 frames")
else:
    check(False, "GIF movie")

# Two known particles in a 10 x 8 box (2D), coloured by id: particle 0 at (2.5, 2.5) with radius
# 1, particle 1 at (7, 5.5) with radius 1.5.
with open("two.xyz", "w") as f:
    f.write('2\nLattice="10 0 0 0 8 0 0 0 1" Properties=species:S:1:pos:R:3:radius:R:1:id:I:1 pbc="T T F"\n')
    f.write("A 2.5 2.5 0 1.0 0\nA 7 5.5 0 1.5 1\n")
with open("two.toml", "w") as f:
    f.write('[system]\ndimension = 2\n[[init]]\nplugin = "from-file"\npath = "two.xyz"\n'
            '[output]\ntrajectory_every = 1\n[run]\nsteps = 0\n')
check(run("run", "two.toml", "-q", "--overwrite").returncode == 0, "two-particle scene runs")
r = run("render", "two.h5", "--color-by", "id", "-o", "two.png")
check(r.returncode == 0, "render of the two-particle configuration")
import matplotlib
matplotlib.use("Agg")
from matplotlib import cm  # noqa: E402
from PIL import Image  # noqa: E402

img = np.asarray(Image.open("two.png").convert("RGB")).astype(float)
dark = img.sum(axis=2) < 100
# the box outline: the longest dark rows/columns inside the left part of the picture (the colour
# bar's frame is on the right)
left = img.shape[1] - 130
cols = np.nonzero(dark[:, :left].sum(axis=0) > 0.5 * img.shape[0] * 0.5)[0]
rows = np.nonzero(dark[:, :left].sum(axis=1) > 0.5 * left * 0.5)[0]
x0, x1, y0, y1 = cols.min(), cols.max(), rows.min(), rows.max()  # pixel columns/rows of the outline


def pixel(x, y):  # box coordinates -> pixel (column, row); y grows upwards
    return int(round(x0 + (x1 - x0) * x / 10.0)), int(round(y1 - (y1 - y0) * y / 8.0))


def colour_at(x, y):
    c, r = pixel(x, y)
    return img[r, c] / 255.0


check(abs((x1 - x0) / (y1 - y0) - 10 / 8) < 0.02, f"box outline found with aspect 10:8 ({x1 - x0} x {y1 - y0} px)")
v0, v1 = np.array(cm.viridis(0.0)[:3]), np.array(cm.viridis(1.0)[:3])
check(np.abs(colour_at(2.5, 2.5) - v0).max() < 0.05, f"particle 0 drawn in viridis(0) at (2.5, 2.5): {colour_at(2.5, 2.5)}")
check(np.abs(colour_at(3.2, 2.5) - v0).max() < 0.05, "particle 0 covers its radius (3.2, 2.5)")
check(np.abs(colour_at(7, 5.5) - v1).max() < 0.05, f"particle 1 drawn in viridis(1) at (7, 5.5): {colour_at(7, 5.5)}")
check(np.abs(colour_at(7, 4.2) - v1).max() < 0.05, "particle 1 covers its radius 1.5 (7, 4.2)")
check(np.abs(colour_at(2.5, 6.5) - 1.0).max() < 0.02, "empty space is white (2.5, 6.5)")
check(np.abs(colour_at(4.0, 2.5) - 1.0).max() < 0.02, "white just outside particle 0 (4.0, 2.5)")

# ---- export ----
for name in ("s3", "s2"):
    r = run("export", name + ".h5", "--format", "extxyz", "-o", name + ".xyz")
    check(r.returncode == 0, f"{name}: export extxyz")
    with h5py.File(name + ".h5") as f:
        pos = f["particles/all/position/value"][:]
        edges = f["particles/all/box/edges/value"][:]
    try:
        import ase.io
    except ImportError:
        print("skip ASE read-back (python3-ase not installed)")
    else:
        frames = ase.io.read(name + ".xyz", index=":")
        d = pos.shape[2]
        check(len(frames) == pos.shape[0], f"{name}: ASE reads {pos.shape[0]} frames")
        check(all(np.allclose(a.positions[:, :d], p, rtol=0, atol=1e-12) for a, p in zip(frames, pos)),
              f"{name}: ASE positions equal the H5MD positions")
        check(all(np.allclose(np.diag(a.cell[:d, :d]), np.diag(e)) for a, e in zip(frames, edges)),
              f"{name}: ASE cell equals the box")

r = run("export", "s3.h5", "--format", "lammps-dump", "-o", "s3.dump")
check(r.returncode == 0, "s3: export lammps-dump")
if shutil.which("lmp"):
    with h5py.File("s3.h5") as f:
        L = np.diag(f["particles/all/box/edges/value"][-1])
        pos = f["particles/all/position/value"][-1]
        vel = f["particles/all/velocity/value"][-1]
        step = int(f["particles/all/position/step"][-1])
    with open("read.lmp", "w") as f:
        f.write(f"units lj\natom_style atomic\nregion box block 0 {L[0]} 0 {L[1]} 0 {L[2]}\ncreate_box 1 box\n"
                f"mass 1 1.0\nread_dump s3.dump {step} x y z vx vy vz box yes add yes\n"
                "write_dump all custom back.dump id x y z vx vy vz modify sort id format float %.17g\n")
    p = subprocess.run(["lmp", "-in", "read.lmp", "-log", "none", "-echo", "none"], capture_output=True, text=True)
    check(p.returncode == 0, "LAMMPS read_dump of the exported dump")
    if p.returncode == 0:
        back = np.loadtxt("back.dump", skiprows=9)
        check(np.allclose(back[:, 1:4], pos, atol=1e-12) and np.allclose(back[:, 4:7], vel, atol=1e-12),
              "LAMMPS read back the same positions and velocities")
else:
    print("skip LAMMPS read_dump (lmp not installed)")

print(f"{len(failures)} checks failed" if failures else "all picture and export checks passed")
sys.exit(1 if failures else 0)
