"""Result types of `vscpid.run`: one `RunResult` per controller, numpy arrays per CSV column."""

from __future__ import annotations

from typing import Any, Dict, Iterator, Mapping, Optional, Sequence

import numpy as np


class RunResult:
    """One controller's run of a scenario.

    Attributes
    ----------
    controller : str
        The controller's display name.
    status : str
        ``"ok"``, or ``"failed: <reason>"`` (diverged, left the position bound, controller fault).
    metrics : dict or None
        The run's metrics and counters keyed like the columns of ``vscpid run``'s
        ``metrics.csv`` (``rmse_m``, ``max_abs_error_m``, ``iae_m_s``, ``settling_time_s``,
        ..., ``controller_faults``, ``control_at_limit_samples``, ``max_abs_spool_command_m``);
        ``None`` for a metric that is undefined or never reached (an empty cell in the CSV),
        and ``None`` as a whole when the run stopped before its end.
    columns : dict of numpy arrays
        One float64 array per column of the simulator's per-sample CSV, by column name
        (``time_s``, ``reference_m``, ``position_m``, ``error_m``, ``control``, ``spool_m``,
        ..., ``p1_pa``/``p2_pa`` on the two-chamber model). Each is also an attribute:
        ``result.time_s``, ``result.error_m``, ... Units are in the names; ``control``,
        ``pd_term``, ``integral_term`` and ``switching_term`` are in controller units (mm of
        spool by default), ``sliding_surface`` in m/s².
    """

    __slots__ = ("controller", "status", "metrics", "columns")

    def __init__(
        self,
        controller: str,
        status: str,
        metrics: Optional[Dict[str, Any]],
        columns: Dict[str, np.ndarray],
    ) -> None:
        self.controller = controller
        self.status = status
        self.metrics = metrics
        self.columns = columns

    @property
    def ok(self) -> bool:
        """Whether the run completed (finite, within its bound, no controller fault)."""
        return self.status == "ok"

    def __getattr__(self, name: str) -> np.ndarray:
        try:
            return object.__getattribute__(self, "columns")[name]
        except KeyError:
            raise AttributeError(
                f"RunResult has no attribute or CSV column {name!r}"
            ) from None

    def __dir__(self) -> Sequence[str]:
        return sorted(set(super().__dir__()) | set(self.columns))

    def __len__(self) -> int:
        """The number of samples recorded."""
        return len(next(iter(self.columns.values()), ()))

    def __repr__(self) -> str:
        return (
            f"RunResult(controller={self.controller!r}, status={self.status!r}, "
            f"samples={len(self)}, columns={list(self.columns)})"
        )

    def to_pandas(self):
        """The per-sample columns as a ``pandas.DataFrame`` (needs pandas)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - exercised only without pandas
            raise ImportError("RunResult.to_pandas needs pandas: pip install pandas") from e
        return pd.DataFrame(dict(self.columns))

    def plot(self, ax=None, columns: Sequence[str] = ("reference_m", "position_m"), **kwargs):
        """Plots ``columns`` against ``time_s`` on ``ax`` (a new figure if None); returns ``ax``.

        Needs matplotlib. Extra keyword arguments go to ``ax.plot``.
        """
        try:
            import matplotlib.pyplot as plt
        except ImportError as e:  # pragma: no cover - exercised only without matplotlib
            raise ImportError("RunResult.plot needs matplotlib: pip install matplotlib") from e
        if ax is None:
            _, ax = plt.subplots()
        for c in columns:
            ax.plot(self.time_s, self.columns[c], label=f"{self.controller} {c}", **kwargs)
        ax.set_xlabel("time_s")
        ax.legend()
        return ax


class RunResults(Mapping[str, RunResult]):
    """The results of `vscpid.run`: a read-only mapping from controller name to `RunResult`,
    in the scenario's controller order."""

    def __init__(self, results: Sequence[RunResult]) -> None:
        self._results = {r.controller: r for r in results}

    def __getitem__(self, name: str) -> RunResult:
        return self._results[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._results)

    def __len__(self) -> int:
        return len(self._results)

    def __repr__(self) -> str:
        inner = ", ".join(f"{k!r}: {v.status!r}" for k, v in self._results.items())
        return f"RunResults({{{inner}}})"

    def metrics_table(self):
        """The metrics of every run as a ``pandas.DataFrame`` indexed by controller (needs
        pandas); the rows of ``vscpid run``'s ``metrics.csv``."""
        import pandas as pd

        rows = []
        for name, r in self._results.items():
            row = {"controller": name, "status": r.status}
            row.update(r.metrics or {})
            rows.append(row)
        return pd.DataFrame(rows).set_index("controller")

    def plot(self, ax=None, column: str = "error_m", **kwargs):
        """Plots ``column`` of every run against time on one axis (needs matplotlib)."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        for name, r in self._results.items():
            ax.plot(r.time_s, r.columns[column], label=name, **kwargs)
        ax.set_xlabel("time_s")
        ax.set_ylabel(column)
        ax.legend()
        return ax
