"""`vscpid.Scenario`: built-ins, TOML and dict forms, validation messages equal to the CLI's."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import vscpid
from conftest import REPO, run_cli


def test_builtins_and_their_names():
    assert vscpid.Scenario.builtin_names() == ["paper-static", "paper-dynamic"]
    s = vscpid.Scenario.builtin("paper-static")
    assert s.name == "paper-static"
    assert s.duration_s == 2.0
    assert s.sample_rate_hz == 10_000.0
    assert s.controller_names == ["PID", "VSPID", "VSCPID"]
    with pytest.raises(ValueError, match=r"no built-in scenario `nope` \(known: paper-static, paper-dynamic\)"):
        vscpid.Scenario.builtin("nope")


def test_toml_and_dict_round_trips():
    for name in vscpid.Scenario.builtin_names():
        s = vscpid.Scenario.builtin(name)
        assert vscpid.Scenario.from_toml(s.to_toml()) == s
        d = s.to_dict()
        assert vscpid.Scenario.from_dict(d) == s
        assert d["controllers"][2] == {
            "kind": "vscpid",
            "name": "VSCPID",
            "kp": 1000.0,
            "kd": 80.0,
            "lambda1": 200.0,
            "lambda2": 1.0,
            "h": 2.0,
            "switching": "sign",
            "switching_width": 1.0,
        }
        assert pickle.loads(pickle.dumps(s)) == s
    a = vscpid.Scenario.builtin("paper-static")
    assert a != vscpid.Scenario.builtin("paper-dynamic")
    assert a != "paper-static"


def test_from_dict_fills_defaults_and_edits_apply():
    s = vscpid.Scenario.from_dict({"duration_s": 0.5, "controllers": [{"kind": "vscpid", "h": 3}]})
    d = s.to_dict()
    assert d["duration_s"] == 0.5
    assert d["controllers"] == [
        {
            "kind": "vscpid",
            "name": "",
            "kp": 1000.0,
            "kd": 80.0,
            "lambda1": 200.0,
            "lambda2": 1.0,
            "h": 3.0,
            "switching": "sign",
            "switching_width": 1.0,
        }
    ]
    assert s.controller_names == ["VSCPID"]


def test_from_file_resolves_csv_references_against_its_folder(tmp_path):
    (tmp_path / "ref.csv").write_text("time_s,position_m\n0,0\n1,0.01\n2,0.02\n")
    (tmp_path / "s.toml").write_text(
        'name = "csv"\nduration_s = 0.1\n[reference]\nkind = "csv"\npath = "ref.csv"\n'
    )
    s = vscpid.Scenario.from_file(tmp_path / "s.toml")
    r = s.reference(np.array([0.0, 0.5, 1.5]))
    # Collinear knots: the natural cubic spline is the straight line 0.01 t (by hand).
    np.testing.assert_allclose(r["position_m"], [0.0, 0.005, 0.015], rtol=0, atol=1e-15)
    np.testing.assert_allclose(r["velocity_m_s"][1:], [0.01, 0.01], rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="cannot read the scenario file .*missing.toml: No such file"):
        vscpid.Scenario.from_file(tmp_path / "missing.toml")


def test_reference_is_the_sinusoid_of_figure_5():
    s = vscpid.Scenario.builtin("paper-dynamic")
    t = np.linspace(0.0, 2.0, 101)
    r = s.reference(t)
    w = 2 * math.pi
    np.testing.assert_allclose(r["position_m"], 0.05 * np.sin(w * t), rtol=0, atol=1e-15)
    np.testing.assert_allclose(r["velocity_m_s"], 0.05 * w * np.cos(w * t), rtol=0, atol=1e-13)
    np.testing.assert_allclose(r["acceleration_m_s2"], -0.05 * w**2 * np.sin(w * t), rtol=0, atol=1e-12)
    np.testing.assert_allclose(r["jerk_m_s3"], -0.05 * w**3 * np.cos(w * t), rtol=0, atol=1e-11)
    # Any sequence of numbers will do.
    np.testing.assert_array_equal(s.reference([0, 0.25])["position_m"], s.reference(np.array([0.0, 0.25]))["position_m"])


BAD = [
    # (TOML text, what the message must say)
    ("duration_s = -1\n", "duration_s = -1 is out of range (allowed: in (0, 3600])"),
    ("[sample]\nrate_hz = 0.5\n", "sample.rate_hz = 0.5 is out of range (allowed: in [1, 1e6])"),
    ("[plant.paper]\nmass_kg = 0\n", "plant.paper.mass_kg = 0 is out of range (allowed: > 0)"),
    (
        '[[controllers]]\nkind = "vscpid"\nlambda1 = -2\n',
        "controllers[0].lambda1 = -2: `gains.lambda1` is not positive; it must be finite and > 0",
    ),
    (
        '[[controllers]]\nkind = "pid"\n[[controllers]]\nkind = "vspid"\nswitching = "tanh"\nswitching_width = 0\n',
        "controllers[1].switching_width = 0",
    ),
    ("[controller]\nmin_u = 5\nmax_u = 1\n", "controller.max_u = 1"),
    ("[sample]\nrate = 5\n", "unknown field `rate`, expected one of `rate_hz`, `substeps`"),
    ("[metrics]\nsettling_fraction = 1.5\n", "metrics.settling_fraction = 1.5 is out of range (allowed: in (0, 1))"),
]


@pytest.mark.parametrize("text,needle", BAD)
def test_bad_keys_and_values_raise_value_error_naming_them(text, needle):
    with pytest.raises(ValueError) as e:
        vscpid.Scenario.from_toml(text)
    assert needle in str(e.value)


@pytest.mark.parametrize("text,needle", BAD)
def test_the_message_is_the_clis(cli, tmp_path, text, needle):
    # A scenario file states its name and duration (the CLI refuses a file without them).
    head = 'name = "bad"\n' + ("" if text.startswith("duration_s") else "duration_s = 1.0\n")
    path = tmp_path / "bad.toml"
    path.write_text(head + text)
    with pytest.raises(ValueError) as e:
        vscpid.Scenario.from_file(path)
    p = run_cli(cli, "run", str(path), "--out", str(tmp_path / "out"), ok=False)
    # The CLI prints `error: invalid scenario file …` and then the library's error.
    assert str(e.value) in p.stderr, p.stderr
    assert needle in p.stderr


def test_datasheet_keys_go_through_the_scenario_parser():
    # The 63/36 mm x 400 mm cylinder with a 40 L/min valve rated at 70 bar over the valve.
    two = {
        "bore_diameter_m": 0.063,
        "rod_diameter_m": 0.036,
        "stroke_m": 0.4,
        "cap_dead_volume_m3": 5e-5,
        "rod_side_dead_volume_m3": 5e-5,
        "valve_rated_flow_l_per_min": 40.0,
        "valve_rated_pressure_drop_total_pa": 7e6,
    }
    s = vscpid.Scenario.from_dict({"plant": {"model": "twochamber", "twochamber": two}})
    t = s.to_dict()["plant"]["twochamber"]
    assert "bore_diameter_m" not in t
    # Hand values: pi 0.063^2/4, pi (0.063^2 - 0.036^2)/4, V01 + A1 L/2, 40 L/min at 35 bar/land.
    assert t["cap_area_m2"] == pytest.approx(3.1172e-3, rel=1e-4)
    assert t["rod_side_area_m2"] == pytest.approx(2.0994e-3, rel=1e-4)
    assert t["cap_volume_m3"] == pytest.approx(6.7345e-4, rel=1e-4)
    assert t["area_gradient_m"] == pytest.approx(5.994e-3, rel=2e-4)
    with pytest.raises(ValueError, match="plant.twochamber.bore_diameter_m and plant.twochamber.cap_area_m2"):
        vscpid.Scenario.from_dict(
            {"plant": {"model": "twochamber", "twochamber": two | {"cap_area_m2": 3e-3}}}
        )


def test_from_dict_rejects_values_toml_cannot_hold():
    with pytest.raises(ValueError):
        vscpid.Scenario.from_dict({"duration_s": None})
    with pytest.raises(ValueError, match="duration_s = NaN"):
        vscpid.Scenario.from_dict({"duration_s": float("nan")})
    with pytest.raises(ValueError, match="unknown field `durations`"):
        vscpid.Scenario.from_dict({"durations": 1.0})


def test_example_scenarios_load():
    files = sorted((REPO / "examples").glob("*.toml"))
    assert files
    for f in files:
        if "[montecarlo" in f.read_text():
            continue  # a study file: its [montecarlo] section is for `vscpid.montecarlo`
        s = vscpid.Scenario.from_file(f)
        assert s.controller_names
