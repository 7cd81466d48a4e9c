"""`vscpid.analyze`: the hydraulic frequency against the hand formula, the same numbers as the
CLI, and bad options raise."""

from __future__ import annotations

import json
import math
import subprocess

import pytest

import vscpid
from conftest import REPO

EXAMPLE = REPO / "examples" / "twochamber-ideal-valve.toml"


def test_the_natural_frequency_is_the_hand_formula_across_the_stroke():
    s = vscpid.Scenario.from_file(str(EXAMPLE))
    a = vscpid.analyze(s, convergence=False)
    p = s.to_dict()["plant"]["twochamber"]

    def hand(y: float) -> float:
        v1 = p["cap_volume_m3"] + p["cap_area_m2"] * y
        v2 = p["rod_side_volume_m3"] - p["rod_side_area_m2"] * y
        k = p["bulk_modulus_pa"] * (p["cap_area_m2"] ** 2 / v1 + p["rod_side_area_m2"] ** 2 / v2)
        return math.sqrt((k + p["stiffness_n_per_m"]) / p["mass_kg"])

    assert a["operating_point"]["natural_frequency_rad_s"] == pytest.approx(hand(0.0), rel=1e-3)
    assert len(a["stroke"]) == 41
    for pt in a["stroke"]:
        assert pt["natural_frequency_rad_s"] == pytest.approx(hand(pt["position_m"]), rel=1e-3)
    lowest = min(a["stroke"], key=lambda pt: hand(pt["position_m"]))
    assert a["lowest"]["position_m"] == lowest["position_m"]
    # A P controller at the top of its range meets the margins; the VSPID (sign) has no
    # linear part.
    r = a["p_only"]["kp_range"]
    assert a["p_only"]["kp"] == r["highest"]
    assert a["p_only"]["worse"]["gain_margin_db"] >= 6.0
    assert a["p_only"]["worse"]["phase_margin_deg"] >= 45.0
    assert a["without_linear_part"] == ["VSPID"]
    assert a["convergence"] is None


def test_the_same_numbers_as_the_cli(cli, tmp_path):
    out = tmp_path / "analysis"
    done = subprocess.run(
        [str(cli), "analyze", str(EXAMPLE), "--no-converge", "--quiet", "--out", str(out)],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "summary.json").read_text())
    a = vscpid.analyze(vscpid.Scenario.from_file(str(EXAMPLE)), convergence=False)
    w = a["operating_point"]["natural_frequency_rad_s"]
    assert summary["natural_frequency_hz"] == pytest.approx(w / (2 * math.pi), rel=1e-12)
    assert summary["sample_rate"]["suggested_hz"] == pytest.approx(
        a["sample_rate"]["suggested_hz"], rel=1e-12
    )


def test_the_convergence_check_reports_every_controller():
    d = vscpid.Scenario.from_file(str(EXAMPLE)).to_dict()
    d["duration_s"] = 0.2
    a = vscpid.analyze(vscpid.Scenario.from_dict(d))
    rows = a["convergence"]
    assert [r["controller"] for r in rows] == ["PID", "VSPID", "VSCPID"]
    for r in rows:
        assert math.isfinite(r["step_halved_max_abs_position_m"])
        assert r["step_halved_max_abs_position_m"] < 1e-6


def test_bad_options_raise():
    s = vscpid.Scenario.from_file(str(EXAMPLE))
    with pytest.raises(ValueError, match="position_m = 0.5"):
        vscpid.analyze(s, position_m=0.5, convergence=False)
    with pytest.raises(ValueError, match="stroke_points"):
        vscpid.analyze(s, stroke_points=1, convergence=False)
    with pytest.raises(TypeError):
        vscpid.analyze(str(EXAMPLE))
