"""modmd export: trajectories for common viewers.

    modmd export OUT.h5 --format extxyz|lammps-dump|gsd|vtp [-o FILE] [--frames A:B:C]

extxyz: extended XYZ (ASE, OVITO): Lattice, pbc, Properties=species:S:1:pos:R:3[:velo:R:3]
[:radius:R:1]:id:I:1, one block per frame; 2D outputs get z = 0 and a third lattice vector of
length 1 with pbc F along z. lammps-dump: LAMMPS text dump (ITEM: ATOMS id type x y z [vx vy vz]
[ix iy iz] [radius]), readable by OVITO and by LAMMPS' read_dump. Positions are wrapped; image
counters are written where the file has them.
gsd: HOOMD-blue's GSD (OVITO, HOOMD-blue, freud), one frame per trajectory frame: positions
shifted to HOOMD's box centred on the origin, the box (Lz = 0 in 2D, configuration/dimensions),
particles/diameter = 2 radius, velocity, image, one particle type "A"; the particle ids and every
further per-particle field as log/particles/<name> (OVITO shows them as particle properties).
The HOOMD schema stores positions, velocities, diameters and the box as float32.
vtp: VTK XML PolyData (ParaView), one .vtp file per frame (FILE_<frame>.vtp beside FILE.pvd) and
the .pvd series listing them with their times; point data: radius, velocity, id, image and every
further per-particle field of the file; field data: the box edges and the time.
Values are in the file's units: reduced ones unless the run set [output] units."""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import numpy as np  # noqa: E402

from modmd_h5 import Trajectory, fail, open_h5  # noqa: E402


def frames_of(tr, spec):
    if spec is None:
        return list(range(tr.n_frames))
    try:
        a, b, c = (int(s) if s else None for s in spec.split(":"))
    except ValueError:
        fail(f"--frames {spec}: expected A:B:C")
    return list(range(tr.n_frames))[slice(a, b, c)]


def padded(x, dim):
    return x if dim == 3 else np.hstack([x, np.zeros((x.shape[0], 1))])


def write_extxyz(tr, frames, out):
    with open(out, "w") as f:
        for k in frames:
            L = tr.edges(k)
            Lz = L[2] if tr.dim == 3 else 1.0
            pbc = [b == "periodic" for b in tr.boundary] + ([False] if tr.dim == 2 else [])
            x = padded(tr.positions(k), tr.dim)
            v = tr.field("velocity", k)
            r = tr.field("radius", k)
            ids = ids_of(tr, k)
            props = "species:S:1:pos:R:3" + (":velo:R:3" if v is not None else "") + \
                    (":radius:R:1" if r is not None else "") + ":id:I:1"
            f.write(f"{tr.n}\n")
            f.write(f'Lattice="{L[0]:.17g} 0 0 0 {L[1]:.17g} 0 0 0 {Lz:.17g}" Properties={props} '
                    f'pbc="{" ".join("T" if p else "F" for p in pbc)}" step={int(tr.steps[k])} '
                    f'time={tr.times[k]:.17g}\n')
            vv = padded(v, tr.dim) if v is not None else None
            for i in range(tr.n):
                cols = ["X"] + [f"{c:.17g}" for c in x[i]]
                if vv is not None:
                    cols += [f"{c:.17g}" for c in vv[i]]
                if r is not None:
                    cols.append(f"{r[i]:.17g}")
                cols.append(str(int(ids[i])))
                f.write(" ".join(cols) + "\n")


def write_dump(tr, frames, out):
    with open(out, "w") as f:
        for k in frames:
            L = tr.edges(k)
            x = padded(tr.positions(k), tr.dim)
            v = tr.field("velocity", k)
            img = tr.field("image", k)
            r = tr.field("radius", k)
            ids = ids_of(tr, k)
            flags = " ".join("pp" if b == "periodic" else "ff" for b in tr.boundary) + (" pp" if tr.dim == 2 else "")
            f.write(f"ITEM: TIMESTEP\n{int(tr.steps[k])}\nITEM: NUMBER OF ATOMS\n{tr.n}\n")
            f.write(f"ITEM: BOX BOUNDS {flags}\n")
            f.write(f"0 {L[0]:.17g}\n0 {L[1]:.17g}\n")
            f.write(f"0 {L[2]:.17g}\n" if tr.dim == 3 else "-0.5 0.5\n")
            cols = "id type x y z" + (" vx vy vz" if v is not None else "") + \
                   (" ix iy iz" if img is not None else "") + (" radius" if r is not None else "")
            f.write(f"ITEM: ATOMS {cols}\n")
            vv = padded(v, tr.dim) if v is not None else None
            ii = np.hstack([img, np.zeros((tr.n, 1), int)]) if img is not None and tr.dim == 2 else img
            for i in range(tr.n):
                row = [str(int(ids[i]) + 1), "1"] + [f"{c:.17g}" for c in x[i]]  # LAMMPS ids start at 1
                if vv is not None:
                    row += [f"{c:.17g}" for c in vv[i]]
                if ii is not None:
                    row += [str(int(c)) for c in ii[i]]
                if r is not None:
                    row.append(f"{r[i]:.17g}")
                f.write(" ".join(row) + "\n")


def ids_of(tr, k):
    ids = tr.field("id", k)
    return ids if ids is not None else np.arange(tr.n)


def extra_fields(tr):
    """Per-particle fields that have no place of their own in GSD/VTP's standard arrays."""
    return [n for n in tr.field_names() if n not in ("velocity", "image", "id", "radius")]


def gsd_frame(tr, k, names):
    import gsd.hoomd
    frame = (getattr(gsd.hoomd, "Frame", None) or gsd.hoomd.Snapshot)()
    L = tr.edges(k)
    box = np.zeros(3)
    box[:tr.dim] = L[:tr.dim]
    frame.configuration.step = int(tr.steps[k])
    frame.configuration.dimensions = tr.dim
    frame.configuration.box = [box[0], box[1], box[2], 0, 0, 0]
    frame.particles.N = tr.n
    frame.particles.types = ["A"]
    frame.particles.typeid = np.zeros(tr.n, dtype=np.uint32)
    frame.particles.position = padded(tr.positions(k) - 0.5 * L[:tr.dim], tr.dim)
    v, img, r = tr.field("velocity", k), tr.field("image", k), tr.field("radius", k)
    if v is not None:
        frame.particles.velocity = padded(v, tr.dim)
    if img is not None:
        frame.particles.image = padded(img, tr.dim).astype(np.int32)
    if r is not None:
        frame.particles.diameter = 2 * r
    frame.log["particles/id"] = ids_of(tr, k).astype(np.int64)
    for n in names:
        frame.log[f"particles/{n}"] = tr.field(n, k)
    return frame


def write_gsd(tr, frames, out):
    try:
        import gsd.hoomd
    except ImportError:
        fail("gsd is missing: apt-get install python3-gsd")
    names = extra_fields(tr)
    with gsd.hoomd.open(out, "wb") as f:
        for k in frames:
            f.append(gsd_frame(tr, k, names))


def vtk_array(name, values, components=1):
    a = np.asarray(values)
    kind, fmt = ("Int64", "{:d}") if a.dtype.kind in "iu" else ("Float64", "{:.17g}")
    body = " ".join(fmt.format(x) for x in a.ravel().tolist())
    return (f'<DataArray type="{kind}" Name="{name}" NumberOfComponents="{components}" '
            f'NumberOfTuples="{a.size // components}" format="ascii">{body}</DataArray>\n')


def vtp_text(tr, k, names):
    n = tr.n
    L = tr.edges(k)
    point_data = []
    for name in ["radius", "velocity", "id", "image"] + names:
        a = ids_of(tr, k) if name == "id" else tr.field(name, k)
        if a is None:
            continue
        if a.ndim == 2:
            a = padded(a, tr.dim)
        point_data.append(vtk_array(name, a, 3 if a.ndim == 2 else 1))
    return ('<?xml version="1.0"?>\n'
            '<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64">\n'
            "<PolyData>\n<FieldData>\n" + vtk_array("box_edges", padded(L[None, :tr.dim], tr.dim), 3) +
            vtk_array("time", [tr.times[k]]) + vtk_array("step", [int(tr.steps[k])]) + "</FieldData>\n"
            f'<Piece NumberOfPoints="{n}" NumberOfVerts="{n}">\n'
            "<PointData>\n" + "".join(point_data) + "</PointData>\n"
            "<Points>\n" + vtk_array("position", padded(tr.positions(k), tr.dim), 3) + "</Points>\n"
            "<Verts>\n" + vtk_array("connectivity", np.arange(n)) + vtk_array("offsets", np.arange(1, n + 1)) +
            "</Verts>\n</Piece>\n</PolyData>\n</VTKFile>\n")


def write_vtp(tr, frames, out):
    """`out` is the .pvd series; the frames go beside it as <stem>_<frame>.vtp."""
    stem = os.path.splitext(out)[0]
    width = len(str(max(frames)))
    names = extra_fields(tr)
    entries = []
    for k in frames:
        piece = f"{stem}_{k:0{width}d}.vtp"
        with open(piece, "w") as f:
            f.write(vtp_text(tr, k, names))
        entries.append(f'<DataSet timestep="{tr.times[k]:.17g}" part="0" file="{os.path.basename(piece)}"/>')
    with open(out, "w") as f:
        f.write('<?xml version="1.0"?>\n<VTKFile type="Collection" version="1.0">\n<Collection>\n' +
                "\n".join(entries) + "\n</Collection>\n</VTKFile>\n")


WRITERS = {"extxyz": (write_extxyz, ".xyz"), "lammps-dump": (write_dump, ".dump"), "gsd": (write_gsd, ".gsd"),
           "vtp": (write_vtp, ".pvd")}


def main(argv):
    ap = argparse.ArgumentParser(prog="modmd export", description=__doc__.split("\n\n")[0])
    ap.add_argument("file")
    ap.add_argument("--format", required=True, choices=list(WRITERS))
    ap.add_argument("-o", "--output", default=None, help="output file (vtp: the .pvd series file)")
    ap.add_argument("--frames", default=None, help="A:B:C (default: all frames)")
    a = ap.parse_args(argv)
    tr = Trajectory(open_h5(a.file), a.file)
    frames = frames_of(tr, a.frames)
    if not frames:
        fail(f"--frames {a.frames} selects no frame of {tr.n_frames}")
    write, ext = WRITERS[a.format]
    out = a.output or os.path.splitext(a.file)[0] + ext
    write(tr, frames, out)
    print(out)


if __name__ == "__main__":
    main(sys.argv[1:])
