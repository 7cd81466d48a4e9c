"""`vscpid.identify` and `vscpid.excite`: plant identification from measured records
(``vscpid identify`` / ``vscpid excite``, the `vscpid-identify` crate)."""

from __future__ import annotations

import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _vscpid
from ._vscpid import Scenario

RecordLike = Any
"""A CSV path (``str`` or ``os.PathLike``), a mapping column name -> array or list, or a pandas
DataFrame (columns by name)."""


def _is_dataframe(x: Any) -> bool:
    # Duck-typed, so that pandas is imported only when the caller uses it.
    t = type(x)
    return t.__name__ == "DataFrame" and t.__module__.split(".")[0] == "pandas"


def _record_items(records: Any, what: str) -> List[Any]:
    """``records`` (one record or a list/tuple of them) as the native module's items: a path
    string, or ``(name, [(column, float64 array), ...])``."""
    if records is None:
        return []
    if isinstance(records, (str, os.PathLike, Mapping)) or _is_dataframe(records):
        records = [records]
    if not isinstance(records, (list, tuple)):
        raise TypeError(
            f"{what}: a CSV path, a dict of columns, a pandas DataFrame or a list of them, "
            f"not {type(records).__name__}"
        )
    items: List[Any] = []
    for i, r in enumerate(records):
        name = f"{what}[{i}]"
        if isinstance(r, (str, os.PathLike)):
            items.append(os.fspath(r))
            continue
        if _is_dataframe(r):
            columns = [(str(c), r[c].to_numpy()) for c in r.columns]
        elif isinstance(r, Mapping):
            columns = [(str(c), v) for c, v in r.items()]
        else:
            raise TypeError(
                f"{name}: a CSV path, a dict of columns or a pandas DataFrame, not {type(r).__name__}"
            )
        converted = []
        for c, v in columns:
            try:
                a = np.ascontiguousarray(np.asarray(v, dtype=np.float64))
            except (TypeError, ValueError) as e:
                raise ValueError(f"{name}: column `{c}` is not numeric: {e}") from None
            if a.ndim != 1:
                raise ValueError(f"{name}: column `{c}` has shape {a.shape}, expected one dimension")
            converted.append((c, a))
        items.append((name, converted))
    return items


def _column_entries(columns: Any) -> List[str]:
    if columns is None:
        return []
    if isinstance(columns, Mapping):
        return [f"{k}={v}" for k, v in columns.items()]
    if isinstance(columns, str):
        return [columns]
    return [str(c) for c in columns]


class Identification:
    """The result of `identify`.

    Attributes
    ----------
    parameters : list of dict
        Per fitted key, in ``fit`` order: ``key``, ``unit``, ``start``, ``estimate``,
        ``std_error`` (NaN when the data do not determine it), ``ci95`` (a ``(low, high)``
        tuple, the 95 % confidence interval), ``at_bound``, ``bounds``.
    parameter_names : list of str
        The fitted keys (the rows and columns of ``correlation``).
    correlation : numpy.ndarray
        The correlation matrix of the estimates (NaN where not determined).
    fits : list of dict
        Per record and signal: ``record``, ``role`` (``"fit"`` or ``"validation"``),
        ``signal``, ``fit_percent`` (``100 (1 - |y - y_model| / |y - mean y|)`` of a pure
        simulation at the estimate), ``rmse`` (SI), ``residual_lag1_autocorrelation``,
        ``ljung_box_p``, ``residuals_white``.
    findings : list of dict
        The identifiability report: ``kind`` (``"Correlated"``, ``"Uncertain"``, ``"AtBound"``,
        ``"NotExcited"``, ...), ``parameters``, ``message`` (what to do about it).
    noise : dict
        Per compared signal: ``sigma`` (the standard deviation the residuals were weighted
        with, SI) and ``estimated`` (False when given through ``noise=``).
    s2, dof, residual_count, replays : float, int, int, int
        ``s²`` of the weighted residuals at the optimum (about 1 when the noise levels are
        right), degrees of freedom, residuals in the fit, model replays made.
    input : str
        The record column that drove the model (``spool_m`` or ``spool_command_m``).
    starts, best_start : list of dict, int
        Every start's ``start``, ``estimate``, ``cost``, ``termination``, ``evaluations``; the
        index of the one the estimate comes from.
    comparisons : list of dict
        Per record: ``record``, ``role``, ``time_s``, ``input_m``, ``measured`` and ``model``
        (dicts signal -> numpy array: the measured values and the model's pure simulation at
        the estimate), ``model_p1_pa``/``model_p2_pa`` (or None), ``spool_saturated_fraction``,
        ``pressure_floor_fraction``.
    """

    def __init__(self, result: Dict[str, Any]) -> None:
        self._scenario: Scenario = result.pop("scenario")
        self.parameters: List[Dict[str, Any]] = result["parameters"]
        self.parameter_names: List[str] = result["parameter_names"]
        self.correlation: np.ndarray = result["correlation"]
        self.fits: List[Dict[str, Any]] = result["fits"]
        self.findings: List[Dict[str, Any]] = result["findings"]
        self.noise: Dict[str, Dict[str, Any]] = result["noise"]
        self.s2: float = result["s2"]
        self.dof: int = result["dof"]
        self.residual_count: int = result["residual_count"]
        self.replays: int = result["replays"]
        self.input: str = result["input"]
        self.starts: List[Dict[str, Any]] = result["starts"]
        self.best_start: int = result["best_start"]
        self.max_step_s: float = result["max_step_s"]
        self.anchor_interval_s: float = result["anchor_interval_s"]
        self.comparisons: List[Dict[str, Any]] = result["comparisons"]

    @property
    def estimates(self) -> Dict[str, float]:
        """The estimates, key -> value."""
        return {p["key"]: p["estimate"] for p in self.parameters}

    def identified_scenario(self) -> Scenario:
        """The caller's scenario with the estimates written in and ``[uncertainty]`` reset:
        runnable with `vscpid.run` (the CLI's ``identified.toml``)."""
        return self._scenario

    def to_pandas(self):
        """The parameters as a ``pandas.DataFrame`` indexed by key (needs pandas): ``unit``,
        ``start``, ``estimate``, ``std_error``, ``ci95_low``, ``ci95_high``, ``at_bound``."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - exercised only without pandas
            raise ImportError("Identification.to_pandas needs pandas: pip install pandas") from e
        rows = [
            {
                "parameter": p["key"],
                "unit": p["unit"],
                "start": p["start"],
                "estimate": p["estimate"],
                "std_error": p["std_error"],
                "ci95_low": p["ci95"][0],
                "ci95_high": p["ci95"][1],
                "at_bound": p["at_bound"],
            }
            for p in self.parameters
        ]
        return pd.DataFrame(rows).set_index("parameter")

    dataframe = to_pandas

    def __repr__(self) -> str:
        est = ", ".join(f"{k.rsplit('.', 1)[-1]}={v:.6g}" for k, v in self.estimates.items())
        return f"Identification({est}; s2={self.s2:.3g}, findings={len(self.findings)})"


def identify(
    scenario: Scenario,
    data: Any,
    fit: Sequence[str] = (),
    validate: Any = None,
    bounds: Optional[Mapping[str, Tuple[float, float]]] = None,
    start: Optional[Mapping[str, float]] = None,
    starts: int = 4,
    seed: int = 1,
    input: str = "auto",
    noise: Optional[Mapping[str, float]] = None,
    anchor_interval_s: float = 1.0,
    columns: Union[None, Mapping[str, str], Sequence[str]] = None,
    threads: Optional[int] = None,
) -> Identification:
    """Estimates the scenario keys ``fit`` (``"plant.twochamber.bulk_modulus_pa"``, ...) of
    ``scenario``'s plant from measured records, as ``vscpid identify`` does
    (docs/identification.md): the record's valve input replayed through the scenario's own
    plant, Levenberg-Marquardt within ``bounds``, from ``start`` (default the scenario's
    values) and ``starts - 1`` further starts spread in the bounds (seeded by ``seed``).

    ``data`` (the fit records) and ``validate`` (records only compared with, not fitted) are
    each a CSV path, a dict column name -> numpy array or list, a pandas DataFrame, or a list
    of these. The columns are ``time_s``, ``spool_m`` and/or ``spool_command_m``,
    ``position_m`` and optionally ``p1_pa``, ``p2_pa``, ``velocity_m_per_s``,
    ``load_force_n`` (SI); ``columns`` maps a log's columns onto them (``{"position_m":
    "x_mm*0.001"}`` or ``["position_m=x_mm*0.001"]``). ``input`` is ``"auto"``, ``"spool"`` or
    ``"command"``; ``noise`` gives known noise standard deviations per signal column (SI), the
    others are estimated; ``anchor_interval_s`` re-anchors the position in the cost (0: pure
    simulation); ``threads`` defaults to every core.

    The fit runs with the GIL released. Returns an `Identification`. Bad input raises
    ``ValueError`` with the library's message (naming the file, line or row, column, key or
    option, with the nearest valid name); a fit that cannot simulate the model from any start
    raises ``RuntimeError``.
    """
    if not isinstance(scenario, Scenario):
        raise TypeError(f"identify() takes a vscpid.Scenario, not {type(scenario).__name__}")
    if isinstance(fit, str):
        fit = [fit]
    for option, value in (("starts", starts), ("seed", seed), ("threads", threads)):
        if value is not None and int(value) < 0:
            raise ValueError(f"{option} = {value}: must be >= 0")
    result = _vscpid.identify_records(
        scenario,
        _record_items(data, "data"),
        _record_items(validate, "validate"),
        [str(k) for k in fit],
        {str(k): (float(lo), float(hi)) for k, (lo, hi) in (bounds or {}).items()},
        {str(k): float(v) for k, v in (start or {}).items()},
        int(starts),
        int(seed),
        str(input),
        {str(k): float(v) for k, v in (noise or {}).items()},
        float(anchor_interval_s),
        _column_entries(columns),
        None if threads is None else int(threads),
    )
    return Identification(result)


class Excitation:
    """The result of `excite`.

    Attributes
    ----------
    record : dict of numpy arrays
        The simulated bench record, column -> array: ``time_s``, ``spool_command_m``,
        ``spool_m``, ``position_m`` and, on the two-chamber model, ``p1_pa``, ``p2_pa`` (noise
        on the position and the pressures); the values of ``record_csv``. Pass it to
        `identify` as ``data``.
    record_csv : str
        The record as CSV text (``vscpid excite``'s ``record.csv``).
    reference_csv : str
        The ``time_s,position_m`` table the closed loop follows.
    reference_file : str
        The file name ``scenario``'s reference reads: write ``reference_csv`` under that name
        (relative names resolve against the working directory) before running ``scenario``.
    scenario : Scenario
        The closed loop that produced the record (a holding P controller whose reference
        carries the excitation).
    band_hz : tuple
        The excited band ``(low, high)`` (Hz).
    natural_frequency_hz : float
        The hydraulic natural frequency at mid-stroke (Hz).
    amplitude_m : float
        The peak spool amplitude used (m).
    hold_gain : float
        The holding loop's gain (m of spool per m of position).
    max_excursion_m : float
        The largest excursion of the piston from its start (m).
    """

    def __init__(self, result: Dict[str, Any]) -> None:
        self.record: Dict[str, np.ndarray] = result["record"]
        self.record_csv: str = result["record_csv"]
        self.reference_csv: str = result["reference_csv"]
        self.reference_file: str = result["reference_file"]
        self.scenario: Scenario = result["scenario"]
        self.band_hz: Tuple[float, float] = tuple(result["band_hz"])  # type: ignore[assignment]
        self.natural_frequency_hz: float = result["natural_frequency_hz"]
        self.amplitude_m: float = result["amplitude_m"]
        self.hold_gain: float = result["hold_gain"]
        self.max_excursion_m: float = result["max_excursion_m"]

    def __getitem__(self, name: str) -> Any:
        return getattr(self, name)

    def to_pandas(self):
        """The record as a ``pandas.DataFrame`` (needs pandas)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - exercised only without pandas
            raise ImportError("Excitation.to_pandas needs pandas: pip install pandas") from e
        return pd.DataFrame(dict(self.record))

    def __repr__(self) -> str:
        n = len(self.record["time_s"])
        return (
            f"Excitation(samples={n}, band_hz=({self.band_hz[0]:.3g}, {self.band_hz[1]:.3g}), "
            f"amplitude_m={self.amplitude_m:.3g})"
        )


def excite(
    scenario: Scenario,
    kind: str = "multisine",
    duration_s: float = 8.0,
    amplitude: float = 0.25,
    rate_hz: float = 1000.0,
    seed: int = 1,
    noise_position_m: float = 2e-6,
    noise_pressure_pa: float = 2e4,
    reference_file: str = "reference.csv",
) -> Excitation:
    """Designs an excitation for ``scenario``'s plant and simulates the bench record it gives
    (``vscpid excite``): ``kind`` is ``"multisine"``, ``"chirp"``, ``"prbs"`` or ``"steps"``,
    up to twice the hydraulic natural frequency, ``amplitude`` the peak spool travel as a
    fraction of the spool stroke, logged at ``rate_hz`` with Gaussian noise
    (``noise_position_m``, ``noise_pressure_pa``, seeded by ``seed``). The piston is held
    near its start by a slow P loop. Runs with the GIL released; returns an `Excitation`.
    Options out of range raise ``ValueError`` naming the option."""
    if int(seed) < 0:
        raise ValueError(f"seed = {seed}: must be >= 0")
    if not isinstance(scenario, Scenario):
        raise TypeError(f"excite() takes a vscpid.Scenario, not {type(scenario).__name__}")
    return Excitation(
        _vscpid.excite_record(
            scenario,
            str(kind),
            float(duration_s),
            float(amplitude),
            float(rate_hz),
            int(seed),
            float(noise_position_m),
            float(noise_pressure_pa),
            os.fspath(reference_file),
        )
    )
