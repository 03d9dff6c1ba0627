"""modmd export --format gsd / vtp read back by the viewers' own readers, and H5MD units for MDAnalysis.

- GSD (gsd.hoomd, python3-gsd): per frame the step, the box (Lz = 0 and dimensions = 2 in 2D),
  positions (shifted to HOOMD's origin-centred box), diameters = 2 radii, velocities (each the
  float32 rounding of the H5MD value: the HOOMD schema's type), images, and the ids and further
  fields as log/particles/<name> (exactly, in their own types);
- VTP (vtkXMLPolyDataReader, python3-vtk9, ParaView's reader): positions, radius, velocity, id and
  every further field of each frame, the box and time as field data; the .pvd lists every frame
  with its time;
- [output] units = "argon": the trajectory is written in nm / ps / nm/ps with H5MD unit
  attributes, MDAnalysis opens it without convert_units=False and its positions (Angstrom) are the
  reduced ones times 10 sigma; a reduced-unit file still needs convert_units=False; a bad units
  value and units = "custom" without unit_scales are refused naming the key and its line.
"""
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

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


GRAINS = """
[system]
dimension = 2
seed = 3
[[init]]
plugin = "lubachevsky-stillinger"
count = 60
radii = [0.5, 0.7]
fractions = [0.5, 0.5]
packing_fraction = 0.6
quiet = true
[[init]]
plugin = "maxwell-boltzmann"
temperature = 0.05
[neighbours]
plugin = "cell-list"
skin = 0.3
[[force]]
plugin = "capillary-bridge"
model = "harmonic"
f0 = 1.0
[integrator]
plugin = "velocity-verlet"
dt = 0.005
[[analyzer]]
plugin = "bridges"
every = 10
[output]
trajectory_every = 10
fields = ["bridges"]
[run]
steps = 30
"""
LJ = """
[system]
seed = 5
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
{units}
[run]
steps = 20
"""


def write_and_run(name, text, expect=0):
    with open(name + ".toml", "w") as f:
        f.write(text)
    return run("run", name + ".toml", "-q", "--overwrite", expect=expect)


check(write_and_run("grains", GRAINS).returncode == 0, "2D grains with bridges run")
h5 = h5py.File("grains.h5", "r")
part = h5["particles/all"]
pos, vel, img = part["position/value"][:], part["velocity/value"][:], part["image/value"][:]
rad, ids, bridges = part["radius/value"][:], part["id/value"][:], part["bridges/value"][:]
edges = part["box/edges/value"][:]
steps, times = part["position/step"][:], part["position/time"][:]
n_frames, n = pos.shape[:2]
check(n_frames == 4 and n == 60, "4 frames of 60 grains")

# ---- GSD ----
r = run("export", "grains.h5", "--format", "gsd", "-o", "grains.gsd")
check(r.returncode == 0 and r.stdout.strip() == "grains.gsd", "export --format gsd")
import gsd.hoomd  # noqa: E402

with gsd.hoomd.open("grains.gsd", "rb") as t:
    check(len(t) == n_frames, f"GSD has {n_frames} frames")
    for k, fr in enumerate(t):
        # The HOOMD schema stores positions, velocities, diameters and the box as float32: each
        # must be the float32 rounding of the H5MD value (exact equality, no tolerance).
        L = np.diag(edges[k])
        f32 = np.float32
        ok = fr.configuration.step == steps[k] and fr.configuration.dimensions == 2
        ok &= np.array_equal(fr.configuration.box, np.array([L[0], L[1], 0, 0, 0, 0], dtype=f32))
        ok &= fr.particles.N == n and np.all(fr.particles.typeid == 0) and list(fr.particles.types) == ["A"]
        ok &= np.array_equal(fr.particles.position[:, :2], (pos[k] - 0.5 * L).astype(f32))
        ok &= np.all(fr.particles.position[:, 2] == 0)
        ok &= np.array_equal(fr.particles.diameter, (2 * rad[k]).astype(f32))
        ok &= np.array_equal(fr.particles.velocity[:, :2], vel[k].astype(f32))
        ok &= np.array_equal(fr.particles.image[:, :2], img[k])
        ok &= np.array_equal(fr.log["particles/id"], ids[k])
        ok &= fr.log["particles/bridges"].dtype == np.float64 and np.array_equal(fr.log["particles/bridges"], bridges[k])
        check(bool(ok), f"GSD frame {k}: step, 2D box, positions, diameters, velocities, images, ids, bridges")

# ---- VTP ----
for old in os.listdir("."):
    if old.startswith("grains_") and old.endswith(".vtp"):
        os.remove(old)
r = run("export", "grains.h5", "--format", "vtp", "-o", "grains.pvd", "--frames", "1::1")
check(r.returncode == 0 and r.stdout.strip() == "grains.pvd", "export --format vtp")
pvd = ET.parse("grains.pvd").getroot()
sets = pvd.findall("./Collection/DataSet")
check([d.get("file") for d in sets] == [f"grains_{k}.vtp" for k in (1, 2, 3)],
      "the .pvd lists every selected frame's file")
check(np.allclose([float(d.get("timestep")) for d in sets], times[1:], rtol=0, atol=1e-12),
      "the .pvd gives each frame's time")
import vtk  # noqa: E402
from vtk.util.numpy_support import vtk_to_numpy  # noqa: E402

for d in sets:
    k = int(d.get("file")[len("grains_"):-len(".vtp")])
    rd = vtk.vtkXMLPolyDataReader()
    rd.SetFileName(d.get("file"))
    rd.Update()
    poly = rd.GetOutput()
    pd = poly.GetPointData()

    def arr(name, data=pd):
        a = data.GetArray(name)
        return None if a is None else vtk_to_numpy(a)

    L = np.diag(edges[k])
    pts = vtk_to_numpy(poly.GetPoints().GetData())
    ok = poly.GetNumberOfPoints() == n and poly.GetNumberOfVerts() == n
    ok &= np.allclose(pts[:, :2], pos[k], rtol=0, atol=1e-12) and np.all(pts[:, 2] == 0)
    ok &= np.allclose(arr("radius"), rad[k], rtol=0, atol=1e-12)
    ok &= np.allclose(arr("velocity")[:, :2], vel[k], rtol=0, atol=1e-12)
    ok &= np.array_equal(arr("id"), ids[k]) and np.array_equal(arr("image")[:, :2], img[k])
    ok &= np.array_equal(arr("bridges"), bridges[k])
    fd = poly.GetFieldData()
    ok &= np.allclose(arr("box_edges", fd).ravel()[:2], L, rtol=0, atol=1e-12)
    ok &= abs(arr("time", fd)[0] - times[k]) < 1e-12
    check(bool(ok), f"VTP frame {k}: positions, radius, velocity, id, image, bridges, box, time")
h5.close()

# ---- units ----
check(write_and_run("lj_reduced", LJ.format(units="")).returncode == 0, "LJ in reduced units runs")
check(write_and_run("lj_argon", LJ.format(units='units = "argon"')).returncode == 0, "LJ with units = argon runs")
with h5py.File("lj_reduced.h5") as a, h5py.File("lj_argon.h5") as b:
    pa, pb = a["particles/all"], b["particles/all"]
    check(not any("unit" in pa[g].attrs for g in ("position/value", "velocity/value", "position/time")),
          "reduced units: no unit attributes")
    units = {g: pb[g].attrs.get("unit") for g in ("position/value", "velocity/value", "position/time",
                                                  "box/edges/value", "velocity/time")}
    units = {g: (u.decode() if isinstance(u, bytes) else u) for g, u in units.items()}
    check(units == {"position/value": "nm", "velocity/value": "nm ps-1", "position/time": "ps",
                    "box/edges/value": "nm", "velocity/time": "ps"}, f"argon: H5MD unit attributes {units}")
    sigma, tau = 0.3405, 0.3405 * np.sqrt(39.948 / (119.8 * 0.0083144626))
    check(abs(b["parameters"].attrs["tau_ps"] - tau) < 1e-12 and abs(tau - 2.1563) < 1e-3,
          "argon: tau = 2.156 ps in /parameters")
    check(np.allclose(pb["position/value"][:], sigma * pa["position/value"][:], rtol=1e-14, atol=0),
          "argon: positions are sigma times the reduced ones")
    check(np.allclose(pb["velocity/value"][:], sigma / tau * pa["velocity/value"][:], rtol=1e-14, atol=0),
          "argon: velocities are sigma/tau times the reduced ones")
    check(np.allclose(pb["position/time"][:], tau * pa["position/time"][:], rtol=1e-14, atol=0),
          "argon: times are tau times the reduced ones")
    check(np.array_equal(b["observables/kinetic_energy/value"][:], a["observables/kinetic_energy/value"][:])
          and np.array_equal(b["observables/kinetic_energy/time"][:], a["observables/kinetic_energy/time"][:]),
          "argon: observables stay in reduced units")
    reduced = pa["position/value"][1]
try:
    import MDAnalysis as mda  # noqa: F401
    from MDAnalysis.coordinates.H5MD import H5MDReader
except ImportError:
    print("skip MDAnalysis (python3-mdanalysis not installed)")
else:
    rd = H5MDReader("lj_argon.h5")
    ts = rd[1]
    check(np.allclose(ts.positions, 10 * sigma * reduced, rtol=0, atol=1e-4),
          "MDAnalysis reads the argon file with its default convert_units=True: positions in Angstrom")
    check(abs(ts.time - tau * 10 * 0.005) < 1e-5, "MDAnalysis time in ps")
    try:
        H5MDReader("lj_reduced.h5")
        check(False, "MDAnalysis refuses a reduced-unit file without convert_units=False")
    except ValueError:
        check(True, "MDAnalysis refuses a reduced-unit file without convert_units=False")
    check(np.allclose(H5MDReader("lj_reduced.h5", convert_units=False)[1].positions, reduced, atol=1e-5),
          "MDAnalysis reads a reduced-unit file with convert_units=False")

r = write_and_run("bad_units", LJ.format(units='units = "lj"'), expect=2)
check(r.returncode != 0 and "bad_units.toml:" in r.stderr and "'units'" in r.stderr and "argon" in r.stderr,
      "units = \"lj\" is refused naming the file, line and key and listing the accepted values")
r = write_and_run("custom_units", LJ.format(units='units = "custom"'), expect=2)
check(r.returncode != 0 and "custom_units.toml:" in r.stderr and "unit_scales" in r.stderr,
      "units = \"custom\" without unit_scales is refused naming unit_scales")
r = write_and_run("custom_ok", LJ.format(units='units = "custom"\nunit_scales = [0.5, 2.0, 18.0]'))
check(r.returncode == 0, "units = custom with unit_scales runs")
with h5py.File("custom_ok.h5") as b, h5py.File("lj_reduced.h5") as a:
    pa, pb = a["particles/all"], b["particles/all"]
    check(np.allclose(pb["position/time"][:], 1.5 * pa["position/time"][:], rtol=1e-14)
          and np.allclose(pb["position/value"][:], 0.5 * pa["position/value"][:], rtol=1e-14),
          "units = custom [0.5 nm, 2 kJ/mol, 18 u]: lengths x 0.5, tau = sigma sqrt(m / epsilon) = 1.5 ps")
r = write_and_run("scales_alone", LJ.format(units="unit_scales = [0.5, 2.0, 8.0]"), expect=2)
check(r.returncode != 0 and "scales_alone.toml:" in r.stderr and "unit_scales" in r.stderr,
      "unit_scales without units = \"custom\" is refused")

if failures:
    print(f"{len(failures)} check(s) failed")
    sys.exit(1)
print("all checks passed")
