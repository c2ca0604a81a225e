"""Shared fixtures (the default plant, the paper's box and weights) and the two halves of
``make test``.

``make unit`` runs ``-m "not notebook and not slow"``: the package, in-process, in under a
minute on 2 cores. ``make notebook-tests`` runs ``-m "notebook or slow"`` and then nbval:
everything that starts papermill, a Jupyter kernel, a browser or a Dask cluster of
processes, and the few unit tests too slow for the first half. A test file that is wholly
of the second half marks itself (``pytestmark``) or its tests (``@pytest.mark.notebook``);
the tests of other files are listed here by file and function name, and a listed file
that does not exist, or a listed name that its (collected) file does not define, is an
error, so that the list cannot rot.

Two helpers for tests of the chapters (bottom of this file): the session fixture
``run_chapter(stem, *cli, **parameters)`` executes a chapter through papermill once per
session and shares the run (its notebook and JSON) with every test that asks for the same
parameters, also across pytest-xdist workers (``make notebook-tests`` runs on two); and
``validate_chapter(stem, parameters, results_path)`` runs papermill's injected cell and the
chapter's first cells up to its validation cell in this process, without a kernel, for the
checks that bad input is refused before any work (``assert_refused_at_validation`` checks
either kind of run). Such in-process checks belong to ``make unit``.
"""

import ast
import contextlib
import fcntl
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from jibcrane_core.mathematics import lyapunov, simulate, theorem1
from jibcrane_core.mathematics.checks import ERROR_MODEL_CHOICES
from jibcrane_core.mathematics.model import CraneParameters, UncertaintyBox
from jibcrane_core.mathematics.printed import PAPER_K, PAPER_L_BOUNDS, PAPER_Q_DIAG

# file -> test functions that run papermill / jupyter / a process cluster.
# An entry is a test function's name, or a name with its parameters ("test_x[case]").
NOTEBOOK_TESTS = {
    "test_rerun_examples.py": [
        "test_every_papermill_example_runs_as_printed",
        "test_infeasible_box_stops_chapter_2_with_its_certificate",
    ],
    "test_sweep.py": [
        "test_local_and_dask_give_identical_summaries_and_bad_points_fail_named",
        "test_rerun_skips_done_points_and_redoes_failed_ones",
        "test_killed_sweep_resumes_with_only_the_missing_points",
    ],
    "test_plant_fit.py": ["test_study_command_line_is_the_book_module"],  # a subprocess, 3 s
    "test_studies.py": [
        # a 2-process LocalCluster and a killed worker (about 35 s on 2 cores)
        "test_in_process_and_local_cluster_give_identical_frames_and_a_killed_worker_loses_nothing",
    ],
}

# file -> in-process unit tests of several seconds, run in the second half until they are
# made smaller (CPU seconds on the 2-core machine, pytest --durations and process_time).
SLOW_TESTS = {
    "test_scheduled.py": [
        "test_stable_on_dense_grid_and_in_ltv_run",  # 52 s for 3 cases, 90 % the LTV runs
        "test_rate_box_shrinks_the_bound_monotonically",  # 4 s
        # the designs of the two other cases (module fixture, 2.5 s each to synthesise)
        "test_bound_not_above_theorem1_and_not_below_frozen_lqr[other plant]",
        "test_bound_not_above_theorem1_and_not_below_frozen_lqr[other weights]",
        "test_certified_margins_recomputed_from_the_returned_point[other plant]",
        "test_certified_margins_recomputed_from_the_returned_point[other weights]",
    ],
    "test_plots.py": ["test_glue_figure_checks_the_png_it_makes"],  # 4 s
    "test_plant_fit.py": ["test_fit_recovers_hidden_plant"],  # 20 s, 30 syntheses
    "test_reference.py": [
        "test_law_converges_to_true_W_with_persistent_excitation",  # 17 s + 4 s (300 s, 60 s)
    ],
    "test_theorem1.py": [
        "test_ltv_closed_loop_at_box_limits_bounded_and_lyapunov_decreasing",  # 4 s
        "test_frozen_closed_loop_stable_on_dense_grid",  # 2 s, 8000 frozen points
    ],
    "test_studies.py": [
        "test_monte_carlo_draws_are_seeded_within_their_ranges_and_outside_box_reported",  # 2 s
    ],
    # every plant x friction x gain x error model x extra_studies combination: 15 s
    "test_chapter5.py": ["test_every_documented_choice_runs"],
}


# file -> the notebook half's longest tests (over 60 s in its --durations on the 2-core
# machine), started first so that the two pytest-xdist workers finish together.
LONG_TESTS = {
    "test_notebook_parameters.py": [
        "test_every_documented_choice_runs[07_plant_recovery-rerun_search-true]",  # 66 s
        'test_every_documented_choice_runs[06_parameter_sweeps-error_model-"augmented"]',
    ],
    "test_rerun_examples.py": ["test_every_papermill_example_runs_as_printed"],  # 14 runs
    "test_scheduled.py": ["test_chapter8_rerun_writes_every_design_certified_or_reported"],
    # (the two sweep tests of one cluster and the Chromium tests are xdist groups: sent first)
    "test_sweep.py": ["test_killed_sweep_resumes_with_only_the_missing_points"],
}


def _test_functions(path):
    """Names of the module-level test functions defined in the file ``path``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))}


@pytest.hookimpl(tryfirst=True)  # before -m deselects by these marks
def pytest_collection_modifyitems(config, items):
    marks = {"notebook": NOTEBOOK_TESTS, "slow": SLOW_TESTS}
    tables = {**marks, "long": LONG_TESTS}
    for mark, table in tables.items():  # a renamed or removed test file
        gone = sorted(f for f in table if not (Path(__file__).parent / f).is_file())
        if gone:
            raise pytest.UsageError(f"tests/conftest.py: {mark.upper()}_TESTS lists {gone}, "
                                    f"which tests/ does not have")
    for path in sorted({item.path for item in items}):
        defined = None
        for mark, table in tables.items():
            if path.name not in table:
                continue
            defined = _test_functions(path) if defined is None else defined
            missing = sorted(n for n in table[path.name] if n.split("[")[0] not in defined)
            if missing:
                raise pytest.UsageError(f"tests/conftest.py: {mark.upper()}_TESTS lists "
                                        f"{missing}, which tests/{path.name} does not define")
    for item in items:
        names = {item.name, getattr(item, "originalname", item.name)}
        for mark, table in marks.items():
            if names & set(table.get(item.path.name, ())):
                item.add_marker(getattr(pytest.mark, mark))

    def listed_long(item):
        names = {item.name, getattr(item, "originalname", item.name)}
        return bool(names & set(LONG_TESTS.get(item.path.name, ())))

    items.sort(key=lambda item: not listed_long(item))  # stable: the rest keep their order


@pytest.fixture
def params():
    """Default plant parameters (this book's assumption, see book/intro.md)."""
    return CraneParameters()


@pytest.fixture
def box():
    """The uncertainty box of eq. (29)."""
    return UncertaintyBox()


@pytest.fixture
def paper_q_diag():
    """Q of eq. (31), 7 diagonal entries over the descriptor state."""
    return PAPER_Q_DIAG


@pytest.fixture
def rng():
    """A seeded generator so random checks are repeatable."""
    return np.random.default_rng(20261213)


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "notebook: runs chapters through papermill (the notebook half of make test)")


@pytest.fixture
def no_heavy_work(monkeypatch):
    """Make any Theorem 1 synthesis or batch simulation fail loudly: checks must come first."""

    def heavy(*args, **kwargs):
        raise AssertionError("heavy work started before the input was checked")

    monkeypatch.setattr(theorem1, "robust_lq_gain", heavy)
    monkeypatch.setattr(simulate, "simulate_batch", heavy)


@pytest.fixture(scope="session")
def P_results():
    """P of eq. (15) for the paper's K of eq. (32) on the paper's l interval, per error model."""
    return {em: lyapunov.lyapunov_P(CraneParameters(), PAPER_K[:4], PAPER_K[4], PAPER_L_BOUNDS,
                                    error_model=em) for em in ERROR_MODEL_CHOICES}


@pytest.fixture(scope="session")
def P_result(P_results):
    """The 5x5 P of the augmented error model (the tests that use x_m - x~ whole)."""
    return P_results["augmented"]


# ------------------------------------------------------------ chapters, executed once per session

NOTEBOOKS = Path(__file__).resolve().parent.parent / "notebooks"
#: Kernels draw inline (the stored PNGs, the book's figures) whatever the caller's backend is.
KERNEL_ENV = {"MPLBACKEND": "module://matplotlib_inline.backend_inline"}


class ChapterRun:
    """One execution of a chapter: what papermill left, read-only (the run is shared).

    Attributes: ``stem``, ``parameters`` (what was passed, ``results_path`` aside), ``cli``
    (extra papermill arguments, e.g. ``("-p", "designs", "[common]")``), ``returncode``,
    ``stderr``, ``notebook`` (the executed notebook, nbformat), ``results`` (the JSON it wrote
    to ``results_path``, or None), ``results_path`` and ``folder`` (where the run's files are).
    """

    def __init__(self, stem, parameters, cli, returncode, stderr, notebook, results_path):
        self.stem, self.parameters, self.cli = stem, parameters, cli
        self.returncode, self.stderr, self.notebook = returncode, stderr, notebook
        self.results_path, self.folder = results_path, results_path.parent
        self.results = (json.loads(results_path.read_text()) if results_path.exists()
                        else None)

    @property
    def errors(self):
        """``[(cell index, error output)]`` of every code cell that raised."""
        return [(i, o) for i, c in enumerate(self.notebook.cells) if c.cell_type == "code"
                for o in c.get("outputs", []) if o.get("output_type") == "error"]

    def __repr__(self):
        return f"ChapterRun({self.stem!r}, {self.parameters!r}, cli={self.cli!r})"


def validation_cell_index(notebook):
    """Index of the first code cell after papermill's injected cell: the validation cell."""
    injected = next(i for i, c in enumerate(notebook.cells)
                    if "injected-parameters" in c.metadata.get("tags", []))
    return next(i for i in range(injected + 1, len(notebook.cells))
                if notebook.cells[i].cell_type == "code")


def _shared_folder(tmp_path_factory):
    """A folder every pytest-xdist worker of this session sees (the session's own without
    xdist), so that one worker executes a (chapter, parameters) and the others read it."""
    base = tmp_path_factory.getbasetemp()
    if not os.environ.get("PYTEST_XDIST_WORKER"):
        return base / "chapter-runs"
    # the workers' folders are popen-gw0, popen-gw1, ... of one parent; the run's id keeps a
    # later session with the same --basetemp from reading this one's runs
    return base.parent / f"chapter-runs-{os.environ['PYTEST_XDIST_TESTRUNUID']}"


@pytest.fixture(scope="session")
def run_chapter(tmp_path_factory):
    """``run_chapter(stem, *cli, **parameters)``: chapter ``stem`` executed once per session.

    Runs papermill's command line in a subprocess, as a reader would (papermill in-process
    patches asyncio for the rest of the pytest process), from ``notebooks/`` with kernel
    ``python3`` and an inline backend; ``parameters`` go in as YAML (``-y``), ``cli`` are
    further arguments as typed (``"-p", "designs", "[common]"``: the text route), and
    ``results_path`` is set to the run's own folder. A failing chapter is a result, not an
    error: the test reads ``returncode``, ``errors`` and ``stderr``. Every test that asks
    for the same (stem, cli, parameters) gets the same :class:`ChapterRun`, also across
    pytest-xdist workers (the first executes it, the others wait for it and read it), so a
    new test should reuse an execution another test already makes where it can: e.g.::

        def test_chapter5_on_the_linear_plant(run_chapter):
            run = run_chapter("05_friction_simulation", plant="linear", t_final=2.0,
                              extra_studies=False)
            assert run.returncode == 0, run.stderr[-3000:]
            assert run.results["parameters"]["plant"] == "linear"

    Treat the run as read-only: copy what you change.
    """
    import nbformat
    import yaml

    root = _shared_folder(tmp_path_factory)
    root.mkdir(parents=True, exist_ok=True)
    memo = {}

    def run(stem, *cli, **parameters):
        key = json.dumps([stem, list(cli), parameters], sort_keys=True)
        if key in memo:
            return memo[key]
        folder = root / f"{stem}-{hashlib.sha256(key.encode()).hexdigest()[:16]}"
        folder.mkdir(exist_ok=True)
        out, results, done = folder / f"{stem}.ipynb", folder / "results.json", folder / "run.json"
        with open(folder / ".lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)  # another worker running it: wait, then read
            if not done.exists():
                cmd = [sys.executable, "-m", "papermill", str(NOTEBOOKS / f"{stem}.ipynb"),
                       str(out), "--cwd", str(NOTEBOOKS), "-k", "python3", "--no-progress-bar",
                       *(["-y", yaml.safe_dump(parameters)] if parameters else []), *cli,
                       "-p", "results_path", str(results)]
                proc = subprocess.run(cmd, capture_output=True, text=True, timeout=1200,
                                      env=dict(os.environ, **KERNEL_ENV))
                done.write_text(json.dumps({"returncode": proc.returncode,
                                            "stderr": proc.stderr, "key": key}))
            record = json.loads(done.read_text())
        memo[key] = ChapterRun(stem, parameters, cli, record["returncode"], record["stderr"],
                               nbformat.read(out, as_version=4), results)
        return memo[key]

    return run


class ValidationRun:
    """What :func:`validate_chapter` saw: the cells run, the exception, where it was raised."""

    def __init__(self, notebook, error, failing_index, results_path):
        self.notebook, self.error, self.failing_index = notebook, error, failing_index
        self.results_path = results_path
        self.validation_index = validation_cell_index(notebook)


@contextlib.contextmanager
def _shell():
    """A fresh in-process IPython shell (history in memory), the process restored after."""
    from IPython.core.interactiveshell import InteractiveShell
    from traitlets.config import Config

    saved = sys.displayhook, sys.excepthook, sys.modules.get("__main__"), os.getcwd()
    config = Config()
    config.HistoryManager.hist_file = ":memory:"
    config.InteractiveShell.colors = "nocolor"  # the traceback pytest shows, plain
    InteractiveShell.clear_instance()
    shell = InteractiveShell.instance(config=config)
    try:
        yield shell
    finally:
        shell.history_manager.end_session()
        InteractiveShell.clear_instance()
        sys.displayhook, sys.excepthook = saved[0], saved[1]
        if saved[2] is not None:
            sys.modules["__main__"] = saved[2]
        os.chdir(saved[3])


def validate_chapter(stem, parameters, results_path):
    """Start chapter ``stem`` as papermill would, in this process and without a kernel.

    The notebook gets papermill's own injected cell (``parameterize_notebook``, the
    ``-y``/``-p`` values as papermill's CLI resolves them), then its code cells run in order
    in an IPython shell from ``notebooks/`` (the history is what ``chapter_setup`` reads to
    refuse a mistyped name) up to the first that raises, and no further than the validation
    cell (the first code cell after the injected one): if that passes, nothing heavy runs.

    Returns
    -------
    ValidationRun
        ``error`` (the exception, or None), ``failing_index`` (its cell, or None),
        ``validation_index``, ``notebook`` (the parameterized notebook).
    """
    import nbformat
    from papermill.parameterize import parameterize_notebook

    nb = nbformat.read(NOTEBOOKS / f"{stem}.ipynb", as_version=4)
    nb = parameterize_notebook(nb, dict(parameters, results_path=str(results_path)),
                               kernel_name="python3", language="python")
    last = validation_cell_index(nb)
    with _shell() as shell:
        os.chdir(NOTEBOOKS)
        for i, cell in enumerate(nb.cells[:last + 1]):
            if cell.cell_type != "code":
                continue
            result = shell.run_cell(cell.source, store_history=True)
            error = result.error_before_exec or result.error_in_exec
            if error is not None:
                return ValidationRun(nb, error, i, results_path)
    return ValidationRun(nb, None, None, results_path)


def assert_refused_at_validation(run, message, ename="ValueError"):
    """The chapter raised ``ename`` with a message starting ``message``, in its validation
    cell (the first code cell after papermill's), and wrote no results: nothing heavy ran.

    ``run`` is a :class:`ChapterRun` (papermill, a kernel) or a :class:`ValidationRun`
    (in process); ``message`` may be a callable that checks the message itself.
    """
    if isinstance(run, ChapterRun):
        assert run.returncode != 0, f"papermill ran {run.stem} with {run.parameters} {run.cli}"
        assert len(run.errors) == 1, run.errors
        index, error = run.errors[0]
        name, text = error["ename"], error["evalue"]
        expected_index = validation_cell_index(run.notebook)
    else:
        assert run.error is not None, "the validation cell accepted a bad parameter"
        index, name, text = run.failing_index, type(run.error).__name__, str(run.error)
        expected_index = run.validation_index
    assert name == ename, (name, text)
    if callable(message):
        message(text)
    else:
        assert text.startswith(message), text
    assert index == expected_index, (index, expected_index)
    assert not Path(run.results_path).exists()
