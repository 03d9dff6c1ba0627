"""Fixtures of the modmd module's tests: the CLI to compare with and a small LJ scene."""
import os
import pathlib
import subprocess

import pytest

LJ_FILE = pathlib.Path(__file__).resolve().parents[2] / "examples" / "lj-melt.toml"
LJ_TEXT = LJ_FILE.read_text()
# lj-melt made small (500 atoms, 60 steps, sampled every 10), and re-sorted at every list
# rebuild, so that memory order and id order part after the first rebuild.
SMALL = {"init.0.cells": [5, 5, 5], "neighbours.sort_every": 1, "analyzer.0.every": 10,
         "output.trajectory_every": 10, "run.steps": 60}


def small(**more):
    """SMALL with more overrides (keys with '.' given as '__': run__steps=400)."""
    return {**SMALL, **{k.replace("__", "."): v for k, v in more.items()}}


def cli_set(overrides):
    """The same overrides as `modmd run --set` options."""
    args = []
    for key, value in overrides.items():
        args += ["--set", f"{key}={value}"]
    return args


@pytest.fixture(autouse=True)
def in_tmp(tmp_path, monkeypatch):
    """Each test in its own directory (a scene file's default output goes there)."""
    monkeypatch.chdir(tmp_path)


@pytest.fixture
def cli():
    """Runs the modmd CLI; returns the CompletedProcess (text output)."""
    exe = os.environ["MODMD_CLI"]

    def run(*args, check=True):
        return subprocess.run([exe, *map(str, args)], capture_output=True, text=True, check=check)

    return run
