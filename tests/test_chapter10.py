"""Chapter 10 (the two-mass benchmark) under papermill: its JSON at a non-default box, and a
bad parameter refused by the validation cell, naming it, before any work."""

import json
import os
import subprocess
import sys
from pathlib import Path

import control
import numpy as np
import pytest

pytestmark = pytest.mark.notebook

NOTEBOOKS = Path(__file__).resolve().parent.parent / "notebooks"
STEM = "10_two_mass_benchmark"


def _papermill(tmp_path, *args):
    out, results = tmp_path / f"{STEM}.ipynb", tmp_path / f"{STEM}.json"
    env = dict(os.environ, MPLBACKEND="module://matplotlib_inline.backend_inline")
    cmd = [sys.executable, "-m", "papermill", str(NOTEBOOKS / f"{STEM}.ipynb"), str(out),
           "--cwd", str(NOTEBOOKS), "-k", "python3", "--no-progress-bar", *args,
           "-p", "results_path", str(results)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env), results


def test_degenerate_box_writes_the_riccati_lqr_of_the_benchmark(tmp_path):
    # k fixed at 1.5, m_1 = 2: Theorem 1 at one vertex is the LQR (control.lqr, by hand)
    proc, results = _papermill(tmp_path, "-p", "k_bounds", "[1.5, 1.5]", "-p", "m_1", "2.0",
                               "-p", "k_grid_points", "3")
    assert proc.returncode == 0, proc.stderr[-2000:]
    data = json.loads(results.read_text())
    assert {"K", "cost_bound", "lqr_cost_range", "actual_cost_range",
            "stable_on_grid"} <= set(data)
    k, m_1 = 1.5, 2.0
    A = np.array([[0, 0, 1, 0, 0], [0, 0, 0, 1, 0], [-k / m_1, k / m_1, 0, 0, 0],
                  [k, -k, 0, 0, 0], [0, -1, 0, 0, 0]], dtype=float)
    K, P, _ = control.lqr(A, [[0], [0], [1 / m_1], [0], [0]], np.eye(5), 1.0)
    K = np.ravel(K)
    assert np.abs(np.array(data["K"]) - K).max() <= 3e-4 * np.abs(K).max()
    assert data["cost_bound"] == pytest.approx(np.trace(P), rel=2e-4)
    assert data["lqr_cost_range"] == pytest.approx([np.trace(P)] * 2, rel=1e-9)
    assert data["stable_on_grid"] is True and data["n_vertices"] == 1


def test_bad_stiffness_box_is_refused_naming_it(tmp_path):
    proc, results = _papermill(tmp_path, "-p", "k_bounds", "[0.0, 2.0]")
    assert proc.returncode != 0 and not results.exists()
    assert "k_bounds lower bound must be > 0" in proc.stderr + proc.stdout
