"""Fixtures of the modmd module's tests: the CLI to compare with and a small LJ scene."""
import os
import subprocess

import pytest

# 500 LJ atoms; the cell list re-sorts the particles at every list rebuild (sort_every = 1), so
# that memory order and id order part after the first rebuild.
LJ_SCENE = """\
[system]
dimension = 3
seed = 4242
[[init]]
plugin = "lattice"
lattice = "fcc"
cells = [5, 5, 5]
density = 0.8442
[[init]]
plugin = "maxwell-boltzmann"
temperature = 1.44
[neighbours]
plugin = "cell-list"
skin = 0.3
sort_every = 1
[[force]]
plugin = "lennard-jones"
cutoff = 2.5
[integrator]
plugin = "velocity-verlet"
dt = 0.005
[[analyzer]]
plugin = "thermo"
every = 10
[output]
trajectory_every = 10
[run]
steps = 60
"""


@pytest.fixture
def cli():
    """Runs the modmd CLI; returns the CompletedProcess (text output)."""
    exe = os.environ["MODMD_CLI"]

    def run(*args, check=True):
        return subprocess.run([exe, *map(str, args)], capture_output=True, text=True, check=check)

    return run


@pytest.fixture
def lj_file(tmp_path):
    path = tmp_path / "lj.toml"
    path.write_text(LJ_SCENE)
    return path
