"""modmd plot: observables of one or more output files on a grid of panels.

    modmd plot OUT.h5 [OUT2.h5 ...] [--obs NAME ...] [--times T ...] [--columns C]
               [-o fig.png] [--width PX] [--height PX]

Panels, in a grid of C columns (default: up to 4, about square), each 400 x 300 px unless
--width/--height give the whole figure:
- time series: value against time, the unit from the file in the label. Related observables
  share a panel: the energies (kinetic, potential, total), the energy books of bonded forces
  (kinetic, bridge and dissipated energy, their balance), the diffusion estimates, the MSDs.
- histograms (vector observables, e.g. the bridge-length histogram or the neighbour count): drawn
  as steps over their bin centres (the observable <name>_bins or <name>_r, or <base>_bins for
  <base>_histogram; else the bin index) at chosen times (--times; default the first, middle and
  last sample), each at the sample nearest in time.
- one-sample scalar results (e.g. the diffusion coefficients, written once at the end of a run): one
  table of name, value (+- the error where the file has one above 0) and unit.
With several files, each panel overlays them (legend: file names; the table gets a column each)."""
import argparse
import math
import os
import sys
from dataclasses import dataclass, field

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import numpy as np  # noqa: E402

from modmd_h5 import fail, observables, open_h5, unit_of  # noqa: E402

PANEL_PX = (400, 300)  # the default size of one panel
MAX_COLUMNS = 4

# Observables drawn together on one panel when the file has at least two of them.
GROUPS = [
    ("energies", ["kinetic_energy", "potential_energy", "total_energy"]),
    ("energy books", ["kinetic_energy", "bridge_energy", "dissipated_energy", "energy_balance"]),
    ("diffusion", ["diffusion_msd", "diffusion_abs"]),
    ("transverse diffusion", ["diffusion_msd_transverse", "diffusion_abs_transverse"]),
    ("msd", ["msd", "msd_transverse"]),
    ("granular temperature", ["granular_temperature", "granular_temperature_global"]),
]


@dataclass
class Panel:
    kind: str  # "series", "histogram" or "table"
    title: str
    names: list = field(default_factory=list)
    bins: str = None  # histogram: the observable holding its bin centres


def samples(f, name):
    return f[f"observables/{name}/value"].shape[0]


def is_vector(f, name):
    return f[f"observables/{name}/value"].ndim > 1


def bins_of(f, name, names):
    """The observable holding the bin centres of histogram `name`, if the file has one."""
    base = name[: -len("_histogram")] if name.endswith("_histogram") else name
    n = f[f"observables/{name}/value"].shape[1]
    for c in (name + "_bins", name + "_r", base + "_bins"):
        if c != name and c in names and is_vector(f, c) and f[f"observables/{c}/value"].shape[1] == n:
            return c
    return None


def plan_panels(f, names):
    """The panels for observables `names` of file `f`, in order: series (grouped), histograms, then
    one table of the one-sample results."""
    abscissae = {bins_of(f, n, names) for n in names if is_vector(f, n)} - {None}
    table = [n for n in names if not is_vector(f, n) and samples(f, n) == 1]
    vectors = [n for n in names if is_vector(f, n) and n not in abscissae and n not in table]
    series = [n for n in names if n not in table and n not in vectors and n not in abscissae]
    panels, grouped = [], set()
    for title, members in GROUPS:
        present = [n for n in members if n in series]
        if len(present) >= 2:
            panels.append(Panel("series", title, present))
            grouped.update(present)
    panels += [Panel("series", n, [n]) for n in series if n not in grouped]
    panels += [Panel("histogram", n, [n], bins_of(f, n, names)) for n in vectors]
    if table:
        panels.append(Panel("table", "one-sample results", table))
    return panels


def grid_shape(n_panels, columns=None):
    """(rows, columns) of a grid for n_panels: `columns` if given, else about square, at most 4."""
    cols = columns or min(MAX_COLUMNS, max(1, math.ceil(math.sqrt(n_panels))))
    cols = max(1, min(cols, n_panels))
    return math.ceil(n_panels / cols), cols


def figure_px(rows, cols, width=None, height=None):
    return width or PANEL_PX[0] * cols, height or PANEL_PX[1] * rows


def sample_rows(times, wanted):
    """Indices of the samples nearest to the times wanted (default: first, middle, last)."""
    if not wanted:
        return sorted({0, len(times) // 2, len(times) - 1})
    return [int(np.argmin(np.abs(times - t))) for t in wanted]


def table_rows(files, names):
    """[name, value per file ..., unit]; value "value +- error" where the file has an error above 0
    (the block average of one sample has error 0: no estimate)."""
    rows = []
    for n in names:
        cells = []
        for _, f in files:
            g = f[f"observables/{n}"]
            v = g["value"][0]
            e = float(g["error"][()]) if "error" in g else 0.0
            cells.append(f"{v:.6g} +- {e:.2g}" if e > 0 else f"{v:.6g}")
        rows.append([n] + cells + [unit_of(files[0][1], n)])
    return rows


def label(n, unit):
    return f"{n} [{unit}]" if unit else n


def draw_series(ax, panel, files):
    for p, f in files:
        for n in panel.names:
            tag = [os.path.basename(p)] if len(files) > 1 else []
            tag += [n] if len(panel.names) > 1 else []
            ax.plot(f[f"observables/{n}/time"][:], f[f"observables/{n}/value"][:], lw=1,
                    label=": ".join(tag) or None)
    unit = unit_of(files[0][1], panel.names[0])
    ax.set_xlabel("time")
    ax.set_ylabel(label(panel.title if len(panel.names) > 1 else panel.names[0], unit))


def draw_histogram(ax, panel, files, times):
    n = panel.names[0]
    for p, f in files:
        v = f[f"observables/{n}/value"][:]
        t = f[f"observables/{n}/time"][:]
        x = f[f"observables/{panel.bins}/value"][0] if panel.bins else np.arange(v.shape[1])
        for k in sample_rows(t, times):
            tag = (os.path.basename(p) + ", " if len(files) > 1 else "") + f"t = {t[k]:.4g}"
            ax.step(x, v[k], where="mid", lw=1, label=tag)
    ax.set_xlabel(label(panel.bins, unit_of(files[0][1], panel.bins)) if panel.bins else "bin")
    ax.set_ylabel(label(n, unit_of(files[0][1], n)))


def draw_table(ax, panel, files):
    ax.axis("off")
    header = ["observable"] + ([os.path.basename(p) for p, _ in files] if len(files) > 1 else ["value"]) + ["unit"]
    t = ax.table(cellText=table_rows(files, panel.names), colLabels=header, loc="center")
    t.auto_set_font_size(False)
    t.set_fontsize(8)
    t.auto_set_column_width(list(range(len(header))))
    ax.set_title(panel.title, fontsize="small")


def check_names(files, names):
    for p, f in files:
        for n in names:
            if n not in observables(f):
                fail(f"{p}: no observable '{n}'; it has: {', '.join(observables(f)) or 'none'}")


def main(argv):
    ap = argparse.ArgumentParser(prog="modmd plot", description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="+", help="H5MD output files (.h5); more than one overlays them")
    ap.add_argument("--obs", nargs="+", default=None, help="observables to plot (default: all)")
    ap.add_argument("--times", nargs="+", type=float, default=None,
                    help="times at which histograms are drawn (default: first, middle and last sample)")
    ap.add_argument("--columns", type=int, default=None, help="panels per row (default: up to 4, about square)")
    ap.add_argument("-o", "--output", default=None, help="PNG file (default: <first file>.png)")
    ap.add_argument("--width", type=int, default=None, help="width in pixels (default 400 per column)")
    ap.add_argument("--height", type=int, default=None, help="height in pixels (default 300 per row)")
    a = ap.parse_args(argv)
    if a.columns is not None and a.columns < 1:
        fail(f"--columns {a.columns}: expected at least 1")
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
    check_names(files, names)
    panels = plan_panels(files[0][1], names)
    rows, cols = grid_shape(len(panels), a.columns)
    width, height = figure_px(rows, cols, a.width, a.height)
    dpi = 100
    fig, axes = plt.subplots(rows, cols, figsize=(width / dpi, height / dpi), dpi=dpi, squeeze=False)
    for ax, panel in zip(axes.ravel(), panels):
        if panel.kind == "table":
            draw_table(ax, panel, files)
        elif panel.kind == "histogram":
            draw_histogram(ax, panel, files, a.times)
        else:
            draw_series(ax, panel, files)
        if panel.kind != "table" and ax.get_legend_handles_labels()[1]:
            ax.legend(fontsize="x-small")
    for ax in axes.ravel()[len(panels):]:
        ax.axis("off")
    fig.tight_layout()
    out = a.output or os.path.splitext(a.files[0])[0] + ".png"
    fig.savefig(out, dpi=dpi)
    print(out)


if __name__ == "__main__":
    main(sys.argv[1:])
