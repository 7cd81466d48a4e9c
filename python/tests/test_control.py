"""`vscpid.control`: the laws one sample at a time, against their equations."""

from __future__ import annotations

import math
import pickle

import pytest

import vscpid
from vscpid.control import ControlOutput, Pid, Smc, Vscpid, Vspid

DT = 1e-4


def sign(x: float) -> float:
    return (x > 0) - (x < 0)


# (reference position, velocity, acceleration, jerk, position, velocity, acceleration)
SIGNALS = [
    (0.02, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    (0.05, 0.3, -2.0, 12.0, 0.049, 0.31, -1.5),
    (-0.01, -0.1, 0.5, 1.0, -0.0102, -0.12, 0.4),
]


def test_vscpid_is_eq_8():
    kp, kd, l1, l2, h = 900.0, 70.0, 150.0, 2.0, 3.0
    law = Vscpid(kp=kp, kd=kd, lambda1=l1, lambda2=l2, h=h)
    assert law.name == "VSCPID"
    for x1d, x2d, x3d, j, y, v, a in SIGNALS:
        e1, e2, e3 = y - x1d, v - x2d, a - x3d
        s = l1 * e1 + l2 * e2 + e3  # eq. (5)
        out = law.update(DT, x1d, x2d, x3d, j, y, v, a)
        assert isinstance(out, ControlOutput)
        assert out.s == pytest.approx(s, rel=1e-14, abs=1e-15)
        assert out.pd_term == pytest.approx(-(kp * e1 + kd * e2), rel=1e-14, abs=1e-15)
        assert out.switching_term == -h * sign(s)
        assert out.u == pytest.approx(-(kp * e1 + kd * e2) - h * sign(s), rel=1e-14, abs=1e-15)
        assert (out.integral_term, out.equivalent_term) == (0.0, 0.0)
        assert out.saturated is False and out.fault is None


def test_vspid_is_eq_26_and_the_laws_differ():
    a = Vspid().update(DT, *SIGNALS[1])
    b = Vscpid().update(DT, *SIGNALS[1])
    assert a.u != b.u
    # VSPID's switching term is its whole law (before limits).
    assert a.u == a.switching_term


def test_pid_integrates_and_reset_clears_it():
    law = Pid(kp=1000, ki=50, kd=80, anti_windup="none")
    first = law.update(DT, 0.02, 0, 0, 0, 0, 0, 0)
    assert first.pd_term == pytest.approx(-(1000 * -0.02), rel=1e-14)
    for _ in range(99):
        last = law.update(DT, 0.02, 0, 0, 0, 0, 0, 0)
    # The integral of Ki*e1 over 100 samples of e1 = -0.02 (sign: u = -(...)).
    assert last.integral_term == pytest.approx(50 * 0.02 * 100 * DT, rel=0.02)
    assert last.integral_term > first.integral_term
    law.reset()
    again = law.update(DT, 0.02, 0, 0, 0, 0, 0, 0)
    assert (again.u, again.integral_term) == (first.u, first.integral_term)


def test_limits_and_faults():
    law = Vscpid(min_u=-5, max_u=5)
    out = law.update(DT, 1.0, 0, 0, 0, 0, 0, 0)  # e1 = -1 m: u = 1000 + ... mm, clamped
    assert out.u == 5.0 and out.saturated
    bad = law.update(DT, math.nan, 0, 0, 0, 0, 0, 0)
    assert bad.fault == "NonFiniteInput" and bad.u == 0.0
    assert law.update(0.0, 0, 0, 0, 0, 0, 0, 0).fault == "InvalidDt"


def test_smc_uses_the_nominal_model():
    a = Smc().update(DT, *SIGNALS[1])
    b = Smc(paper={"mass_kg": 200.0}).update(DT, *SIGNALS[1])
    assert a.equivalent_term != b.equivalent_term
    assert a.u == pytest.approx(a.equivalent_term + a.switching_term, rel=1e-12)


@pytest.mark.parametrize(
    "cls,kwargs,needle",
    [
        (Vscpid, {"lambda1": -1}, "controllers[0].lambda1 = -1: `gains.lambda1` is not positive"),
        (Vscpid, {"kp": math.inf}, "controllers[0].kp = inf"),
        (Pid, {"kd": -3}, "controllers[0].kd = -3"),
        (Vspid, {"switching": "tanh", "switching_width": 0}, "controllers[0].switching_width = 0"),
        (Vscpid, {"min_u": 1, "max_u": -1}, "controller.max_u = -1"),
        (Vscpid, {"kpp": 1}, "unknown field `kpp`; did you mean `kp`?"),
        (Vscpid, {"switching": "signum"}, "unknown variant `signum`"),
        (Smc, {"paper": {"mass_kg": 0}}, "plant.paper.mass_kg = 0 is out of range (allowed: > 0)"),
        (Pid, {"kind": "vscpid"}, "`kind` is given by the class"),
    ],
)
def test_bad_settings_name_the_key(cls, kwargs, needle):
    with pytest.raises(ValueError) as e:
        cls(**kwargs)
    assert needle in str(e.value)


def test_the_laws_equal_the_scenarios():
    """A law built from a scenario's entry is the scenario's (same keys, same defaults)."""
    d = vscpid.Scenario.builtin("paper-dynamic").to_dict()
    entry = {k: v for k, v in d["controllers"][2].items() if k != "kind"}
    law = Vscpid(**entry)
    assert law.config == entry
    assert law.name == "VSCPID"
    out = law.update(DT, *SIGNALS[2])
    assert out.u == Vscpid().update(DT, *SIGNALS[2]).u


def test_pickle_rebuilds_the_configuration():
    law = Vscpid(kp=500, h=1.5, name="mine")
    copy = pickle.loads(pickle.dumps(law))
    assert copy.config == law.config and copy.name == "mine"
    assert copy.update(DT, *SIGNALS[1]).u == law.update(DT, *SIGNALS[1]).u
    assert "kp=500" in repr(law)
