"""`vscpid.tune`: the constraints bind, the tuned gains run, identify -> tune closes the loop,
and bad input raises."""

from __future__ import annotations

import pytest

import vscpid
from conftest import REPO


def test_the_spool_limit_binds_against_the_unconstrained_optimum():
    s = vscpid.Scenario.builtin("paper-dynamic")
    free = vscpid.tune(
        s, ["kp"], controller="PID", bounds={"kp": (10, 200000)}, ignore=["all"], evaluations=30
    )
    limited = vscpid.tune(
        s,
        ["kp"],
        controller="PID",
        bounds={"kp": (10, 200000)},
        ignore=["roughness", "pressures", "stroke", "theorem1", "margins"],
        evaluations=30,
    )
    assert free.tuned["kp"] > 5e4
    assert limited.tuned["kp"] < 0.5 * free.tuned["kp"]
    assert limited.binding[0] == "spool_at_stop"
    assert limited.objective > free.objective
    # The tuned scenario runs with the tuned gain.
    runs = vscpid.run(limited.tuned_scenario())
    assert runs["PID"].status == "ok"
    assert limited.tuned_scenario().to_dict()["controllers"][0]["kp"] == pytest.approx(
        limited.tuned["kp"]
    )


def test_a_study_spread_tunes_out_of_sample(tmp_path):
    # With margins on every plant the loop's gain stays low; the feedforward supplies the speed.
    r = vscpid.tune(
        vscpid.Scenario.builtin("paper-dynamic"),
        ["kp", "kd", "velocity_feedforward"],
        controller="PID",
        study=REPO / "examples" / "tune-twochamber.toml",
        plants=4,
        out_of_sample=8,
        evaluations=40,
    )
    assert r.evaluations["tuned"]["plants"] == 4
    assert r.evaluations["tuned_out_of_sample"]["plants"] == 8
    assert r.out_of_sample_objective < r.start_out_of_sample_objective
    assert 0.0 <= r.met_out_of_sample() <= 1.0
    assert len(r.history) >= 2 and r.history[0]["values"] == [1000.0, 80.0, 0.0]


def test_identify_then_tune_on_the_identified_intervals():
    truth = vscpid.Scenario.from_file(REPO / "examples" / "twochamber-dynamic.toml")
    e = vscpid.excite(truth, seed=3, duration_s=4.0)
    ident = vscpid.identify(
        truth,
        e.record,
        fit=["plant.twochamber.bulk_modulus_pa", "plant.twochamber.discharge_coefficient"],
        starts=1,
    )
    r = vscpid.tune(
        truth,
        ["kp", "kd"],
        controller="PID",
        identification=ident,
        plants=4,
        out_of_sample=4,
        evaluations=40,
    )
    assert r.evaluations["tuned"]["feasible"]
    assert r.evaluations["tuned"]["linear"]["gain_margin_db"] >= 6.0


def test_bad_tune_input_raises_value_error_with_the_library_message():
    s = vscpid.Scenario.from_file(REPO / "examples" / "twochamber-dynamic.toml")
    with pytest.raises(ValueError, match="did you mean `kp`"):
        vscpid.tune(s, ["kpp"], controller="PID")
    with pytest.raises(ValueError, match="lies outside the bounds"):
        vscpid.tune(s, ["kp"], controller="PID", bounds={"kp": (1, 10)})
    with pytest.raises(ValueError, match="the closest is kp = "):
        vscpid.tune(s, ["kp"], controller="PID", limits={"pressure_margin": 0.99}, evaluations=4)
    with pytest.raises(ValueError, match="unknown limit"):
        vscpid.tune(s, ["kp"], controller="PID", limits={"spool": 0.1})
