"""`vscpid.tune`: a controller's gains under the constraints of a real valve and real oil,
robust over a spread of plants (``vscpid tune``, the `vscpid-tune` crate)."""

from __future__ import annotations

import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

from . import _vscpid
from ._vscpid import Scenario


class TuneResult:
    """The result of `tune`.

    * ``controller``, ``keys``, ``bounds``: what was tuned;
    * ``start``, ``tuned``: dicts key -> value;
    * ``objective``, ``start_objective``: the aggregated metric on the in-sample plants;
      ``out_of_sample_objective``, ``start_out_of_sample_objective`` on the fresh plants;
    * ``evaluations`` (dicts ``start``, ``tuned``, ``start_out_of_sample``,
      ``tuned_out_of_sample``): each with ``objective``, ``feasible``, ``constraints`` (name ->
      ``pass_fraction``, ``worst_margin``) and ``linear`` (crossover, gain and phase margins);
    * ``binding``: ``(constraint, worst relative margin)`` of the tuned gains;
    * ``history``: every evaluated candidate (the start first); ``pareto``: indices of the
      feasible candidates not dominated in (metric, roughness);
    * ``tuned_scenario()``: the scenario with the tuned gains; ``to_pandas()``: the history.
    """

    def __init__(self, d: Dict[str, Any]) -> None:
        self.controller: str = d["controller"]
        self.keys: List[str] = list(d["keys"])
        self.bounds: List[Tuple[float, float]] = [tuple(b) for b in d["bounds"]]
        self.metric: str = d["metric"]
        self.aggregate: str = d["aggregate"]
        self.evaluations: Dict[str, Dict[str, Any]] = {
            k: d[k] for k in ("start", "tuned", "start_out_of_sample", "tuned_out_of_sample")
        }
        self.start: Dict[str, float] = dict(zip(self.keys, d["start"]["values"]))
        self.tuned: Dict[str, float] = dict(zip(self.keys, d["tuned"]["values"]))
        self.objective: float = d["tuned"]["objective"]
        self.start_objective: float = d["start"]["objective"]
        self.out_of_sample_objective: float = d["tuned_out_of_sample"]["objective"]
        self.start_out_of_sample_objective: float = d["start_out_of_sample"]["objective"]
        self.binding: Optional[Tuple[str, float]] = (
            tuple(d["binding"]) if d["binding"] is not None else None
        )
        self.history: List[Dict[str, Any]] = list(d["history"])
        self.pareto: List[int] = list(d["pareto"])
        self._scenario: Scenario = d["scenario"]

    def tuned_scenario(self) -> Scenario:
        """The scenario with the tuned gains written in (runnable by `vscpid.run`)."""
        return self._scenario

    def met_out_of_sample(self) -> float:
        """The fraction of the out-of-sample plants on which every enforced constraint held
        at once with the tuned gains."""
        return self.evaluations["tuned_out_of_sample"]["all_met_fraction"]

    def to_pandas(self):
        """The history as a pandas DataFrame: one row per candidate, the tuned keys, the
        objective, feasibility and each constraint's pass fraction and worst margin."""
        import pandas as pd

        rows = []
        for i, e in enumerate(self.history):
            row: Dict[str, Any] = {"evaluation": i}
            row.update(dict(zip(self.keys, e["values"])))
            row["objective"] = e["objective"]
            row["feasible"] = e["feasible"]
            for name, c in e["constraints"].items():
                row[f"{name}_pass_fraction"] = c["pass_fraction"]
                row[f"{name}_worst_margin"] = c["worst_margin"]
            rows.append(row)
        return pd.DataFrame(rows).set_index("evaluation")

    def __repr__(self) -> str:
        gains = ", ".join(f"{k} {self.start[k]:.4g} -> {self.tuned[k]:.4g}" for k in self.keys)
        return (
            f"TuneResult({self.controller}: {gains}; {self.aggregate} {self.metric} "
            f"{self.start_objective:.4g} -> {self.objective:.4g} in-sample, "
            f"{self.start_out_of_sample_objective:.4g} -> {self.out_of_sample_objective:.4g} out-of-sample)"
        )


def tune(
    scenario: Scenario,
    tune: Sequence[str],
    controller: Optional[str] = None,
    bounds: Optional[Mapping[str, Tuple[float, float]]] = None,
    metric: str = "rmse",
    aggregate: str = "mean",
    plants: int = 64,
    margin_plants: int = 1024,
    out_of_sample: int = 200,
    seed: int = 1,
    evaluations: int = 60,
    study: Union[None, str, "os.PathLike[str]"] = None,
    identification: Any = None,
    fit_csv: Union[None, str, "os.PathLike[str]"] = None,
    limits: Optional[Mapping[str, float]] = None,
    ignore: Sequence[str] = (),
    required_fraction: float = 1.0,
    pareto_levels: int = 0,
    threads: Optional[int] = None,
) -> TuneResult:
    """Tunes the keys ``tune`` (``["kp", "kd"]``) of one controller of ``scenario`` (the
    first, or the one named ``controller``), as ``vscpid tune`` does (docs/commissioning.md):
    the ``aggregate`` (``"mean"``, ``"p90"``, ``"worst"``) of ``metric`` over ``plants`` plants
    is minimised subject to the spool, roughness, pressure, stroke, Theorem 1 (VSCPID) and
    linearised-margin constraints (``limits``: ``spool_at_stop``, ``roughness``,
    ``pressure_margin``, ``max_pressure``, ``min_margin``, ``gain_margin``, ``phase_margin``;
    ``ignore``: constraints reported but not enforced, or ``"all"``), then checked on
    ``out_of_sample`` fresh plants. ``pareto_levels`` > 1 is the two-objective mode (metric
    against control roughness, ε-constraint): that many searches under roughness limits
    tightened in equal steps, their non-dominated candidates in ``pareto``. The linearised margins, cheap without a run, are judged on
    ``margin_plants`` plants drawn the same way (the in-sample ones and more).

    The plants come from ``study`` (a study file whose ``[montecarlo]`` tables give the
    spread; its scenario replaces ``scenario``), ``identification`` (a `vscpid.Identification`:
    each estimate normal with its standard error), ``fit_csv`` (an identification's
    ``fit.csv``), or are the scenario's own. Runs with the GIL released; returns a
    `TuneResult`. Bad input, and a constraint no candidate can meet (naming the closest
    candidate and the binding constraint), raise ``ValueError``.
    """
    if not isinstance(scenario, Scenario):
        raise TypeError(f"tune() takes a vscpid.Scenario, not {type(scenario).__name__}")
    if isinstance(tune, str):
        tune = [tune]
    for option, value in (
        ("plants", plants),
        ("margin_plants", margin_plants),
        ("pareto_levels", pareto_levels),
        ("out_of_sample", out_of_sample),
        ("seed", seed),
        ("evaluations", evaluations),
        ("threads", threads),
    ):
        if value is not None and int(value) < 0:
            raise ValueError(f"{option} = {value}: must be >= 0")
    identified: List[Tuple[str, float, float]] = []
    if identification is not None:
        identified = [
            (p["key"], float(p["estimate"]), float(p["std_error"]))
            for p in identification.parameters
        ]
    d = _vscpid.tune_controller(
        scenario,
        list(tune),
        controller,
        {k: (float(lo), float(hi)) for k, (lo, hi) in (bounds or {}).items()},
        metric,
        aggregate,
        int(plants),
        int(margin_plants),
        int(out_of_sample),
        int(seed),
        int(evaluations),
        None if study is None else os.fspath(study),
        identified,
        None if fit_csv is None else os.fspath(fit_csv),
        {k: float(v) for k, v in (limits or {}).items()},
        list(ignore),
        float(required_fraction),
        int(pareto_levels),
        threads,
    )
    return TuneResult(d)
