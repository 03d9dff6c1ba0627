"""modmd render: a picture of one configuration, or a movie of several.

    modmd render OUT.h5 [--frame K] [--color-by kinetic_energy|layer|radius|bridges|id]
                        [--slab AXIS:LO:HI] [--layers N] [--layer-axis AXIS] [--width PX]
                        [-o snap.png]
    modmd render OUT.h5 --frames A:B:C -o anim.mp4|anim.gif

2D: discs to scale (radius field, else 0.5). 3D: spheres projected on the plane normal to the slab
axis (z without --slab), drawn back to front and shaded by depth; --slab keeps the particles whose
coordinate along AXIS lies in [LO, HI). Colours: kinetic_energy = v^2/2 (unit mass: the file does
not store masses), layer = the layer (of --layers along --layer-axis) a particle was in at frame 0
(the style of the thesis' Fig. 3.2), radius, bridges (a per-particle 'bridges' field), id. The box
[0, L_a) x [0, L_b) maps exactly onto the drawn box outline."""
import argparse
import os
import shutil
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import numpy as np  # noqa: E402

from modmd_h5 import Trajectory, fail, open_h5  # noqa: E402

AXES = {"x": 0, "y": 1, "z": 2}
LEFT, RIGHT, BOTTOM, TOP = 70, 130, 55, 35  # margins in pixels; the colour bar sits on the right


def colour_values(tr, k, by, layers, layer_axis):
    if by == "id":
        ids = tr.field("id", k)
        return (ids if ids is not None else np.arange(tr.n)).astype(float), "id"
    if by == "radius":
        r = tr.field("radius", k)
        if r is None:
            fail("--color-by radius: the file has no radius field")
        return r, "radius"
    if by == "bridges":
        b = tr.field("bridges", k)
        if b is None:
            fail("--color-by bridges: the file has no per-particle 'bridges' field (written by the capillary-bridge force)")
        return b.astype(float), "bridges"
    if by == "kinetic_energy":
        v = tr.field("velocity", k)
        if v is None:
            fail("--color-by kinetic_energy: the file has no velocities ([output] velocities = true)")
        return 0.5 * (v ** 2).sum(axis=1), "kinetic energy (m = 1)"
    # layer at frame 0; ids keep the same row order in every frame
    x0 = tr.positions(0)[:, layer_axis]
    L = tr.edges(0)[layer_axis]
    return np.minimum((x0 / L * layers).astype(int), layers - 1).astype(float), f"initial layer along {'xyz'[layer_axis]}"


def draw(tr, k, args, fig=None):
    import matplotlib.pyplot as plt
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle, Rectangle

    k = tr.frame_index(k)
    x = tr.positions(k)
    L = tr.edges(k)
    rad = tr.field("radius", k)
    rad = rad if rad is not None else np.full(tr.n, 0.5)
    vals, label = colour_values(tr, k, args.color_by, args.layers, AXES[args.layer_axis])
    keep = np.ones(tr.n, bool)
    view = [0, 1]
    depth = None
    if tr.dim == 3:
        slab_axis = 2
        if args.slab:
            try:
                ax_name, lo, hi = args.slab.split(":")
                slab_axis = AXES[ax_name]
                lo, hi = float(lo), float(hi)
            except (ValueError, KeyError):
                fail(f"--slab {args.slab}: expected AXIS:LO:HI with AXIS one of x, y, z")
            keep = (x[:, slab_axis] >= lo) & (x[:, slab_axis] < hi)
        view = [a for a in range(3) if a != slab_axis]
        depth = x[:, slab_axis]
    elif args.slab:
        fail("--slab is for 3D outputs")
    order = np.nonzero(keep)[0]
    if depth is not None:
        order = order[np.argsort(depth[order])]  # back to front
    La, Lb = L[view[0]], L[view[1]]
    width = args.width
    aw = width - LEFT - RIGHT
    ah = int(round(aw * Lb / La))
    height = ah + BOTTOM + TOP
    dpi = 100
    if fig is None:
        fig = plt.figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    fig.clf()
    ax = fig.add_axes([LEFT / width, BOTTOM / height, aw / width, ah / height])
    cax = fig.add_axes([(LEFT + aw + 25) / width, BOTTOM / height, 20 / width, ah / height])
    vmin, vmax = (float(vals.min()), float(vals.max())) if len(vals) else (0.0, 1.0)
    if vmax == vmin:
        vmax = vmin + 1
    cmap = plt.get_cmap("viridis")
    circles = [Circle((x[i, view[0]], x[i, view[1]]), rad[i]) for i in order]
    colours = cmap((vals[order] - vmin) / (vmax - vmin))
    if depth is not None and len(order):  # shade: deeper particles darker
        d = (depth[order] - depth[order].min()) / max(np.ptp(depth[order]), 1e-300)
        colours[:, :3] *= (0.55 + 0.45 * d)[:, None]
    ax.add_collection(PatchCollection(circles, facecolors=colours, edgecolors="none"))
    ax.add_patch(Rectangle((0, 0), La, Lb, fill=False, edgecolor="black", lw=1.5, clip_on=False))
    ax.set_xlim(0, La)
    ax.set_ylim(0, Lb)
    for s in ax.spines.values():
        s.set_visible(False)
    ax.set_xlabel("xyz"[view[0]])
    ax.set_ylabel("xyz"[view[1]])
    ax.set_title(f"step {int(tr.steps[k])}, t = {tr.times[k]:.4g}, {len(order)} particles", fontsize=10)
    import matplotlib as mpl
    fig.colorbar(mpl.cm.ScalarMappable(norm=mpl.colors.Normalize(vmin, vmax), cmap=cmap), cax=cax, label=label)
    return fig


def main(argv):
    ap = argparse.ArgumentParser(prog="modmd render", description=__doc__.split("\n\n")[0])
    ap.add_argument("file")
    ap.add_argument("--frame", type=int, default=-1, help="frame index (default -1: the last)")
    ap.add_argument("--frames", default=None, help="A:B:C: frames A, A+C, ... below B for a movie")
    ap.add_argument("--color-by", default="id", choices=["kinetic_energy", "layer", "radius", "bridges", "id"])
    ap.add_argument("--slab", default=None, help="AXIS:LO:HI (3D)")
    ap.add_argument("--layers", type=int, default=8, help="number of layers for --color-by layer")
    ap.add_argument("--layer-axis", default="x", choices=["x", "y", "z"])
    ap.add_argument("--width", type=int, default=800, help="image width in pixels")
    ap.add_argument("-o", "--output", default=None)
    a = ap.parse_args(argv)
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        fail("matplotlib is missing: apt-get install python3-matplotlib")
    tr = Trajectory(open_h5(a.file), a.file)
    if a.frames is None:
        out = a.output or os.path.splitext(a.file)[0] + ".png"
        fig = draw(tr, a.frame, a)
        fig.savefig(out, dpi=100)
        print(out)
        return
    try:
        f0, f1, fs = (int(s) if s else None for s in a.frames.split(":"))
    except ValueError:
        fail(f"--frames {a.frames}: expected A:B:C")
    frames = list(range(tr.n_frames))[slice(f0, f1, fs)]
    if not frames:
        fail(f"--frames {a.frames} selects no frame of {tr.n_frames}")
    out = a.output or os.path.splitext(a.file)[0] + ".gif"
    from matplotlib import animation
    fig = draw(tr, frames[0], a)
    anim = animation.FuncAnimation(fig, lambda k: draw(tr, k, a, fig), frames=frames)
    if out.endswith(".mp4"):
        if not shutil.which("ffmpeg"):
            fail("an .mp4 needs ffmpeg (apt-get install ffmpeg); write a .gif instead")
        anim.save(out, writer=animation.FFMpegWriter(fps=10), dpi=100)
    elif out.endswith(".gif"):
        anim.save(out, writer=animation.PillowWriter(fps=10), dpi=100)
    else:
        fail(f"{out}: a movie must be .mp4 or .gif")
    print(out)


if __name__ == "__main__":
    main(sys.argv[1:])
