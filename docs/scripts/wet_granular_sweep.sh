#!/usr/bin/env bash
# docs/wet-granular.md, "D against the shear amplitude": examples/wet-granular-small.toml
# (N = 500, packing fraction 0.62, harmonic bridges) at several shear amplitudes, 60 time
# units each; writes wet-granular-sweep.csv (f0, D from <dx^2> and <|dx|>, both with and
# without the flow axis, T_gran, bridges per particle) and the plot docs/img/wet-granular-d.png.
#   docs/scripts/wet_granular_sweep.sh [build dir] [work dir]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build}
work=${2:-$(mktemp -d)}
mkdir -p "$work"
csv=$work/wet-granular-sweep.csv
echo "f0,diffusion_msd,diffusion_abs,diffusion_msd_transverse,diffusion_abs_transverse,granular_temperature,bridges_per_particle" > "$csv"
for f0 in 0.05 0.1 0.15 0.2 0.25 0.3 0.35 0.4 0.45 0.5 0.6; do
  "$build/bin/modmd" run "$root/examples/wet-granular-small.toml" -q --overwrite -o "$work/s$f0.h5" \
    --set force.1.f0=$f0 --set run.steps=12000 --set output.trajectory_every=0
  /usr/bin/python3 - "$work/s$f0.h5" "$f0" >> "$csv" <<'PY'
import sys, h5py
o = h5py.File(sys.argv[1], "r")["observables"]
keys = ["diffusion_msd", "diffusion_abs", "diffusion_msd_transverse", "diffusion_abs_transverse"]
vals = [o[k + "/value"][-1] for k in keys]
n = len(o["granular_temperature/value"])
tail = slice(n // 2, n)  # the last half: the steady state
vals += [o["granular_temperature/value"][tail].mean(), o["bridges_per_particle/value"][tail].mean()]
print(sys.argv[2] + "," + ",".join(f"{v:.6g}" for v in vals))
PY
done
cat "$csv"
/usr/bin/python3 - "$csv" "$root/docs/img/wet-granular-d.png" <<'PY'
import sys, numpy as np, matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
d = np.genfromtxt(sys.argv[1], delimiter=",", names=True)
fig, ax = plt.subplots(1, 2, figsize=(9, 3.6))
ax[0].plot(d["f0"], d["diffusion_msd_transverse"], "o-", label=r"$D$ from $\langle dx^2\rangle$, x and y")
ax[0].plot(d["f0"], d["diffusion_abs_transverse"], "s--", label=r"$D$ from $\langle|dx|\rangle$, x and y")
ax[0].set_xlabel("shear amplitude $f_0$ [F0]"); ax[0].set_ylabel("D [length$^2$/time]"); ax[0].legend(fontsize=8)
ax[0].set_title("self-diffusion without the flow axis")
ax[1].plot(d["f0"], d["granular_temperature"], "o-", color="C3")
ax1 = ax[1].twinx(); ax1.plot(d["f0"], d["bridges_per_particle"], "^-", color="C2")
ax[1].set_xlabel("shear amplitude $f_0$ [F0]"); ax[1].set_ylabel(r"$T_{gran}$ (local) [energy]", color="C3")
ax1.set_ylabel("bridges per particle", color="C2"); ax[1].set_title("granular temperature and bridges")
fig.suptitle("N = 500, packing fraction 0.62, harmonic bridges, 60 time units (docs/scripts/wet_granular_sweep.sh)", fontsize=9)
fig.tight_layout(); fig.savefig(sys.argv[2], dpi=110)
print("wrote", sys.argv[2])
PY
