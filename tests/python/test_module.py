"""The modmd Python module against the CLI: scene errors, runs in pieces, arrays in id order,
setters, plugins, the GIL and SIGINT."""
import json
import os
import re
import signal
import subprocess
import sys
import threading
import time

import h5py
import numpy as np
import pytest

import modmd
from conftest import LJ_FILE, LJ_TEXT, SMALL, cli_set, small


def output_datasets(path, series_only=False):
    """Every dataset of an output file but the scene text (which names the file), by path."""
    out = {}
    with h5py.File(path, "r") as f:

        def visit(name, obj):
            if not isinstance(obj, h5py.Dataset) or name.startswith("parameters"):
                return
            if series_only and name.rsplit("/", 1)[-1] not in ("step", "time", "value"):
                return
            out[name] = obj[()]

        f.visititems(visit)
    return out


def assert_same_datasets(a, b):
    assert sorted(a) == sorted(b)
    for name in a:
        x, y = np.asarray(a[name]), np.asarray(b[name])
        assert x.dtype == y.dtype and x.shape == y.shape, name
        assert x.tobytes() == y.tobytes(), f"{name} differs"


def read_in_child(path, names):
    """The `complete` attribute and the given datasets of an output file still open in this
    process, read by another process (as a user would look at it between run() calls)."""
    code = (
        "import h5py, json, sys\n"
        "f = h5py.File(sys.argv[1], 'r')\n"
        "print(json.dumps({'complete': int(f.attrs['complete']),"
        " **{n: f[n][()].tolist() for n in sys.argv[2:]}}))\n"
    )
    res = subprocess.run([sys.executable, "-c", code, str(path), *names], capture_output=True, text=True, check=True)
    return json.loads(res.stdout)


def cli_diagnostics(cli, *args):
    """The problem lines `modmd validate` prints (after its count line)."""
    res = cli("validate", *args, check=False)
    assert res.returncode == 2, res.stderr
    return "\n".join(res.stderr.splitlines()[1:])


# ---- scene errors ------------------------------------------------------------------------------

def test_scene_error_from_text_names_line_and_column():
    text = LJ_TEXT.replace("cutoff = 2.5", "cutof = 2.5")
    line = text.splitlines().index("cutof = 2.5") + 1
    with pytest.raises(modmd.SceneError) as err:
        modmd.Simulation(text, set=SMALL)
    assert isinstance(err.value, ValueError)
    assert f"<scene text>:{line}:" in str(err.value) and "cutof" in str(err.value)


def test_scene_error_from_file_is_the_clis(tmp_path, cli):
    path = tmp_path / "bad.toml"
    path.write_text(LJ_TEXT.replace("cutoff = 2.5", "cutoff = -2.5").replace("dt = 0.005", "dt = \"fast\""))
    with pytest.raises(modmd.SceneError) as err:
        modmd.Simulation(path)
    assert str(err.value) == cli_diagnostics(cli, path)
    assert str(err.value).count(f"{path}:") == 2


def test_set_error_is_the_clis(cli):
    with pytest.raises(modmd.SceneError) as err:
        modmd.Simulation(str(LJ_FILE), set={"integrator.dt": -0.001})
    assert str(err.value) == cli_diagnostics(cli, LJ_FILE, "--set", "integrator.dt=-0.001")
    assert "--set integrator.dt=-0.001" in str(err.value)


def test_set_value_of_an_unsupported_type():
    with pytest.raises(TypeError):
        modmd.Simulation(LJ_TEXT, set={"integrator.dt": object()})


# ---- runs against the CLI ----------------------------------------------------------------------

def test_run_in_pieces_is_bit_identical_to_the_cli(tmp_path, cli):
    cli("run", LJ_FILE, "-q", "-o", tmp_path / "cli.h5", *cli_set(SMALL))
    sim = modmd.Simulation(LJ_FILE, set=small(output__file=str(tmp_path / "py.h5")))
    sim.run(25)
    assert (sim.step, sim.time) == (25, pytest.approx(25 * 0.005))
    between = read_in_child(tmp_path / "py.h5", ["observables/temperature/step"])
    assert between == {"complete": 0, "observables/temperature/step": [0, 10, 20]}
    sim.run(35)
    assert sim.step == 60
    with h5py.File(tmp_path / "py.h5", "r") as f:
        assert f.attrs["complete"] == 1
    assert_same_datasets(output_datasets(tmp_path / "py.h5"), output_datasets(tmp_path / "cli.h5"))
    with h5py.File(tmp_path / "cli.h5", "r") as f:
        assert sim.observables["temperature"] == f["observables/temperature/value"][-1]
    with pytest.raises(ValueError, match="the run has ended"):
        sim.run(1)


def test_run_past_the_last_step_is_refused():
    sim = modmd.Simulation(LJ_TEXT, set=SMALL)
    with pytest.raises(ValueError, match=r"run\.steps"):
        sim.run(61)
    assert sim.step == 0


def test_existing_output_needs_overwrite(tmp_path):
    out = tmp_path / "taken.h5"
    out.write_bytes(b"someone's file")
    sim = modmd.Simulation(LJ_FILE, set=small(output__file=str(out)))
    with pytest.raises(modmd.RunError, match="overwrite"):
        sim.run(5)
    assert out.read_bytes() == b"someone's file"
    modmd.Simulation(LJ_FILE, set=small(output__file=str(out)), overwrite=True).run(5)
    assert out.read_bytes() != b"someone's file"


# ---- arrays ------------------------------------------------------------------------------------

def test_arrays_are_in_id_order_after_resorting(tmp_path):
    out = tmp_path / "sorted.h5"
    sim = modmd.Simulation(LJ_FILE, set=small(output__file=str(out)))
    sim.run(50)  # a pause: a checkpoint with the particles in memory order
    with h5py.File(tmp_path / "sorted.ckpt.h5", "r") as ck:
        memory_ids = ck["particles/id"][()]
    assert not np.array_equal(memory_ids, np.sort(memory_ids)), "the scene was meant to re-sort the particles"
    np.testing.assert_array_equal(sim.ids, np.arange(500))
    frame = read_in_child(out, ["particles/all/position/step", "particles/all/position/value",
                                "particles/all/velocity/value"])
    assert frame["particles/all/position/step"][-1] == 50
    np.testing.assert_array_equal(sim.positions, np.array(frame["particles/all/position/value"][-1]))
    np.testing.assert_array_equal(sim.velocities, np.array(frame["particles/all/velocity/value"][-1]))
    assert sim.forces.shape == (500, 3) and np.all(np.isfinite(sim.forces))
    x = sim.positions
    x[:] = 0  # a copy: the simulation keeps its own
    assert np.any(sim.positions != 0)
    assert np.allclose(sim.box["lengths"], (500 / 0.8442) ** (1 / 3)) and sim.box["periodic"] == (True,) * 3
    with pytest.raises(KeyError, match="no particle field 'radius'"):
        sim.field("radius")


def test_setters_validate_and_recompute_forces():
    sim = modmd.Simulation(LJ_TEXT, set=SMALL)
    sim.run(20)
    x, f, v = sim.positions, sim.forces, sim.velocities
    for bad, match in ((x[:-1], r"shape \(500, 3\)"), (x[:, :2], r"shape \(500, 3\)"),
                       (np.where(np.arange(500)[:, None] == 7, np.nan, x), "row 7")):
        with pytest.raises(ValueError, match=match):
            sim.positions = bad
    np.testing.assert_array_equal(sim.positions, x)
    # Mirrored positions (wrapped back into the box): the forces are recomputed, and mirrored.
    sim.positions = -x
    length = sim.box["lengths"]
    d = sim.positions + x
    assert np.allclose(d - length * np.round(d / length), 0, atol=1e-12)
    assert not np.allclose(sim.forces, f)
    np.testing.assert_allclose(sim.forces, -f, rtol=0, atol=1e-9 * np.abs(f).max())
    sim.velocities = -0.5 * v
    np.testing.assert_array_equal(sim.velocities, -0.5 * v)
    with pytest.raises(ValueError, match="not finite"):
        sim.velocities = np.full_like(v, np.inf)
    sim.run(10)
    assert sim.step == 30 and sim.observables["temperature"] < 1.0


# ---- plugins -----------------------------------------------------------------------------------

def real_paths(text):
    """Plugin files named by their real path (the CLI finds them from bin/, the module from python/)."""
    return re.sub(r"/[^\s()]*/modmd/plugins(?:/[^\s()]*)?", lambda m: os.path.realpath(m.group(0)), text)


def test_plugins_and_describe_are_the_clis(cli):
    listed = [line.split() for line in cli("plugins").stdout.splitlines()[1:]]
    plugins = modmd.plugins()
    assert [p["name"] for p in plugins] == [row[0] for row in listed]
    assert [os.path.realpath(p["file"]) for p in plugins] == [os.path.realpath(row[-1]) for row in listed]
    assert {p["kind"] for p in modmd.plugins(kind="force")} == {"force"}
    assert real_paths(modmd.describe("lennard-jones")) == real_paths(cli("describe", "lennard-jones").stdout)
    assert modmd.describe("run") == cli("describe", "run").stdout
    with pytest.raises(modmd.PluginError) as err:
        modmd.describe("no-such-plugin")
    assert "modmd: " + real_paths(str(err.value)) == real_paths(cli("describe", "no-such-plugin", check=False).stderr.strip())


# ---- the GIL and SIGINT --------------------------------------------------------------------------

def test_run_releases_the_gil():
    sim = modmd.Simulation(LJ_TEXT, set=small(run__steps=400))
    done, count = threading.Event(), [0]

    def spin():
        while not done.is_set():
            count[0] += 1

    t = threading.Thread(target=spin)
    t.start()
    time.sleep(0.05)
    before = count[0]
    t0 = time.monotonic()
    sim.run()
    during, seconds = count[0] - before, time.monotonic() - t0
    done.set()
    t.join()
    assert seconds > 0.05, "the run was too short to tell"
    assert during > 1000, f"the other thread counted {during} in {seconds:.2f} s of run()"


def test_sigint_stops_at_a_step_and_the_run_goes_on(tmp_path, cli):
    out = tmp_path / "long.h5"
    sim = modmd.Simulation(LJ_FILE, set=small(run__steps=10**7, output__file=str(out)))
    sim.run(20)  # started: the SIGINT below hits the step loop
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        sim.run()
    timer.join()
    stopped = sim.step
    assert 20 < stopped < 10**7
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    seen = read_in_child(out, ["observables/temperature/step", "particles/all/position/step"])
    assert seen["complete"] == 0
    assert seen["observables/temperature/step"] == list(range(0, stopped + 1, 10))
    assert seen["particles/all/position/step"] == list(range(0, stopped + 1, 10))
    sim.run(15)
    assert sim.step == stopped + 15
    # The interrupted run, gone on with, is the run the CLI does in one go.
    cli("run", LJ_FILE, "-q", "-o", tmp_path / "cli.h5", *cli_set(small(run__steps=sim.step)))
    del sim  # closes the output
    assert_same_datasets(output_datasets(out, series_only=True),
                         output_datasets(tmp_path / "cli.h5", series_only=True))


# ---- Python analyzers ----------------------------------------------------------------------------

def test_python_analyzer_observables_are_in_the_file(tmp_path, cli):
    out = tmp_path / "analyzed.h5"
    sim = modmd.Simulation(LJ_FILE, set=small(output__file=str(out)))
    seen = []

    def centre(s):
        seen.append((s.step, s.positions[:, 0].mean()))
        return {"mean_x": seen[-1][1], "particles": len(s.ids)}

    sim.add_analyzer(centre, every=20)
    sim.run(30)
    sim.run()
    assert [step for step, _ in seen] == [0, 20, 40, 60]
    cli("run", LJ_FILE, "-q", "-o", tmp_path / "cli.h5", *cli_set(SMALL))
    with h5py.File(out, "r") as f, h5py.File(tmp_path / "cli.h5", "r") as g:
        mean_x = f["observables/mean_x"]
        assert mean_x["step"][()].tolist() == [0, 20, 40, 60]
        np.testing.assert_array_equal(mean_x["value"][()], [x for _, x in seen])
        np.testing.assert_array_equal(mean_x["time"][()], [step * 0.005 for step, _ in seen])
        assert f["observables/particles/value"][()].tolist() == [500] * 4
        assert set(mean_x) == set(f["observables/temperature"])  # step, time, value, mean, error
        assert mean_x["mean"][()] == pytest.approx(np.mean([x for _, x in seen]))
        # the dynamics are the scene's: the CLI's observables, bit for bit
        for name in g["observables"]:
            np.testing.assert_array_equal(f[f"observables/{name}/value"][()], g[f"observables/{name}/value"][()])
    assert sim.observables["mean_x"] == seen[-1][1]


def test_failing_analyzer_stops_the_run_at_its_step():
    sim = modmd.Simulation(LJ_TEXT, set=SMALL)
    calls = []

    def fragile(s):
        calls.append(s.step)
        if s.step == 20 and calls.count(20) == 1:
            raise ArithmeticError("boom at 20")
        with pytest.raises(ValueError, match="may read the simulation, not change"):
            s.velocities = s.velocities
        return {}

    sim.add_analyzer(fragile, every=10)
    with pytest.raises(ArithmeticError, match="boom at 20"):
        sim.run()
    assert sim.step == 20
    sim.run()
    assert calls == [0, 10, 20, 30, 40, 50, 60]
    sim2 = modmd.Simulation(LJ_TEXT, set=SMALL)
    sim2.add_analyzer(lambda s: {"x": "not a number"}, every=10)
    with pytest.raises(TypeError, match="'x', not a number"):
        sim2.run()
