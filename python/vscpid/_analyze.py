"""`vscpid.analyze`: the linear analysis of a scenario (``vscpid analyze``, the
`vscpid_tune::analysis` module)."""

from __future__ import annotations

from typing import Any, Dict

from . import _vscpid
from ._vscpid import Scenario


def analyze(
    scenario: Scenario,
    *,
    position_m: float = 0.0,
    spool_opening_m: float = 0.0,
    stroke_points: int = 41,
    gain_margin_db: float = 6.0,
    phase_margin_deg: float = 45.0,
    convergence: bool = True,
) -> Dict[str, Any]:
    """The linear analysis of ``scenario``'s plant linearised at rest at ``position_m`` (m
    from mid-stroke), as ``vscpid analyze`` computes it (docs/analysis.md). Runs with the GIL
    released. Returns a dict:

    * ``operating_point``, ``lowest``, ``stroke`` (a list end to end): dicts with
      ``position_m``, ``natural_frequency_rad_s``, ``damping_ratio`` (the hydraulic mode, from
      the linearisation's eigenvalues) and ``formula_rad_s`` (the closed form
      ``sqrt((βe(A1²/V1 + A2²/V2) + K)/M)``, NaN for the paper's model);
    * ``valve``: per direction ``kq_m2_per_s``, ``kc_m3_per_s_pa``, ``velocity_gain_per_s``
      and ``cap_pressure_pa`` at ``spool_opening_m`` (None for the paper's model);
      ``leakage_m3_per_s_pa``;
    * ``frequencies_rad_s`` and ``plant_extension``, ``plant_retraction``: ``P(jω)`` as
      ``(re, im)`` pairs (m of position per m of spool);
    * ``loops`` (the controllers with a linear part) and ``p_only`` (a P controller alone at
      the highest gain meeting the margins): ``controller``, ``kp``, ``extension``,
      ``retraction``, ``worse`` (each ``crossover_rad_s``, ``phase_margin_deg``,
      ``phase_crossover_rad_s``, ``gain_margin_db``), ``closed_loop_bandwidth_rad_s``
      (extension, retraction), ``open_loop_extension``, ``open_loop_retraction`` (``L(jω)``
      with the sample-and-hold delay) and ``kp_range`` (the gains meeting ``gain_margin_db``
      and ``phase_margin_deg``, or None); ``without_linear_part``: names;
    * ``sample_rate``: ``suggested_hz``, ``from_crossover_hz``, ``from_hydraulic_hz``,
      ``scenario_hz``;
    * ``convergence`` (None unless ``convergence``): per controller ``rmse_m`` and the changes
      of position and RMSE with the step halved and with the rate doubled.

    Bad options raise ``ValueError`` naming the option, its value and what is allowed.
    """
    if not isinstance(scenario, Scenario):
        raise TypeError(f"analyze() takes a vscpid.Scenario, not {type(scenario).__name__}")
    return _vscpid.analyze_scenario(
        scenario,
        float(position_m),
        float(spool_opening_m),
        int(stroke_points),
        float(gain_margin_db),
        float(phase_margin_deg),
        bool(convergence),
    )
