"""`vscpid.montecarlo` and `vscpid.merge`: equal to the CLI's `runs.csv` and `merge`."""

from __future__ import annotations

import numpy as np
import pytest

import vscpid
from conftest import REPO, run_cli

MC = {
    "metrics": ["rmse", "max_abs", "iae", "disturbance_peak"],
    "parameters": {
        "mass": {"distribution": "uniform", "low": 0.5, "high": 1.5},
        "bulk_modulus": {"distribution": "normal", "mean": 1.0, "std": 0.1, "low": 0.7, "high": 1.3},
    },
    "load_step": {
        "force_fraction": {"distribution": "uniform", "low": 0.0, "high": 0.3},
        "time_s": {"distribution": "fixed", "value": 0.2},
    },
}


@pytest.fixture
def small_study() -> vscpid.Scenario:
    d = vscpid.Scenario.builtin("paper-dynamic").to_dict()
    d["duration_s"] = 0.4
    d["plant"]["model"] = "twochamber"
    d["sample"]["substeps"] = 1
    return vscpid.Scenario.from_dict(d)


def frames_equal(a, b):
    """Equal column names and values (NaN equal to NaN, strings exactly)."""
    assert list(a.keys()) == list(b.keys())
    for c in a.keys():
        x, y = np.asarray(a[c]), np.asarray(b[c])
        if x.dtype == object:
            assert list(x) == list(y), c
        else:
            assert x.dtype == y.dtype and np.array_equal(x, y, equal_nan=True), c


def test_the_builtin_study_equals_the_clis_runs_csv(cli, tmp_path):
    run_cli(cli, "montecarlo", "robustness", "--runs", "5", "--seed", "3", "--threads", "1",
            "--out", str(tmp_path / "cli"))
    df = vscpid.montecarlo("robustness", runs=5, seed=3, threads=2, out_dir=tmp_path / "py")
    want = vscpid.read_runs_csv(tmp_path / "cli" / "runs.csv")
    frames_equal(df, want)
    # The folder is the CLI's, byte for byte.
    for f in ("runs.csv", "summary.csv", "pairwise.csv", "study.toml"):
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    assert list(df.columns[:8]) == ["index", "bulk_modulus", "supply_pressure", "mass",
                                    "viscous_damping", "stiffness", "leakage", "coulomb_friction"]
    assert list(df["index"]) == [0, 1, 2, 3, 4]
    assert (df["VSCPID.error"] == "").all()
    assert (df["VSCPID.rmse"] > 0).all()


def test_a_scenario_with_a_montecarlo_dict_equals_the_cli_on_the_same_file(cli, tmp_path, small_study):
    df = vscpid.montecarlo(small_study, runs=6, seed=11, montecarlo=MC)
    path = tmp_path / "study.toml"
    path.write_text(small_study.to_toml() + "\n" + vscpid._vscpid.dict_to_toml({"montecarlo": MC}))
    run_cli(cli, "montecarlo", str(path), "--runs", "6", "--seed", "11", "--out", str(tmp_path / "cli"))
    frames_equal(df, vscpid.read_runs_csv(tmp_path / "cli" / "runs.csv"))
    # The same study from the file, through Python.
    frames_equal(vscpid.montecarlo(path, runs=6, seed=11), df)
    assert "load_force_fraction" in df.columns and (df["load_time_s"] == 0.2).all()


def test_shards_tile_the_study_and_merge_equals_it(tmp_path, small_study):
    pd = pytest.importorskip("pandas")
    whole = vscpid.montecarlo(small_study, 7, 5, 1, montecarlo=MC, out_dir=tmp_path / "whole")
    parts = [
        vscpid.montecarlo(small_study, 7, 5, 1, (k, 3), montecarlo=MC, out_dir=tmp_path / f"s{k}")
        for k in (1, 2, 3)
    ]
    assert [len(p) for p in parts] == [2, 2, 3]
    frames_equal(pd.concat(parts, ignore_index=True), whole)
    merged = vscpid.merge([tmp_path / f"s{k}" for k in (3, 1, 2)], tmp_path / "merged")
    frames_equal(merged, whole)
    for f in ("runs.csv", "summary.csv", "pairwise.csv", "study.toml"):
        assert (tmp_path / "merged" / f).read_bytes() == (tmp_path / "whole" / f).read_bytes(), f
    # "K/N" text works too, and the thread count does not matter.
    frames_equal(vscpid.montecarlo(small_study, 7, 5, 0, "2/3", montecarlo=MC), parts[1])


def test_without_pandas_it_is_a_dict_of_numpy_arrays(small_study):
    d = vscpid.montecarlo(small_study, runs=2, seed=1, montecarlo=MC, as_pandas=False)
    assert isinstance(d, dict)
    assert d["index"].dtype == np.int64 and d["PID.rmse"].dtype == np.float64
    assert d["PID.error"].dtype == object and list(d["PID.error"]) == ["", ""]


def test_study_files_from_examples():
    df = vscpid.montecarlo(REPO / "examples" / "montecarlo-dynamic.toml", runs=1, seed=1, as_pandas=False)
    assert list(df["index"]) == [0]


@pytest.mark.parametrize(
    "kwargs,needle",
    [
        ({"runs": 4, "shard": (5, 4)}, "invalid `--shard` = 5/4: K must be in 1..=4"),
        ({"runs": 4, "shard": "x"}, "expected K/N"),
        ({"runs": None}, "invalid `runs` = none given"),
        ({"runs": 0}, "invalid `runs` = 0: must be >= 1"),
        ({"runs": 2, "threads": 5000}, "threads"),
        ({"runs": 2, "montecarlo": {"parameters": {"mass": {"distribution": "uniform", "low": 1.5, "high": 0.5}}}},
         "montecarlo.parameters.mass.low"),
        ({"runs": 2, "montecarlo": {"metrics": ["rmsd"]}}, "montecarlo.metrics"),
        ({"runs": 2, "montecarlo": {"colour": 1}}, "unknown field `colour`"),
    ],
)
def test_bad_study_settings_name_them(small_study, kwargs, needle):
    with pytest.raises(ValueError) as e:
        vscpid.montecarlo(small_study, **kwargs)
    assert needle in str(e.value)


def test_bad_study_inputs(tmp_path):
    with pytest.raises(ValueError, match="cannot read the scenario file .*missing.toml"):
        vscpid.montecarlo(tmp_path / "missing.toml", runs=1)
    with pytest.raises(ValueError, match="goes with a Scenario"):
        vscpid.montecarlo("robustness", runs=1, montecarlo={})
    with pytest.raises(ValueError):
        vscpid.merge([tmp_path], tmp_path / "out")


def test_montecarlo_refuses_a_foreign_non_empty_folder_and_marks_its_own_complete(tmp_path):
    """`out_dir` goes through vscpid's one output writer: a non-empty folder it did not write
    is refused before anything runs and its files are left alone; a folder it writes ends with
    a manifest that says the study completed."""
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("my work")
    with pytest.raises(FileExistsError, match="not empty"):
        vscpid.montecarlo("robustness", runs=2, seed=1, out_dir=mine)
    assert [p.name for p in mine.iterdir()] == ["thesis.tex"]
    assert (mine / "thesis.tex").read_text() == "my work"
    out = tmp_path / "study"
    vscpid.montecarlo("robustness", runs=2, seed=1, out_dir=out)
    manifest = (out / ".vscpid-manifest.toml").read_text()
    assert "complete = true" in manifest and '"runs.csv"' in manifest, manifest
