"""Notebooks driven through papermill: bad parameters stop at the validation cell.

nbval (make nbval) re-executes every notebook with its defaults; these tests check the
other half of the contract: a bad value passed as a papermill parameter is rejected by the
core with an error naming the parameter, in the cell right after the parameters cell,
i.e. before any heavy work. Every case runs in process (papermill's injected cell and the
chapter's first cells in an IPython shell, no kernel); one also runs through papermill.
"""

import pytest

from .conftest import NOTEBOOKS, assert_refused_at_validation, validate_chapter

# notebook stem -> list of (parameter overrides, expected start of the error message)
BAD_PARAMETERS = {
    "01_descriptor_model": [
        ({"m_p": -1.0}, "m_p must be > 0"),
        ({"m_j": 1.0, "m_p": 1.0}, "m_j must be > m_p"),
        ({"l_bounds": [0.7, 0.1]}, "l_bounds is reversed"),
    ],
    "02_robust_lq_synthesis": [
        ({"Q_diag": [1, 2, 3]}, "Q_diag must have exactly 7 values"),
        ({"R": -1.0}, "R must be > 0"),
    ],
    "03_reference_model_and_P": [
        ({"gamma_s": 0.0}, "gamma_s must be > 0"),
        ({"gain": "lqr"}, "gain must be one of"),
        ({"gain": [1, 2, 3]}, "gain must have exactly 5 values"),
        ({"error_model": "4-state"}, "error_model must be one of"),
    ],
    "04_theorem2_vertex_stability": [
        ({"sigma": -1e-5}, "sigma must be >= 0"),
        ({"phi1_bounds": [1.1, -1.1]}, "phi1_bounds is reversed"),
        # eq. (32)'s K with every sign flipped: the frozen loop is unstable
        ({"gain": [-0.1127, -0.2957, -0.1228, -0.1327, 0.0236]}, "gain: K="),
    ],
    "05_friction_simulation": [
        ({"plant": "nonlinar"}, "plant must be one of"),
        ({"t_final": -1.0}, "t_final must be > 0"),
        ({"gain": [1, 2, 3]}, "gain must have exactly 5 values"),
        ({"gain": [-0.1127, -0.2957, -0.1228, -0.1327, 0.0236]}, "gain: K="),
        ({"extra_studies": "no"}, "extra_studies must be True or False"),
    ],
    "06_parameter_sweeps": [
        ({"mc_draws": 0}, "mc_draws must be an integer >= 2"),
        ({"hoist_l_start": 0.05}, "hoist_l_start, hoist_l_end: rope profile leaves"),
    ],
    "07_plant_recovery": [
        ({"Q_diag": [1, 2, 3, 4, 5, 6, "x"]}, "Q_diag[6] must be a real number"),
    ],
    "10_two_mass_benchmark": [
        ({"k_bounds": [2.0, 0.5]}, "k_bounds is reversed"),
        ({"k_bounds": [-1.0, 2.0]}, "k_bounds lower bound must be > 0"),
        ({"m_1": 0.0}, "m_1 must be > 0"),
        ({"k_grid_points": 1}, "k_grid_points must be an integer >= 2"),
    ],
}

CASES = [(stem, params, message) for stem, cases in BAD_PARAMETERS.items()
         for params, message in cases if (NOTEBOOKS / f"{stem}.ipynb").exists()]
#: The case also run through papermill's command line and a kernel (one per kind of refusal;
#: tests/test_notebook_parameters.py runs the mistyped name).
THROUGH_PAPERMILL = ("01_descriptor_model", {"m_p": -1.0}, "m_p must be > 0")


@pytest.mark.parametrize("stem, params, message", CASES,
                         ids=[f"{s}-{'-'.join(p)}" for s, p, _ in CASES])
def test_bad_parameter_is_rejected_in_the_validation_cell(tmp_path, stem, params, message):
    """In process (the cells papermill would run first, tests/conftest.py validate_chapter):
    the validation cell raises ValueError naming the parameter, nothing after it runs."""
    run = validate_chapter(stem, params, tmp_path / "results.json")
    assert_refused_at_validation(run, message)


@pytest.mark.notebook
def test_bad_papermill_parameter_is_rejected_before_any_work(run_chapter):
    """The same refusal through papermill's command line and a kernel: the notebook holds one
    error, in the first code cell after papermill's injected one, and no results."""
    stem, params, message = THROUGH_PAPERMILL
    assert_refused_at_validation(run_chapter(stem, **params), message)


def test_no_visible_code_cell_holds_plumbing():
    """Imports, validation, checks and result writing are folded or removed from the page
    (tags hide-input, remove-input, remove-cell); the checks still run."""
    import json
    import re

    hidden = {"hide-input", "remove-input", "remove-cell"}
    offenders = []
    for path in sorted(NOTEBOOKS.glob("[0-9][0-9]_*.ipynb")):
        for i, cell in enumerate(json.loads(path.read_text())["cells"]):
            if cell["cell_type"] != "code" or hidden & set(cell["metadata"].get("tags", [])):
                continue
            source = "".join(cell["source"])
            for word in ("validate_parameters", "write_results", "import", "assert"):
                if re.search(rf"(^|\W){word}\W", source):
                    offenders.append(f"{path.name} cell {i}: {word}")
    assert not offenders, offenders
