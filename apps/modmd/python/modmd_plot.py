"""modmd plot: time series of observables, histograms, overlays of several output files.

    modmd plot OUT.h5 [OUT2.h5 ...] [--obs NAME ...] [-o fig.png] [--width PX] [--height PX]

Scalar observables become one panel each (value against time, the unit from the file in the
label); vector observables (histograms such as g(r)) are drawn as the mean over all samples.
With several files, each panel overlays them (legend: file names)."""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import numpy as np  # noqa: E402

from modmd_h5 import fail, observables, open_h5, unit_of  # noqa: E402


def main(argv):
    ap = argparse.ArgumentParser(prog="modmd plot", description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="+", help="H5MD output files (.h5); more than one overlays them")
    ap.add_argument("--obs", nargs="+", default=None, help="observables to plot (default: all)")
    ap.add_argument("-o", "--output", default=None, help="PNG file (default: <first file>.png)")
    ap.add_argument("--width", type=int, default=1000, help="width in pixels (default 1000)")
    ap.add_argument("--height", type=int, default=None, help="height in pixels (default 250 per panel)")
    a = ap.parse_args(argv)
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        fail("matplotlib is missing: apt-get install python3-matplotlib")
    files = [(p, open_h5(p)) for p in a.files]
    names = a.obs or observables(files[0][1])
    if not names:
        fail(f"{a.files[0]}: no observables to plot (add an [[analyzer]] such as thermo)")
    for p, f in files:
        for n in names:
            if n not in observables(f):
                fail(f"{p}: no observable '{n}'; it has: {', '.join(observables(f)) or 'none'}")
    out = a.output or os.path.splitext(a.files[0])[0] + ".png"
    dpi = 100
    height = a.height or 250 * len(names)
    fig, axes = plt.subplots(len(names), 1, figsize=(a.width / dpi, height / dpi), dpi=dpi, squeeze=False)
    for ax, n in zip(axes[:, 0], names):
        unit = unit_of(files[0][1], n)
        for p, f in files:
            v = f[f"observables/{n}/value"][:]
            t = f[f"observables/{n}/time"][:]
            label = os.path.basename(p) if len(files) > 1 else None
            if v.ndim == 1:
                ax.plot(t, v, lw=1, label=label)
                ax.set_xlabel("time")
            else:
                ax.plot(np.arange(v.shape[1]), v.mean(axis=0), lw=1, label=label)
                ax.set_xlabel("bin")
        ax.set_ylabel(f"{n} [{unit}]" if unit else n)
        if len(files) > 1:
            ax.legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(out, dpi=dpi)
    print(out)


if __name__ == "__main__":
    main(sys.argv[1:])
