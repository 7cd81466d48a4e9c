"""vscpid: VSCPID hydraulic-cylinder control from Python.

The Python face of the vscpid Rust library (the paper "A novel variable structure compensation
PID control (VSCPID) for trajectory tracking of asymmetrical hydraulic cylinder systems"): every
function calls one library function; results come back as numpy arrays.

* `Scenario`: a complete simulation scenario (``Scenario.builtin("paper-dynamic")``,
  ``Scenario.from_toml``, ``from_file``, ``from_dict``; ``to_toml``, ``to_dict``).
* `run(scenario)`: every controller of a scenario through the sampled-data simulator, a mapping
  controller name -> `RunResult` (``status``, ``metrics``, one numpy array per CSV column:
  ``time_s``, ``position_m``, ``error_m``, ``control``, ...; ``to_pandas()``, ``plot()``).
* `vscpid.control`: ``Pid``, ``Vspid``, ``Vscpid``, ``Smc`` one sample at a time
  (``update(dt, reference_position, ..., acceleration)``), for your own plant or rig.
* `vscpid.plant`: ``PaperModel``, ``TwoChamberModel`` (``derivatives``, ``outputs``,
  ``rest_state``, ``step`` with the simulator's RK4).
* `montecarlo(...)`, `merge(...)`: paired Monte Carlo studies, sharded and merged, the per-run
  table as a pandas DataFrame.
* `stability(scenario)`: Theorem 1 (eq. (10)) for the scenario's VSCPID gains, with margins.
* `reproduce(out_dir)`: the paper's two experiments on both plant models, and the verdicts on
  its six claims.
* `identify(scenario, data, fit=[...])`: plant parameters estimated from measured records
  (CSV files, dicts of arrays, DataFrames), with standard errors, 95 % intervals, correlation,
  fit percentages and an identifiability report; `excite(scenario)`: a simulated excitation
  record to try it on.
* `tune(scenario, tune=["kp", "kd"], ...)`: a controller's gains under the spool, roughness,
  pressure, stroke, Theorem 1 and margin constraints, over a study's plant spread or an
  identification's intervals, with an out-of-sample check.
* `analyze(scenario)`: the linear analysis (``vscpid analyze``): hydraulic natural frequency
  and damping across the stroke, valve gains, open-loop responses with margins, a Kp range,
  a suggested sample rate and a convergence check of step and rate.
* `claims(...)`: the claim map (``vscpid claims``): the six verdicts over many readings of what
  the paper leaves open (rate, units, switching, load, reference, plant, PID integral).

Units are SI with the unit in each name (``duration_s``, ``supply_pressure_pa``); controller
output ``u`` is in mm of spool by default (``[controller] output_unit``), so ``Kp`` is in mm/m.
Invalid input raises ``ValueError`` naming the key path, the value and the allowed range.
"""

from __future__ import annotations

import os
from typing import Any, Dict, Optional, Sequence, Union

from . import _vscpid
from ._analyze import analyze
from ._results import RunResult, RunResults
from ._identify import Excitation, Identification, excite, identify
from ._study import merge, montecarlo, read_runs_csv
from ._tune import TuneResult, tune
from ._vscpid import Scenario, __version__
from . import control, plant

__all__ = [
    "Scenario",
    "RunResult",
    "RunResults",
    "run",
    "montecarlo",
    "merge",
    "read_runs_csv",
    "stability",
    "reproduce",
    "claims",
    "identify",
    "excite",
    "Identification",
    "Excitation",
    "tune",
    "TuneResult",
    "analyze",
    "control",
    "plant",
    "simd_path",
    "simd_info",
    "__version__",
]


def simd_path() -> str:
    """The instruction set this process's lockstep batches (`montecarlo`, `tune`'s studies)
    run on: ``"avx2"`` (x86-64-v3, 16 lanes per batch) or ``"portable"`` (the baseline, 8
    lanes), chosen once per process, the best the CPU has unless the environment variable
    ``VSCPID_SIMD`` (``portable``, ``avx2``, ``native``) says otherwise. Every path gives the
    same results, bit for bit. Raises ``ValueError`` when ``VSCPID_SIMD`` names no path or a
    path this CPU lacks."""
    return _vscpid.simd_info()[0]


def simd_info() -> Dict[str, Any]:
    """`simd_path` with its details: ``path``, ``instructions`` (e.g. ``"AVX2 (x86-64-v3)"``),
    ``lanes`` (runs per lockstep batch) and ``available`` (the paths this CPU can run)."""
    path, instructions, lanes, available = _vscpid.simd_info()
    return {"path": path, "instructions": instructions, "lanes": lanes, "available": available}


def run(scenario: Scenario) -> RunResults:
    """Runs every controller of ``scenario`` (each separately, in parallel, with the GIL
    released) through the sampled-data simulator, as ``vscpid run`` does.

    Returns a mapping controller name -> `RunResult`, in the scenario's order. A run that
    diverges is not an exception: its ``status`` says ``"failed: ..."``. An invalid scenario
    raises ``ValueError``.
    """
    if not isinstance(scenario, Scenario):
        raise TypeError(f"run() takes a vscpid.Scenario, not {type(scenario).__name__}")
    return RunResults(
        [RunResult(name, status, metrics, columns) for name, status, metrics, columns in _vscpid.run_scenario(scenario)]
    )


def stability(scenario: Scenario) -> Dict[str, Any]:
    """Theorem 1 (eq. (10)) for the first VSCPID controller of ``scenario`` (``vscpid
    stability``): a dict with ``controller``, ``holds``, ``gains``, ``spool_m_per_unit`` (m of
    spool per unit of u), ``alphas`` (Assumption A's bounds, ``a1_m`` ... ``a5_m_per_s3``),
    ``envelope`` (``load_pressure_min_pa``, ``load_pressure_max_pa``, ``spool_max_m``),
    ``max_load_force_n``, ``max_load_force_rate_n_per_s``, per direction (``extension``,
    ``retraction``) the conditions C1-C3 (``lhs``, ``rhs``, ``margin = rhs - lhs``,
    ``relative_margin``, ``holds``, ``worst_point``) with ``h_min`` (the smallest h in controller
    units satisfying C3), ``q_min``, ``g_min``; ``worst_relative_margins`` ([C1, C2, C3] over
    both directions) and ``text`` (the CLI's table). Raises ``ValueError`` when the scenario has
    no VSCPID controller."""
    return _vscpid.stability(scenario)


def reproduce(
    out_dir: Union[None, str, "os.PathLike[str]"] = None, duration_s: Optional[float] = None
) -> Dict[str, Any]:
    """The reproduction (``vscpid reproduce``): the static and dynamic experiments on the paper
    model and the two-chamber model with PID, VSPID and VSCPID (12 runs, in parallel, the GIL
    released), classified and judged.

    Returns a dict: ``claims`` (``{"paper": [...], "twochamber": [...]}``, per claim its
    ``number``, ``title``, ``rule``, ``verdict`` -- ``"holds"``, ``"partly"`` or ``"does not
    hold"`` --, ``checks`` as ``(description, passed)`` and ``notes``), ``runs`` (``experiment``,
    ``model``, ``controller``, ``status``, ``metrics`` keyed like metrics.csv) and ``theorem1``
    (per experiment, as `stability`). With ``out_dir``, each run's per-sample CSV is written
    there as ``{experiment}_{model}_{law}.csv`` (the CLI's files). ``duration_s`` shortens every
    run (s)."""
    return _vscpid.reproduce_paper(None if out_dir is None else os.fspath(out_dir), duration_s)


def claims(
    runs: int = 160,
    seed: int = 1,
    axes: Optional[Sequence[str]] = None,
    search_passes: int = 2,
    duration_s: Optional[float] = None,
    as_pandas: bool = True,
) -> Dict[str, Any]:
    """The claim map (``vscpid claims``): one-at-a-time sweeps around the default reading of
    the paper on every axis (``axes``: names as in ``claims.csv``'s ``source`` column, e.g.
    ``"sample_rate"``, ``"valve"``; default all), a seeded Latin hypercube of ``runs`` joint
    readings and ``search_passes`` of coordinate ascent for the reading under which the most
    claims hold; each reading's 12 runs judged by the rules of `reproduce`. ``duration_s``
    shortens every run (s). Runs in parallel with the GIL released; the default takes minutes.

    Returns a dict: ``table`` (``claims.csv``: one row per reading, model and claim, as a pandas
    DataFrame, or with ``as_pandas=False`` or without pandas a dict column name -> list of
    strings) and ``summary`` (``summary.md``'s Markdown). Raises ``ValueError`` for an invalid
    option, naming it."""
    header, rows, summary = _vscpid.claim_map_table(
        runs, seed, None if axes is None else list(axes), search_passes, duration_s
    )
    columns = {name: [row[i] for row in rows] for i, name in enumerate(header)}
    table: Any = columns
    if as_pandas:
        try:
            import pandas as pd
        except ImportError:
            pass
        else:
            table = pd.DataFrame(columns, columns=header)
            for name in header:
                converted = pd.to_numeric(table[name], errors="coerce")
                # Numeric columns become numbers; text columns stay text.
                if converted.notna().sum() == (table[name] != "").sum():
                    table[name] = converted
    return {"table": table, "summary": summary}
