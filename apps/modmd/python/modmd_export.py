"""modmd export: trajectories for common viewers.

    modmd export OUT.h5 --format extxyz|lammps-dump [-o FILE] [--frames A:B:C]

extxyz: extended XYZ (ASE, OVITO): Lattice, pbc, Properties=species:S:1:pos:R:3[:velo:R:3]
[:radius:R:1]:id:I:1, one block per frame; 2D outputs get z = 0 and a third lattice vector of
length 1 with pbc F along z. lammps-dump: LAMMPS text dump (ITEM: ATOMS id type x y z [vx vy vz]
[ix iy iz] [radius]), readable by OVITO and by LAMMPS' read_dump. Positions are wrapped; image
counters are written where the file has them."""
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
            ids = tr.field("id", k)
            ids = ids if ids is not None else np.arange(tr.n)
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
            ids = tr.field("id", k)
            ids = ids if ids is not None else np.arange(tr.n)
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


def main(argv):
    ap = argparse.ArgumentParser(prog="modmd export", description=__doc__.split("\n\n")[0])
    ap.add_argument("file")
    ap.add_argument("--format", required=True, choices=["extxyz", "lammps-dump"])
    ap.add_argument("-o", "--output", default=None)
    ap.add_argument("--frames", default=None, help="A:B:C (default: all frames)")
    a = ap.parse_args(argv)
    tr = Trajectory(open_h5(a.file), a.file)
    frames = frames_of(tr, a.frames)
    if not frames:
        fail(f"--frames {a.frames} selects no frame of {tr.n_frames}")
    out = a.output or os.path.splitext(a.file)[0] + (".xyz" if a.format == "extxyz" else ".dump")
    (write_extxyz if a.format == "extxyz" else write_dump)(tr, frames, out)
    print(out)


if __name__ == "__main__":
    main(sys.argv[1:])
