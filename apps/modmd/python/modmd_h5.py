"""Reading modmd's H5MD output (shared by modmd plot, render and export)."""
import sys

import numpy as np


def fail(msg):
    print(f"modmd: error: {msg}", file=sys.stderr)
    sys.exit(2)


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def open_h5(path):
    try:
        import h5py
    except ImportError:
        fail("h5py is missing: apt-get install python3-h5py")
    try:
        return h5py.File(path, "r")
    except OSError as e:
        fail(f"{path}: cannot open as HDF5 ({e})")


def observables(f):
    return sorted(f["observables"].keys()) if "observables" in f else []


def unit_of(f, name):
    ds = f[f"observables/{name}/value"]
    return text(ds.attrs["unit"]) if "unit" in ds.attrs else ""


class Trajectory:
    """Frames of /particles/all: wrapped positions, images, box edges, optional fields."""

    def __init__(self, f, path):
        if "particles/all/position" not in f:
            fail(f"{path}: no trajectory (/particles/all/position); set [output] trajectory_every > 0")
        self.f = f
        self.g = f["particles/all"]
        self.dim = int(self.g["box"].attrs["dimension"])
        self.n_frames = self.g["position/value"].shape[0]
        self.n = self.g["position/value"].shape[1]
        self.steps = self.g["position/step"][:]
        self.times = self.g["position/time"][:]
        self.boundary = [text(b) for b in self.g["box"].attrs["boundary"]]

    def frame_index(self, k):
        if k < 0:
            k += self.n_frames
        if not 0 <= k < self.n_frames:
            fail(f"frame {k} does not exist: the file has {self.n_frames} frames (0..{self.n_frames - 1}, or -1 for the last)")
        return k

    def edges(self, k):
        e = self.g["box/edges"]
        v = e["value"][k] if hasattr(e, "keys") else e[()]
        v = np.asarray(v)
        return np.diag(v) if v.ndim == 2 else v

    def field(self, name, k):
        if name not in self.g:
            return None
        return self.g[f"{name}/value"][k]

    def field_names(self):
        """The per-particle series besides position (velocity, image, id, radius, [output] fields)."""
        return sorted(n for n in self.g if n not in ("position", "box") and "value" in self.g[n])

    def positions(self, k):
        return self.g["position/value"][k]
