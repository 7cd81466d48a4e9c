"""`vscpid.excite` and `vscpid.identify`: a known two-chamber plant recovered from a simulated
excitation record given as a numpy dict, a pandas DataFrame and a CSV file."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

import vscpid
from conftest import REPO

KEYS = [
    "plant.twochamber.bulk_modulus_pa",
    "plant.twochamber.viscous_damping_n_s_per_m",
    "plant.twochamber.discharge_coefficient",
]
# The start: 50 % off the truth, in both directions.
FACTORS = [1.5, 0.5, 1.5]


@pytest.fixture(scope="module")
def truth() -> vscpid.Scenario:
    return vscpid.Scenario.from_file(REPO / "examples" / "twochamber-dynamic.toml")


def truth_values(s: vscpid.Scenario):
    t = s.to_dict()["plant"]["twochamber"]
    return {k: t[k.rsplit(".", 1)[1]] for k in KEYS}


@pytest.fixture(scope="module")
def excitation(truth) -> vscpid.Excitation:
    return vscpid.excite(truth, seed=11)


@pytest.fixture(scope="module")
def start(truth):
    return {k: v * f for (k, v), f in zip(truth_values(truth).items(), FACTORS)}


@pytest.fixture(scope="module")
def from_dict(truth, excitation, start) -> vscpid.Identification:
    return vscpid.identify(truth, excitation.record, fit=KEYS, start=start)


def assert_recovered(id: vscpid.Identification, truth: vscpid.Scenario) -> None:
    for k, t in truth_values(truth).items():
        assert abs(id.estimates[k] / t - 1.0) < 0.03, (k, id.estimates[k], t)


def test_excite_gives_a_record_and_its_closed_loop(excitation, truth, tmp_path):
    r = excitation.record
    assert list(r) == ["time_s", "spool_command_m", "spool_m", "position_m", "p1_pa", "p2_pa"]
    assert all(isinstance(v, np.ndarray) and v.dtype == np.float64 for v in r.values())
    assert len(r["time_s"]) == 8001 and r["time_s"][-1] == pytest.approx(8.0)
    assert excitation.record_csv.splitlines()[0] == "time_s,spool_command_m,spool_m,position_m,p1_pa,p2_pa"
    lo, hi = excitation.band_hz
    assert 0 < lo < excitation.natural_frequency_hz < hi
    assert 0 < excitation.amplitude_m
    assert excitation["amplitude_m"] == excitation.amplitude_m
    assert isinstance(excitation.scenario, vscpid.Scenario)
    assert excitation.scenario.controller_names == ["excite"]
    assert excitation.reference_csv.startswith("time_s,position_m\n")
    # The closed loop runs once its reference table is written where it reads it.
    (tmp_path / excitation.reference_file).write_text(excitation.reference_csv)
    d = excitation.scenario.to_dict()
    d["reference"]["path"] = str(tmp_path / excitation.reference_file)
    d["duration_s"] = 0.2
    runs = vscpid.run(vscpid.Scenario.from_dict(d))
    assert runs["excite"].ok


def test_identify_from_a_numpy_dict(from_dict, truth, start):
    id = from_dict
    assert_recovered(id, truth)
    assert id.parameter_names == KEYS
    assert [p["key"] for p in id.parameters] == KEYS
    for p in id.parameters:
        assert p["start"] == pytest.approx(start[p["key"]])
        lo, hi = p["ci95"]
        assert lo < p["estimate"] < hi
        assert p["std_error"] > 0
        assert p["at_bound"] is False
        assert p["unit"]
    assert id.correlation.shape == (3, 3)
    assert np.allclose(np.diag(id.correlation), 1.0)
    assert id.dof > 0 and id.replays > 0 and id.s2 > 0
    assert set(id.noise) == {"position_m", "p1_pa", "p2_pa"}
    assert all(n["estimated"] for n in id.noise.values())
    assert {(f["record"], f["role"], f["signal"]) for f in id.fits} == {
        ("data[0]", "fit", s) for s in ("position_m", "p1_pa", "p2_pa")
    }
    assert all(f["fit_percent"] > 90 for f in id.fits)
    assert all(set(f) >= {"rmse", "ljung_box_p", "residuals_white"} for f in id.fits)
    assert all(set(f) == {"kind", "parameters", "message"} for f in id.findings)
    (c,) = id.comparisons
    assert c["record"] == "data[0]" and c["role"] == "fit"
    assert len(c["time_s"]) == len(c["measured"]["position_m"]) == len(c["model"]["position_m"])
    assert isinstance(c["model"]["p1_pa"], np.ndarray)
    assert "bulk_modulus_pa" in repr(id)


def test_identified_scenario_runs(from_dict):
    s = from_dict.identified_scenario()
    assert isinstance(s, vscpid.Scenario)
    t = s.to_dict()["plant"]["twochamber"]
    for k, v in from_dict.estimates.items():
        assert t[k.rsplit(".", 1)[1]] == v
    d = s.to_dict()
    d["duration_s"] = 0.2
    runs = vscpid.run(vscpid.Scenario.from_dict(d))
    assert list(runs) == ["PID", "VSPID", "VSCPID"]
    assert all(r.ok for r in runs.values())


def test_to_pandas(from_dict):
    pd = pytest.importorskip("pandas")
    df = from_dict.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert list(df.index) == KEYS
    assert list(df.columns) == ["unit", "start", "estimate", "std_error", "ci95_low", "ci95_high", "at_bound"]
    assert df.loc[KEYS[0], "estimate"] == from_dict.estimates[KEYS[0]]
    assert from_dict.dataframe().equals(df)


def test_identify_from_a_dataframe_and_a_csv_file_with_validation(truth, excitation, start, from_dict, tmp_path):
    pd = pytest.importorskip("pandas")
    csv = tmp_path / "record.csv"
    csv.write_text(excitation.record_csv)
    steps = vscpid.excite(truth, kind="steps", seed=12)
    df = pd.DataFrame(steps.record)
    # The CSV holds the same numbers as the dict: the same fit, bit for bit.
    id = vscpid.identify(truth, [csv], fit=KEYS, start=start, validate=df)
    assert id.estimates == from_dict.estimates
    roles = {(f["record"], f["role"]) for f in id.fits}
    assert roles == {(str(csv), "fit"), ("validate[0]", "validation")}
    assert all(f["fit_percent"] > 90 for f in id.fits if f["role"] == "validation")
    # A DataFrame as the fit record gives the same estimates as the dict.
    id2 = vscpid.identify(truth, pd.DataFrame(excitation.record), fit=KEYS, start=start)
    assert id2.estimates == from_dict.estimates


def test_a_missing_column_raises_value_error_naming_it(truth, excitation):
    record = {k: v for k, v in excitation.record.items() if k != "time_s"}
    record["t"] = excitation.record["time_s"]
    with pytest.raises(ValueError, match=r"data\[0\].*no column `time_s`"):
        vscpid.identify(truth, record, fit=KEYS)
    # A column map names the source column it looks for.
    with pytest.raises(ValueError, match=r"data\[0\].*no column `t_ms`"):
        vscpid.identify(truth, record, fit=KEYS, columns={"time_s": "t_ms*0.001"})


def test_a_column_map_renames_and_scales(truth, excitation, start, from_dict):
    record = {k: v for k, v in excitation.record.items() if k not in ("time_s", "position_m")}
    record["t"] = excitation.record["time_s"]
    record["x_mm"] = excitation.record["position_m"] * 1e3
    # The fit releases the GIL: a Python thread keeps running meanwhile.
    ticks = []
    done = threading.Event()

    def tick():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.01)

    t = threading.Thread(target=tick)
    t.start()
    try:
        id = vscpid.identify(truth, record, fit=KEYS, start=start, columns=["time_s=t", "position_m=x_mm*0.001"])
    finally:
        done.set()
        t.join()
    assert len(ticks) > 20
    for k, v in from_dict.estimates.items():
        assert id.estimates[k] == pytest.approx(v, rel=1e-6)


def test_a_missing_csv_file_and_a_bad_value_name_the_file_and_line(truth, excitation, tmp_path):
    missing = tmp_path / "nope.csv"
    with pytest.raises(ValueError, match="nope.csv"):
        vscpid.identify(truth, missing, fit=KEYS)
    lines = excitation.record_csv.splitlines()
    lines[5] = lines[5].replace(",", ",x", 1)
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=r"bad.csv, line 6: column `spool_command_m`"):
        vscpid.identify(truth, bad, fit=KEYS)


def test_an_unknown_fit_key_suggests_the_nearest(truth, excitation):
    with pytest.raises(ValueError, match=r"bulk_modulus_p: no such parameter .*did you mean `plant\.twochamber\.bulk_modulus_pa`\?"):
        vscpid.identify(truth, excitation.record, fit=["plant.twochamber.bulk_modulus_p"])


def test_bad_options_raise_value_error(truth, excitation):
    with pytest.raises(ValueError, match="input"):
        vscpid.identify(truth, excitation.record, fit=KEYS, input="valve")
    with pytest.raises(ValueError, match="starts"):
        vscpid.identify(truth, excitation.record, fit=KEYS, starts=0)
    with pytest.raises(ValueError, match="threads"):
        vscpid.identify(truth, excitation.record, fit=KEYS, threads=-1)
    with pytest.raises(ValueError, match="noise"):
        vscpid.identify(truth, excitation.record, fit=KEYS, noise={"x_m": 1e-6})
    with pytest.raises(ValueError, match="fit"):
        vscpid.identify(truth, excitation.record, fit=[])
    with pytest.raises(ValueError, match="not numeric"):
        vscpid.identify(truth, {**excitation.record, "note": ["a"] * 8001}, fit=KEYS)
    with pytest.raises(ValueError, match="kind"):
        vscpid.excite(truth, kind="sine")
    with pytest.raises(ValueError, match="duration"):
        vscpid.excite(truth, duration_s=-1.0)
    with pytest.raises(TypeError):
        vscpid.identify(truth, 3.0, fit=KEYS)
