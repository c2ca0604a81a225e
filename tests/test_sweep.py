"""Papermill sweeps (jibcrane_core.sweep): spec validation, keys, failures, resume, local vs dask.

The fast tests run `tests/data/sweep_tiny.ipynb` (a parameters cell, a validation cell that
raises ValueError on bad input, ``weighted = scale * sum(Q_diag) / R``, a results write), so
every expected number has a closed form. One slower test runs the real notebook 02.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from numpy.testing import assert_allclose

from jibcrane_core import sweep
from jibcrane_core.sweep import (SweepSpecError, VOLATILE_COLUMNS, collect_summary, load_spec,
                                 point_key, read_summary, run_sweep, summary_grid)

REPO = Path(__file__).resolve().parent.parent
TINY = "tests/data/sweep_tiny.ipynb"
PAPER_Q = [2000.0, 500.0, 100.0, 100.0, 100.0, 0.0, 0.0]


def _tiny_spec(**extra):
    spec = {"name": "tiny", "notebook": TINY}
    spec.update(extra)
    return spec


def _comparable(rows):
    # timing, worker and package provenance legitimately differ between identical sweeps
    return [{k: v for k, v in r.items() if k not in VOLATILE_COLUMNS} for r in rows]


# ------------------------------------------------------------------ spec validation (no kernel)

def test_unknown_notebook_fails_before_anything_runs(tmp_path):
    with pytest.raises(SweepSpecError, match="notebook 'no_such_notebook.ipynb' not found"):
        run_sweep(_tiny_spec(notebook="no_such_notebook.ipynb", grid={"R": [1.0]}), tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_unknown_parameter_name_fails_before_anything_runs(tmp_path):
    with pytest.raises(SweepSpecError, match=r"unknown parameter name\(s\) \['Rr'\].*'R'"):
        run_sweep(_tiny_spec(grid={"Rr": [1.0, 2.0]}), tmp_path)
    with pytest.raises(SweepSpecError, match=r"\['gama_s'\]"):
        load_spec(_tiny_spec(points=[{"R": 1.0}, {"gama_s": 1.0}]))
    with pytest.raises(SweepSpecError, match=r"\['sigma'\]"):
        load_spec(_tiny_spec(fixed={"sigma": 1.0}, grid={"R": [1.0]}))
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("bad, message", [
    ({"grid": {"R": 1.0}}, "grid.R must be a non-empty list"),
    ({"grid": {"R": []}}, "grid.R must be a non-empty list"),
    ({"points": {"R": 1.0}}, "points must be a list of mappings"),
    ({}, "gives no points"),
    ({"grid": {"R": [1.0]}, "gird": {}}, "unknown keys \\['gird'\\]"),
    ({"points": [{"results_path": "x.json"}]}, "set by the sweep itself"),
    ({"grid": {"R": [1.0]}, "timeout_s": -1}, "timeout_s must be a number > 0"),
    ({"monte_carlo": {"samples": 3, "distributions": {"R": {"uniform": [1, 2]}}}},
     "seed must be an integer"),
    ({"monte_carlo": {"samples": 3, "seed": 1, "distributions": {"R": {"uniform": [2, 1]}}}},
     "uniform is reversed"),
    ({"monte_carlo": {"samples": 3, "seed": 1, "distributions": {"R": {"beta": [2, 1]}}}},
     "needs exactly one of"),
    ({"monte_carlo": {"samples": 3, "seed": 1,
                      "distributions": {"Q_diag": {"uniform": [[0, 1], [2]]}}}},
     "list of \\[low, high\\] pairs"),
    ({"monte_carlo": {"samples": 3, "seed": 1,
                      "distributions": {"Q_diag": {"uniform": [[0, 1], [2, 3]], "size": 7}}}},
     "size is 7 but 2 per-entry ranges"),
    ({"monte_carlo": {"samples": 3, "seed": 1,
                      "distributions": {"Q_diag": {"uniform": [[0, 1], [3, 2]]}}}},
     "uniform is reversed"),
])
def test_malformed_spec_is_rejected(bad, message):
    with pytest.raises(SweepSpecError, match=message):
        load_spec(_tiny_spec(**bad))


def test_spec_file_name_defaults_to_stem_and_cli_returns_2_on_bad_spec(tmp_path, capsys):
    path = tmp_path / "my_sweep.yaml"
    path.write_text(yaml.safe_dump({"notebook": TINY, "grid": {"R": [1, 2]}}))
    assert load_spec(path).name == "my_sweep"
    assert sweep.main([str(path), "--dry-run"]) == 0
    assert len([ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("  ")]) == 2
    path.write_text(yaml.safe_dump({"notebook": TINY, "grid": {"Q": [1]}}))
    assert sweep.main([str(path), "--out", str(tmp_path / "out")]) == 2
    assert "unknown parameter name(s) ['Q']" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_grid_points_and_monte_carlo_compose():
    spec = load_spec(_tiny_spec(fixed={"scale": 3.0, "Q_diag": PAPER_Q}, grid={"R": [1, 2]},
                                points=[{"R": 5.0}, {"R": 1.0}]))  # {"R": 1} duplicates the grid
    assert sorted(p.parameters["R"] for p in spec.points) == [1, 2, 5.0]
    assert all(p.parameters["scale"] == 3.0 for p in spec.points)
    spec = load_spec(_tiny_spec(grid={"R": [1, 2], "Q_diag": [PAPER_Q]}, points=[{"R": 1.0}]))
    assert len(spec.points) == 3  # a point without Q_diag is not the grid's (R=1, Q_diag) one
    mc = {"samples": 4, "seed": 7, "distributions": {"scale": {"loguniform": [0.1, 10.0]},
                                                      "Q_diag": {"uniform": [0, 1], "size": 7}}}
    a = load_spec(_tiny_spec(grid={"R": [1.0, 2.0]}, monte_carlo=mc))
    b = load_spec(_tiny_spec(grid={"R": [1.0, 2.0]}, monte_carlo=mc))
    assert len(a.points) == 8  # every grid point crossed with every draw
    assert [p.key for p in a.points] == [p.key for p in b.points]  # reproducible draws
    scales = np.array([p.parameters["scale"] for p in a.points])
    assert np.all((scales >= 0.1) & (scales <= 10.0)) and len(set(scales)) == 4
    assert all(len(p.parameters["Q_diag"]) == 7 for p in a.points)


def test_monte_carlo_per_entry_ranges_draw_each_entry_in_its_own_range():
    ranges = [[1.54, 2.86], [2.94, 5.46], [2.24, 4.16], [0.0, 0.0], [9.0, 10.0], [0, 1], [0, 1]]
    mc = {"samples": 50, "seed": 3, "distributions": {"Q_diag": {"uniform": ranges}}}
    spec = load_spec(_tiny_spec(monte_carlo=mc))
    draws = np.array([p.parameters["Q_diag"] for p in spec.points])
    assert draws.shape == (50, 7)
    lo, hi = np.array(ranges, dtype=float).T
    assert np.all((draws >= lo) & (draws <= hi))
    assert np.all(draws[:, 3] == 0.0)
    # each entry uses its range (not one shared range): the means sit near the mid-points
    np.testing.assert_allclose(draws[:, :3].mean(axis=0), (lo + hi)[:3] / 2, rtol=0.1)
    logs = load_spec(_tiny_spec(monte_carlo={"samples": 20, "seed": 3, "distributions": {
        "Q_diag": {"loguniform": [[1, 10], [100, 1000]] + [[1, 1]] * 5}}}))
    q = np.array([p.parameters["Q_diag"] for p in logs.points])
    assert np.all((q[:, 0] >= 1) & (q[:, 0] <= 10) & (q[:, 1] >= 100) & (q[:, 1] <= 1000))


def test_point_key_depends_on_code_and_parameters_only(tmp_path):
    nb = json.loads((REPO / TINY).read_text())
    h = sweep.notebook_code_hash(json.dumps(nb))
    assert point_key(h, {"R": 1, "scale": 2.0}) == point_key(h, {"scale": 2.0, "R": 1.0})
    assert point_key(h, {"R": 1.0}) != point_key(h, {"R": 1.0 + 1e-12})
    nb["cells"][0]["source"] = "# edited prose"
    nb["cells"][-1]["outputs"] = [{"output_type": "stream", "name": "stdout", "text": "x"}]
    assert sweep.notebook_code_hash(json.dumps(nb)) == h
    nb["cells"][-2]["source"] += "\nweighted = weighted + 0"
    assert sweep.notebook_code_hash(json.dumps(nb)) != h
    assert sweep.notebook_parameter_names((REPO / TINY).read_text()) == (
        "Q_diag", "R", "scale", "fail_after_validation", "counter_path", "results_path")


def test_summary_grid_pivots_and_rejects_collisions(tmp_path):
    rows = [{"key": f"k{i}", "status": "done", "param.a": a, "param.b": b, "result.v": 10 * a + b}
            for i, (a, b) in enumerate([(1, 1), (1, 2), (2, 1), (2, 2), (3, 1)])]
    rows.append({"key": "k9", "status": "failed", "param.a": 3, "param.b": 2, "error": "R must"})
    path = sweep.write_summary(rows, tmp_path / "s.csv")
    summary = read_summary(path)
    a_vals, b_vals, grid = summary_grid(summary, "param.a", "param.b", "result.v")
    assert_allclose(a_vals, [1, 2, 3]) and assert_allclose(b_vals, [1, 2])
    assert_allclose(grid, [[11, 12], [21, 22], [31, np.nan]], equal_nan=True)
    assert summary["error"][-1] == "R must"
    # keys stay text even when they read as numbers ("8e29..." would be inf, "00...12" an int)
    keys = ["8e29207165126624", "0000000000000012", "abcdef0123456789"]
    path = sweep.write_summary([{"key": k, "status": "done", "param.x": 1.5} for k in keys],
                               tmp_path / "keys.csv")
    assert list(read_summary(path)["key"]) == keys
    with pytest.raises(ValueError, match="several rows"):
        summary_grid({"x": np.array([1, 1.0]), "y": np.array([2, 2.0]), "v": np.array([0, 1.0])},
                     "x", "y", "v")


# ------------------------------------------------------------------ running (tiny notebook)

def _grid_spec():
    # 20 good points + 3 deliberately bad ones
    return _tiny_spec(name="grid20", fixed={"Q_diag": PAPER_Q},
                      grid={"R": [0.5, 1.0, 2.0, 4.0], "scale": [0.0, 1.0, 2.0, 3.0, 5.0]},
                      points=[{"R": -1.0}, {"Q_diag": [2000, 500, "heavy", 100, 100, 0, 0]},
                              {"scale": "abc"}])


def test_local_and_dask_give_identical_summaries_and_bad_points_fail_named(tmp_path):
    from distributed import LocalCluster

    spec = load_spec(_grid_spec())
    assert len(spec.points) == 23
    local = run_sweep(spec, tmp_path / "local", workers=2, progress=False)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster:
        dask = run_sweep(spec, tmp_path / "dask", scheduler=cluster.scheduler_address,
                         progress=False)
    for report in (local, dask):
        assert (report.total, report.done, report.failed, report.executed) == (23, 20, 3, 23)
    rows_local = collect_summary(spec, local.run_dir)
    rows_dask = collect_summary(spec, dask.run_dir)
    for a, b in zip(_comparable(rows_local), _comparable(rows_dask)):
        assert a == b, {k: (a.get(k), b.get(k)) for k in set(a) | set(b) if a.get(k) != b.get(k)}
    assert len(rows_local) == len(rows_dask) == 23
    # the CSV files too, cell for cell apart from the volatile columns
    s_local, s_dask = read_summary(local.summary_path), read_summary(dask.summary_path)
    assert [c for c in s_local if c not in VOLATILE_COLUMNS] == [c for c in s_dask
                                                                if c not in VOLATILE_COLUMNS]
    for col in s_local:
        if col not in VOLATILE_COLUMNS:
            assert list(s_local[col].astype(str)) == list(s_dask[col].astype(str)), col

    done = [r for r in rows_local if r["status"] == "done"]
    R = np.array([r["param.R"] for r in done])
    scale = np.array([r["param.scale"] for r in done])
    assert_allclose([r["result.weighted"] for r in done], scale * 2800.0 / R, rtol=1e-14)
    assert_allclose([r["result.nested.half"] for r in done], scale * 1400.0 / R, rtol=1e-14)
    assert not any("result.series[0]" in r for r in done)  # long lists are not flattened

    failed = {r["error_parameter"]: r for r in rows_local if r["status"] == "failed"}
    assert set(failed) == {"R", "Q_diag", "scale"}
    assert failed["R"]["error"] == "R must be > 0, got -1.0"
    assert failed["Q_diag"]["error"].startswith("Q_diag[2] must be a real number")
    assert failed["R"]["error_stage"] == failed["Q_diag"]["error_stage"] == "prevalidation"
    # 'scale' has no shared rule: the notebook's own validation cell raised, through papermill
    assert (failed["scale"]["error_stage"], failed["scale"]["error_name"]) == ("notebook",
                                                                               "ValueError")
    assert failed["scale"]["error"] == "scale must be a real number, got 'abc'"
    folder = local.run_dir / failed["scale"]["key"]
    assert (folder / "notebook.ipynb").is_file() and not (folder / "results.json").exists()


def test_rerun_skips_done_points_and_redoes_failed_ones(tmp_path):
    counter = tmp_path / "executions.jsonl"
    spec = _tiny_spec(fixed={"counter_path": str(counter)},
                      grid={"R": [1.0, 2.0]},
                      points=[{"R": 3.0, "fail_after_validation": True}])
    first = run_sweep(spec, tmp_path, workers=2, progress=False)
    assert (first.done, first.failed, first.executed) == (2, 1, 3)
    failed_key = next(r["key"] for r in collect_summary(load_spec(spec), first.run_dir)
                      if r["status"] == "failed")
    assert len(counter.read_text().splitlines()) == 3
    second = run_sweep(spec, tmp_path, workers=2, progress=False)
    assert (second.skipped, second.executed, second.executed_keys) == (2, 1, [failed_key])
    assert len(counter.read_text().splitlines()) == 4  # only the failed point ran again
    status = json.loads((first.run_dir / failed_key / "status.json").read_text())
    assert (status["attempts"], status["error_name"]) == (2, "RuntimeError")
    third = run_sweep(spec, tmp_path, progress=False, redo_failed=False)
    assert third.executed == 0 and len(counter.read_text().splitlines()) == 4
    # a done point computed by other package sources is redone only when asked to
    done_key = next(k for k in second.executed_keys + first.executed_keys if k != failed_key)
    status_path = first.run_dir / done_key / "status.json"
    status = json.loads(status_path.read_text())
    assert status["package_hash"] == sweep.package_code_hash()
    status_path.write_text(json.dumps(dict(status, package_hash="0" * 16)))
    assert run_sweep(spec, tmp_path, progress=False, redo_failed=False).executed == 0
    fourth = run_sweep(spec, tmp_path, progress=False, redo_failed=False, redo_stale=True)
    assert fourth.executed_keys == [done_key] and len(counter.read_text().splitlines()) == 5


def test_killed_sweep_resumes_with_only_the_missing_points(tmp_path):
    counter = tmp_path / "executions.jsonl"
    spec_path = tmp_path / "kill.yaml"
    spec_path.write_text(yaml.safe_dump({"notebook": str(REPO / TINY),
                                         "fixed": {"counter_path": str(counter)},
                                         "grid": {"R": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]}}))
    spec = load_spec(spec_path)
    run_dir = tmp_path / "out" / "kill"
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.Popen([sys.executable, "-m", "jibcrane_core.sweep", str(spec_path),
                             "--workers", "1", "--out", str(tmp_path / "out"), "--no-progress"],
                            cwd=REPO, env=env, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    try:
        while time.monotonic() < deadline:
            if len(list(run_dir.glob("*/status.json"))) >= 3:
                break
            assert proc.poll() is None, "the sweep ended before it could be killed"
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the client, its pool and their kernels
        proc.wait()
    time.sleep(1.5)  # an orphaned kernel notices its dead parent within ~1 s
    done_before = {p.parent.name: p.read_bytes() for p in run_dir.glob("*/status.json")}
    assert 3 <= len(done_before) < 8, "kill came too late to test resuming"
    runs_before = len(counter.read_text().splitlines())

    report = run_sweep(spec_path, tmp_path / "out", workers=2, progress=False)
    missing = {p.key for p in spec.points} - set(done_before)
    assert (report.done, report.skipped) == (8, len(done_before))
    assert set(report.executed_keys) == missing
    assert len(counter.read_text().splitlines()) - runs_before == len(missing)
    for key, content in done_before.items():  # finished points were not touched
        assert (run_dir / key / "status.json").read_bytes() == content
    rows = read_summary(report.summary_path)
    assert_allclose(rows["result.weighted"], 2800.0 / rows["param.R"], rtol=1e-14)


# ------------------------------------------------------------------ real notebook (slower)

def test_real_notebook_02_sweep_with_bad_points(tmp_path):
    """The 'must show' of issue 6 on notebook 02: bad Q entry, R = -1, a box with no robust
    controller fail with the parameter named; the good point's K arrives in the summary."""
    if not sorted((REPO / "notebooks").glob("02_*.ipynb")):
        pytest.skip("notebook 02 does not exist yet")
    spec = load_spec({"name": "nb02", "notebook": "02_*.ipynb",
                      "points": [{"R": 1.0}, {"R": -1.0},
                                 {"Q_diag": [2000, 500, "x", 100, 100, 0, 0]},
                                 # rope lengths and hoisting rates far too wide for one gain
                                 {"l_bounds": [0.01, 50.0], "ld_bounds": [-50.0, 50.0],
                                  "ldd_bounds": [-500.0, 500.0]}]})
    report = run_sweep(spec, tmp_path, workers=2, progress=False)
    assert (report.done, report.failed) == (1, 3)
    rows = collect_summary(spec, report.run_dir)
    good = next(r for r in rows if r["status"] == "done")
    from jibcrane_core.lmi import robust_lq_gain
    from jibcrane_core.model import CraneParameters, UncertaintyBox

    K = robust_lq_gain(CraneParameters(), UncertaintyBox(), R=1.0).K
    assert_allclose([good[f"result.K[{i}]"] for i in range(5)], K, rtol=1e-6, atol=1e-9)
    failed = {r["error_parameter"]: r for r in rows if r["status"] == "failed"}
    assert set(failed) == {"R", "Q_diag", "l_bounds,ld_bounds,ldd_bounds"}
    box_row = failed["l_bounds,ld_bounds,ldd_bounds"]
    assert (box_row["error_stage"], box_row["error_name"]) == ("notebook", "LMIInfeasibleError")
    assert "infeasible" in box_row["error"] and "no robust LQ controller" in box_row["error"]
