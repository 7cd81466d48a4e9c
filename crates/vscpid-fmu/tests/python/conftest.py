"""Fixtures of the FMU test suite: FMUs and `vscpid run` CSVs built with the vscpid CLI.

Environment:
  VSCPID_BIN  the vscpid executable (default: <workspace>/target/release/vscpid); the FMU
              library is taken from beside it (see docs/fmu.md).
"""

import csv
import os
import pathlib
import subprocess

import numpy as np
import pytest

WORKSPACE = pathlib.Path(__file__).resolve().parents[4]
VSCPID = pathlib.Path(os.environ.get("VSCPID_BIN", WORKSPACE / "target" / "release" / "vscpid"))

# Value references (docs/fmu.md).
PLANT_SPOOL, PLANT_LOAD, PLANT_LOAD_RATE = 1, 2, 3
PLANT_POSITION, PLANT_VELOCITY, PLANT_ACCELERATION = 11, 12, 13
CONTROLLER_INPUTS = list(range(21, 28))
CONTROLLER_U = 31
LOOP_POSITION = 104


def vscpid(*args):
    """Runs the CLI and returns its stdout (fails the test with its stderr)."""
    if not VSCPID.is_file():
        pytest.fail(f"{VSCPID} not found: build it with `cargo build --release` or set VSCPID_BIN")
    r = subprocess.run([str(VSCPID), *map(str, args)], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.fail(f"vscpid {' '.join(map(str, args))} failed:\n{r.stderr}")
    return r.stdout


class Workspace:
    """Builds FMUs, scenario files and reference CSVs once per session."""

    def __init__(self, root):
        self.root = root
        self.cache = {}

    def scenario(self, model, variant="dynamic"):
        """The built-in paper-dynamic scenario as a file, with plant.model = `model`; variant
        "constant-load": its load step moved to t = 0 without ramp (2000 N throughout);
        "ideal-step": the load step at 1 s without ramp (ramp_s = 0)."""
        key = ("scenario", model, variant)
        if key not in self.cache:
            text = vscpid("scenario", "paper-dynamic")
            assert '[plant]\nmodel = "paper"' in text
            text = text.replace('[plant]\nmodel = "paper"', f'[plant]\nmodel = "{model}"')
            if variant == "constant-load":
                step = "time_s = 1.0\nforce_n = 2000.0\nramp_s = 0.001"
                assert step in text
                text = text.replace(step, "time_s = 0.0\nforce_n = 2000.0\nramp_s = 0.0")
            elif variant == "ideal-step":
                step = "time_s = 1.0\nforce_n = 2000.0\nramp_s = 0.001"
                assert step in text
                text = text.replace(step, "time_s = 1.0\nforce_n = 2000.0\nramp_s = 0.0")
            path = self.root / f"paper-dynamic-{model}-{variant}.toml"
            path.write_text(text)
            self.cache[key] = path
        return self.cache[key]

    def fmu(self, part, model="paper", controller=None, variant="dynamic"):
        key = ("fmu", part, model, controller, variant)
        if key not in self.cache:
            out = self.root / f"{part}-{model}-{controller or 'default'}-{variant}.fmu"
            args = ["fmu", self.scenario(model, variant), "--part", part, "--out", out]
            if controller:
                args += ["--controller", controller]
            vscpid(*args)
            self.cache[key] = out
        return self.cache[key]

    def run_csv(self, model, controller, variant="dynamic"):
        """`vscpid run` of the scenario: the columns of `controller`'s CSV by name."""
        key = ("run", model, variant)
        if key not in self.cache:
            out = self.root / f"run-{model}-{variant}"
            vscpid("run", self.scenario(model, variant), "--out", out)
            self.cache[key] = out
        matches = list(self.cache[key].glob(f"*_{controller.lower()}.csv"))
        assert len(matches) == 1, matches
        with open(matches[0], newline="") as f:
            rows = list(csv.reader(f))
        header, data = rows[0], np.array(rows[1:], dtype=float)
        return {name: data[:, i] for i, name in enumerate(header)}


@pytest.fixture(scope="session")
def ws(tmp_path_factory):
    return Workspace(tmp_path_factory.mktemp("vscpid-fmu"))
