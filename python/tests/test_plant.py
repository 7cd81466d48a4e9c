"""`vscpid.plant`: the models one step at a time."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vscpid.plant import PaperModel, TwoChamberModel


def test_paper_model_states_outputs_and_rest():
    p = PaperModel()
    assert p.name == "paper" and p.state_names == ["y", "y_dot", "y_ddot"]
    assert p.spec["mass_kg"] == 100.0 and p.spec["supply_pressure_pa"] == 7e6
    x = p.rest_state(0.01, 2000.0)
    # At rest holding the load with the valve closed: no motion.
    np.testing.assert_array_equal(p.derivatives(0.0, x, 0.0, 2000.0), [0.0, 0.0, 0.0])
    o = p.outputs([0.01, 0.2, -1.0], spool_command_m=1e-4, load_force_n=100.0)
    assert (o["position_m"], o["velocity_m_s"], o["acceleration_m_s2"]) == (0.01, 0.2, -1.0)
    assert o["spool_position_m"] == 1e-4
    # x' = x2, x2' = x3 (the chain of integrators of eq. (3)).
    dx = p.derivatives(0.0, [0.0, 0.3, -2.0], 1e-4, 0.0)
    assert (dx[0], dx[1]) == (0.3, -2.0)


def test_the_spool_gain_is_gamma_a1_kq_of_eq_3():
    """At rest at y = 0 with no load, pL = 0 and Kc multiplies zero, so eq. (3) gives
    d(x3')/d(xv) = γ A1 Kq with eq. (2)'s Kq = Cd w sqrt(2 ps/(ρ(1+n³))), Vt = V1/(1+n³),
    γ = βe/(M Vt): computed here from the parameters alone."""
    p = PaperModel()
    s = p.spec
    n3 = (s["rod_side_area_m2"] / s["cap_area_m2"]) ** 3
    kq = s["discharge_coefficient"] * s["area_gradient_m"] * math.sqrt(
        2 * s["supply_pressure_pa"] / (s["oil_density_kg_per_m3"] * (1 + n3))
    )
    gamma = s["bulk_modulus_pa"] / (s["mass_kg"] * s["cap_volume_m3"] / (1 + n3))
    h = 1e-6
    slope = p.derivatives(0.0, [0, 0, 0], h)[2] / h
    assert p.derivatives(0.0, [0, 0, 0], 0.0)[2] == 0.0
    assert slope == pytest.approx(gamma * s["cap_area_m2"] * kq, rel=1e-12)


def rk4(f, t, x, h):
    """The classical RK4 step (independent of vscpid-ode)."""
    k1 = f(t, x)
    k2 = f(t + h / 2, x + h / 2 * k1)
    k3 = f(t + h / 2, x + h / 2 * k2)
    k4 = f(t + h, x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


@pytest.mark.parametrize("model", [PaperModel(), TwoChamberModel()])
def test_step_is_rk4_of_derivatives(model):
    x = model.rest_state(0.0, 500.0)
    f = lambda t, x: model.derivatives(t, x, 2e-4, 500.0)  # noqa: E731
    for substeps in (1, 4):
        want = x.copy()
        h = 1e-4 / substeps
        for _ in range(substeps):
            want = rk4(f, 0.0, want, h)
        got = model.step(x, 1e-4, 2e-4, 500.0, substeps=substeps)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-18)
    assert not np.shares_memory(got, x)


def test_step_converges_at_fourth_order():
    p = PaperModel()
    x = p.rest_state(0.0, 0.0)
    fine = p.step(x, 5e-3, 5e-4, 0.0, substeps=256)
    e1 = abs(p.step(x, 5e-3, 5e-4, 0.0, substeps=8)[0] - fine[0])
    e2 = abs(p.step(x, 5e-3, 5e-4, 0.0, substeps=16)[0] - fine[0])
    assert 10 < e1 / e2 < 22  # 2^4 = 16


def test_two_chamber_model():
    m = TwoChamberModel(stroke_m=0.2)
    assert m.name == "twochamber" and len(m.state_names) == 6
    x = m.rest_state(0.0, 1000.0)
    o = m.outputs(x)
    assert o["cap_pressure_pa"] is not None and o["rod_pressure_pa"] is not None
    # Holding 1000 N at rest: p1 A1 - p2 A2 = 1000 N (force balance, K y = 0 at y = 0).
    s = m.spec
    assert o["cap_pressure_pa"] * s["cap_area_m2"] - o["rod_pressure_pa"] * s["rod_side_area_m2"] == pytest.approx(1000.0, rel=1e-9)
    assert m.spec["stroke_m"] == 0.2


@pytest.mark.parametrize(
    "cls,kwargs,needle",
    [
        (PaperModel, {"mass_kg": -1}, "mass_kg = -1 is out of range (allowed: > 0)"),
        (PaperModel, {"mas": 1}, "unknown field `mas`"),
        (TwoChamberModel, {"discharge_coefficient": 2}, "discharge_coefficient = 2"),
        (TwoChamberModel, {"stroke_m": math.nan}, "stroke_m = NaN is not finite"),
    ],
)
def test_bad_parameters_name_the_field(cls, kwargs, needle):
    with pytest.raises(ValueError) as e:
        cls(**kwargs)
    assert needle in str(e.value)


def test_bad_states_and_intervals():
    p = PaperModel()
    with pytest.raises(ValueError, match="x has 2 components; this model has 3 states"):
        p.derivatives(0.0, [0.0, 0.0], 0.0)
    with pytest.raises(ValueError, match="invalid interval"):
        p.step([0, 0, 0], -1e-3, 0.0)
    with pytest.raises(ValueError, match="substeps"):
        p.step([0, 0, 0], 1e-3, 0.0, substeps=0)
    # A non-finite state is the caller's input: a ValueError naming the component.
    with pytest.raises(ValueError, match=r"`x\[0\]` = inf: must be a finite number"):
        p.step([math.inf, 0, 0], 1e-3, 0.0)
