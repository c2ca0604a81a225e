"""Papermill sweeps (jibcrane_core.workflow.sweep): spec validation, keys, failures, resume, local vs dask.

The tests run `tests/data/sweep_tiny.ipynb` (a parameters cell, a validation cell that
raises ValueError on bad input, ``weighted = scale * sum(Q_diag) / R``, a results write), so
every expected number has a closed form. Chapter 6 runs a real sweep of chapter 5 (nbval).
"""

import json
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from jupyter_core.utils import ensure_event_loop
from numpy.testing import assert_allclose

from jibcrane_core.workflow import sweep
from jibcrane_core.workflow import spec
from jibcrane_core.workflow.spec import SweepSpecError, load_spec, point_key
from jibcrane_core.workflow.sweep import VOLATILE_COLUMNS, collect_summary, read_summary, run_sweep

REPO = Path(__file__).resolve().parent.parent
TINY = "tests/data/sweep_tiny.ipynb"
PAPER_Q = [2000.0, 500.0, 100.0, 100.0, 100.0, 0.0, 0.0]


def _tiny_spec(**extra):
    spec = {"name": "tiny", "notebook": TINY}
    spec.update(extra)
    return spec


def _failures(spec, report):
    """The failed points' stage, name and message: what an assertion on the counts shows."""
    rows = collect_summary(spec, report.run_dir)
    return [(r["error_stage"], r["error_name"], str(r["error"])[:400])
            for _, r in rows[rows.status == "failed"].iterrows()]


def _comparable(frame):
    # timing, worker and package provenance legitimately differ between identical sweeps
    return frame.drop(columns=[c for c in VOLATILE_COLUMNS if c in frame]).reset_index(drop=True)


# ------------------------------------------------------------------ spec validation (no kernel)

def test_unknown_notebook_fails_before_anything_runs(tmp_path):
    with pytest.raises(SweepSpecError, match="notebook 'no_such_notebook.ipynb' not found"):
        run_sweep(_tiny_spec(notebook="no_such_notebook.ipynb", grid={"R": [1.0]}), tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_unknown_parameter_name_fails_before_anything_runs(tmp_path):
    # the chapters' rule (book.parameters.check_parameter_names), with the notebook's name
    with pytest.raises(SweepSpecError,
                       match=r"^Rr: not a parameter of sweep_tiny.ipynb \(did you mean R\?\)$"):
        run_sweep(_tiny_spec(grid={"Rr": [1.0, 2.0]}), tmp_path)
    with pytest.raises(SweepSpecError, match=r"^gama_s: not a parameter of sweep_tiny.ipynb "
                                             r"\(its parameters: Q_diag, R, scale, "):
        load_spec(_tiny_spec(points=[{"R": 1.0}, {"gama_s": 1.0}]))
    with pytest.raises(SweepSpecError, match=r"^Q: .*did you mean Q_diag\?\); "
                                             r"sigma: not a parameter of sweep_tiny.ipynb"):
        load_spec(_tiny_spec(fixed={"sigma": 1.0}, grid={"R": [1.0], "Q": [[1]]}))
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("bad, message", [
    ({"grid": {"R": 1.0}}, "grid.R must be a non-empty list"),
    ({"grid": {"R": []}}, "grid.R must be a non-empty list"),
    ({"points": {"R": 1.0}}, "points must be a list of mappings"),
    ({}, "gives no points"),
    ({"grid": {"R": [1.0]}, "gird": {}}, "unknown keys \\['gird'\\]"),
    ({"points": [{"results_path": "x.json"}]}, "set by the sweep itself"),
    ({"grid": {"R": [1.0]}, "timeout_s": -1}, "timeout_s must be a number > 0"),
    ({"monte_carlo": {"samples": 3}}, "unknown keys \\['monte_carlo'\\]"),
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
    err = capsys.readouterr().err
    assert "Q: not a parameter of sweep_tiny.ipynb (did you mean Q_diag?)" in err
    assert not (tmp_path / "out").exists()


def test_grid_points_and_monte_carlo_compose():
    spec = load_spec(_tiny_spec(fixed={"scale": 3.0, "Q_diag": PAPER_Q}, grid={"R": [1, 2]},
                                points=[{"R": 5.0}, {"R": 1.0}]))  # {"R": 1} duplicates the grid
    assert sorted(p.parameters["R"] for p in spec.points) == [1, 2, 5.0]
    assert all(p.parameters["scale"] == 3.0 for p in spec.points)
    spec = load_spec(_tiny_spec(grid={"R": [1, 2], "Q_diag": [PAPER_Q]}, points=[{"R": 1.0}]))
    assert len(spec.points) == 3  # a point without Q_diag is not the grid's (R=1, Q_diag) one


def test_point_key_depends_on_code_and_parameters_only(tmp_path):
    nb = json.loads((REPO / TINY).read_text())
    h = spec.notebook_code_hash(json.dumps(nb))
    assert point_key(h, {"R": 1, "scale": 2.0}) == point_key(h, {"scale": 2.0, "R": 1.0})
    assert point_key(h, {"R": 1.0}) != point_key(h, {"R": 1.0 + 1e-12})
    nb["cells"][0]["source"] = "# edited prose"
    nb["cells"][-1]["outputs"] = [{"output_type": "stream", "name": "stdout", "text": "x"}]
    assert spec.notebook_code_hash(json.dumps(nb)) == h
    nb["cells"][-2]["source"] += "\nweighted = weighted + 0"
    assert spec.notebook_code_hash(json.dumps(nb)) != h
    assert spec.notebook_parameter_names((REPO / TINY).read_text()) == (
        "Q_diag", "R", "scale", "fail_after_validation", "counter_path", "results_path")


def test_summary_keeps_keys_as_text_and_flattens_short_lists(tmp_path):
    # keys stay text even when they read as numbers ("8e29..." would be inf, "00...12" an int)
    keys = ["8e29207165126624", "0000000000000012", "abcdef0123456789"]
    path = tmp_path / "keys.csv"
    import pandas as pd

    pd.DataFrame({"key": keys, "status": ["done"] * 3, "param.x": [1.5] * 3}).to_csv(
        path, index=False)
    assert list(read_summary(path)["key"]) == keys
    assert sweep._flat("result", {"K": [1, 2], "series": list(range(50)), "a": {"b": 3}}) == {
        "result.K[0]": 1, "result.K[1]": 2, "result.a.b": 3}


# ------------------------------------------------------------------ running (tiny notebook)

@pytest.fixture(scope="module")
def scheduler():
    """One in-process Dask cluster for the tests that run several sweeps (no startup each)."""
    from distributed import LocalCluster

    # As in a full test session, this thread has run a notebook client before the cluster
    # starts: its jupyter_core loop must not leak into the cluster's worker threads.
    ensure_event_loop()
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                      dashboard_address=":0") as cluster:
        yield cluster.scheduler_address


def _grid_spec():
    # 4 good points + 3 deliberately bad ones
    return _tiny_spec(name="grid4", fixed={"Q_diag": PAPER_Q},
                      grid={"R": [0.5, 4.0], "scale": [0.0, 3.0]},
                      points=[{"R": -1.0}, {"Q_diag": [2000, 500, "heavy", 100, 100, 0, 0]},
                              {"scale": "abc"}])


@pytest.mark.xdist_group("sweep-scheduler")  # one cluster for both
def test_local_and_dask_give_identical_summaries_and_bad_points_fail_named(tmp_path, scheduler):
    spec = load_spec(_grid_spec())
    assert len(spec.points) == 7
    local = run_sweep(spec, tmp_path / "local", workers=2, progress=False)
    dask = run_sweep(spec, tmp_path / "dask", scheduler=scheduler, progress=False)
    for report in (local, dask):
        assert (report.total, report.done, report.failed, report.executed) == (7, 4, 3, 7), \
            _failures(spec, report)
    rows_local = collect_summary(spec, local.run_dir)
    rows_dask = collect_summary(spec, dask.run_dir)
    pd.testing.assert_frame_equal(_comparable(rows_local), _comparable(rows_dask))
    assert len(rows_local) == 7
    # the CSV files too, apart from the volatile columns
    pd.testing.assert_frame_equal(_comparable(read_summary(local.summary_path)),
                                  _comparable(read_summary(dask.summary_path)))

    done = rows_local[rows_local.status == "done"].copy()
    done["param.scale"] = done["param.scale"].astype(float)  # "abc" made the column mixed
    assert_allclose(done["result.weighted"], done["param.scale"] * 2800.0 / done["param.R"],
                    rtol=1e-14)
    assert_allclose(done["result.nested.half"], done["param.scale"] * 1400.0 / done["param.R"],
                    rtol=1e-14)
    assert "result.series[0]" not in rows_local  # long lists are not flattened

    failed = {r["error_parameter"]: r for _, r in rows_local[rows_local.status == "failed"]
              .iterrows()}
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


@pytest.mark.xdist_group("sweep-scheduler")  # one cluster for both
def test_rerun_skips_done_points_and_redoes_failed_ones(tmp_path, scheduler):
    counter = tmp_path / "executions.jsonl"
    spec = _tiny_spec(fixed={"counter_path": str(counter)},
                      grid={"R": [1.0, 2.0]},
                      points=[{"R": 3.0, "fail_after_validation": True}])
    first = run_sweep(spec, tmp_path, scheduler=scheduler, progress=False)
    assert (first.done, first.failed, first.executed) == (2, 1, 3), _failures(spec, first)
    # every file of the run folder has a plain new file's mode (0644 under umask 022)
    umask = os.umask(0)
    os.umask(umask)
    modes = {p.name: stat.S_IMODE(p.stat().st_mode) for p in first.run_dir.rglob("*")
             if p.is_file()}
    assert {"spec.json", "summary.csv", "status.json", "results.json",
            "notebook.ipynb"} <= set(modes)
    assert set(modes.values()) == {0o666 & ~umask}
    rows = collect_summary(load_spec(spec), first.run_dir)
    failed_key = rows.key[rows.status == "failed"].item()
    assert len(counter.read_text().splitlines()) == 3
    second = run_sweep(spec, tmp_path, scheduler=scheduler, progress=False)
    assert (second.skipped, second.executed, second.executed_keys) == (2, 1, [failed_key])
    assert len(counter.read_text().splitlines()) == 4  # only the failed point ran again
    status = json.loads((first.run_dir / failed_key / "status.json").read_text())
    assert (status["attempts"], status["error_name"]) == (2, "RuntimeError")
    third = run_sweep(spec, tmp_path, scheduler=scheduler, progress=False, redo_failed=False)
    assert third.executed == 0 and len(counter.read_text().splitlines()) == 4
    # a done point computed by other package sources is redone only when asked to
    done_key = next(k for k in second.executed_keys + first.executed_keys if k != failed_key)
    status_path = first.run_dir / done_key / "status.json"
    status = json.loads(status_path.read_text())
    assert status["package_hash"] == sweep.package_code_hash()
    status_path.write_text(json.dumps(dict(status, package_hash="0" * 16)))
    kept = dict(scheduler=scheduler, progress=False, redo_failed=False)
    assert run_sweep(spec, tmp_path, **kept).executed == 0
    fourth = run_sweep(spec, tmp_path, **kept, redo_stale=True)
    assert fourth.executed_keys == [done_key] and len(counter.read_text().splitlines()) == 5


def test_killed_sweep_resumes_with_only_the_missing_points(tmp_path):
    counter = tmp_path / "executions.jsonl"
    spec_path = tmp_path / "kill.yaml"
    spec_path.write_text(yaml.safe_dump({"notebook": str(REPO / TINY),
                                         "fixed": {"counter_path": str(counter)},
                                         "grid": {"R": [1.0, 2.0, 3.0, 4.0]}}))
    spec = load_spec(spec_path)
    run_dir = tmp_path / "out" / "kill"
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.Popen([sys.executable, "-m", "jibcrane_core.workflow.sweep", str(spec_path),
                             "--workers", "1", "--out", str(tmp_path / "out"), "--no-progress"],
                            cwd=REPO, env=env, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    try:
        while time.monotonic() < deadline:
            if len(list(run_dir.glob("*/status.json"))) >= 2:
                break
            assert proc.poll() is None, "the sweep ended before it could be killed"
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the client, its pool and their kernels
        proc.wait()
    time.sleep(1.5)  # an orphaned kernel notices its dead parent within ~1 s
    done_before = {p.parent.name: p.read_bytes() for p in run_dir.glob("*/status.json")}
    assert 2 <= len(done_before) < 4, "kill came too late to test resuming"
    runs_before = len(counter.read_text().splitlines())

    report = run_sweep(spec_path, tmp_path / "out", workers=2, progress=False)
    missing = {p.key for p in spec.points} - set(done_before)
    assert (report.done, report.skipped) == (4, len(done_before))
    assert set(report.executed_keys) == missing
    assert len(counter.read_text().splitlines()) - runs_before == len(missing)
    for key, content in done_before.items():  # finished points were not touched
        assert (run_dir / key / "status.json").read_bytes() == content
    rows = read_summary(report.summary_path)
    assert_allclose(rows["result.weighted"], 2800.0 / rows["param.R"], rtol=1e-14)


def test_an_infeasible_box_is_blamed_on_the_box_parameters():
    """A point whose Theorem 1 is infeasible fails inside the notebook with LMIInfeasibleError;
    its message names no parameter, so the sweep blames the box bounds the point sets."""
    from jibcrane_core.mathematics.certify import LMIInfeasibleError
    from jibcrane_core.mathematics.theorem1 import robust_lq_gain
    from jibcrane_core.mathematics.model import CraneParameters, UncertaintyBox

    box = {"l_bounds": [0.01, 50.0], "ld_bounds": [-50.0, 50.0], "ldd_bounds": [-500.0, 500.0]}
    with pytest.raises(LMIInfeasibleError) as err:
        robust_lq_gain(CraneParameters(), UncertaintyBox(*box.values()))
    accepted = spec.notebook_parameter_names(
        next((REPO / "notebooks").glob("02_*.ipynb")).read_text())
    assert sweep._blamed_parameters(str(err.value), box, accepted) == (
        "l_bounds,ld_bounds,ldd_bounds")
    assert sweep._blamed_parameters("R must be > 0, got -1.0", {"R": -1.0}, accepted) == "R"


def test_package_hash_covers_every_layer_but_the_sweep_machinery(tmp_path, monkeypatch):
    import shutil

    package = Path(sweep.__file__).resolve().parent.parent
    copy = tmp_path / "jibcrane_core"
    shutil.copytree(package, copy, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(sweep, "__file__", str(copy / "workflow" / "sweep.py"))
    before = sweep.package_code_hash()
    (copy / "workflow" / "sweep.py").write_text("# machinery only\n")
    assert sweep.package_code_hash() == before
    for module in ("mathematics/model.py", "mathematics/simulate/kernel.py", "book/studies.py"):
        with open(copy / module, "a") as f:
            f.write("\n# changed\n")
        changed = sweep.package_code_hash()
        assert changed != before, module
        before = changed
