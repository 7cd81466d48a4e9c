"""Monte Carlo studies: `montecarlo` (the CLI's ``vscpid montecarlo``) and `merge`."""

from __future__ import annotations

import csv
import os
import tempfile
from pathlib import Path
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _vscpid
from ._vscpid import Scenario

StudyInput = Union[str, "os.PathLike[str]", Scenario]


def _study_text(
    scenario: StudyInput, montecarlo: Optional[Mapping[str, Any]]
) -> Tuple[str, str, Optional[str]]:
    """(text, what, base_dir) of a study scenario file."""
    if isinstance(scenario, Scenario):
        text = scenario.to_toml()
        if montecarlo is not None:
            # The same file a user would write: the scenario, then its [montecarlo] section.
            text += "\n" + _vscpid.dict_to_toml({"montecarlo": dict(montecarlo)})
        return text, scenario.name or "scenario", None
    if montecarlo is not None:
        raise ValueError("`montecarlo=` goes with a Scenario; a study file has its own section")
    path = Path(os.fspath(scenario))
    if not path.exists() and str(scenario) == "robustness":
        return _vscpid.robustness_study_toml(), "robustness", None
    # The library's bounded reader: a regular file of at most 1 MiB (never a fifo or a device).
    text = _vscpid.read_scenario_file(os.fspath(path))
    return text, str(path), str(path.parent)


def _shard_text(shard: Union[None, str, Tuple[int, int]]) -> Optional[str]:
    if shard is None or isinstance(shard, str):
        return shard
    k, n = shard
    return f"{int(k)}/{int(n)}"


def read_runs_csv(path: Union[str, "os.PathLike[str]"], as_pandas: Optional[bool] = None):
    """Reads a study's ``runs.csv`` exactly: ``index`` as int64, ``<controller>.error`` as str
    (empty for a run that completed), every other column as float64 parsed with Python's
    correctly rounded ``float`` (the file holds shortest round-trip decimals, so every value has
    the bits the study computed; ``NaN`` for a failed run's metrics).

    Returns a ``pandas.DataFrame`` when pandas is installed (or ``as_pandas=True``), else a dict
    of numpy arrays by column name.
    """
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    cols: Dict[str, np.ndarray] = {}
    for j, name in enumerate(header):
        cells = [r[j] for r in body]
        if name == "index":
            cols[name] = np.array([int(c) for c in cells], dtype=np.int64)
        elif name.endswith(".error"):
            cols[name] = np.array(cells, dtype=object)
        else:
            cols[name] = np.array([float(c) for c in cells], dtype=np.float64)
    if as_pandas is None:
        try:
            import pandas  # noqa: F401

            as_pandas = True
        except ImportError:
            as_pandas = False
    if as_pandas:
        import pandas as pd

        return pd.DataFrame(cols, columns=header)
    return cols


def montecarlo(
    scenario: StudyInput,
    runs: Optional[int] = None,
    seed: Optional[int] = None,
    threads: int = 0,
    shard: Union[None, str, Tuple[int, int]] = None,
    *,
    montecarlo: Optional[Mapping[str, Any]] = None,
    out_dir: Union[None, str, "os.PathLike[str]"] = None,
    as_pandas: Optional[bool] = None,
):
    """A paired Monte Carlo study (``vscpid montecarlo``): every controller of the scenario on
    the same random samples of its ``[montecarlo]`` section.

    Parameters
    ----------
    scenario
        ``"robustness"`` (the built-in study: paper-dynamic on the two-chamber model), the path
        of a study scenario file (a scenario with a ``[montecarlo]`` section), or a `Scenario`
        together with ``montecarlo=`` (a dict of the ``[montecarlo]`` keys).
    runs, seed
        Runs of the whole study and its seed (defaults: the section's ``runs``; its ``seed``,
        else 1). Run ``i`` draws from ChaCha8(seed) stream ``i``.
    threads
        Worker threads, 0 = one per core. The result does not depend on it.
    shard
        ``(K, N)`` or ``"K/N"``: only the K-th of N contiguous slices of the run indices
        (``None``: the whole study). Concatenating the shards 1..N gives the whole study.
    out_dir
        Where the study folder goes (``runs.csv``, ``summary.csv``, ``pairwise.csv``,
        ``summary.md``, ECDF plots, ``study.toml``: the CLI's files; `merge` merges such
        folders). ``None``: a temporary folder, removed afterwards.

    Returns
    -------
    The per-run table, equal to the CLI's ``runs.csv``: a ``pandas.DataFrame`` (or, without
    pandas or with ``as_pandas=False``, a dict of numpy arrays). Columns: ``index``, the seven
    uncertainty factors, the drawn load step, and per controller ``<controller>.<metric>``
    (SI units: ``rmse``, ``max_abs`` in m, ``iae`` in m·s, ...) and ``<controller>.error``.

    The GIL is released while the study runs.
    """
    text, what, base_dir = _study_text(scenario, montecarlo)

    def go(folder: str):
        _vscpid.montecarlo_into(
            text,
            what,
            base_dir,
            folder,
            runs=runs,
            seed=seed,
            threads=threads,
            shard=_shard_text(shard),
        )
        return read_runs_csv(os.path.join(folder, "runs.csv"), as_pandas)

    if out_dir is not None:
        return go(os.fspath(out_dir))
    with tempfile.TemporaryDirectory(prefix="vscpid-mc-") as tmp:
        return go(os.path.join(tmp, "study"))


def merge(
    shard_dirs: Sequence[Union[str, "os.PathLike[str]"]],
    out_dir: Union[str, "os.PathLike[str]"],
    as_pandas: Optional[bool] = None,
):
    """Merges the shard folders of one study (written by `montecarlo` with ``out_dir=`` or by
    the CLI) into ``out_dir`` (``vscpid merge``), which then equals the unsharded study's folder
    file for file; returns its per-run table (as `montecarlo`)."""
    _vscpid.merge([os.fspath(d) for d in shard_dirs], os.fspath(out_dir))
    return read_runs_csv(os.path.join(os.fspath(out_dir), "runs.csv"), as_pandas)
