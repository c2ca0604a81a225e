"""Frozen closed loops of an affine descriptor system under ``u = -K x~``, over its box.

What a gain of Theorem 1 (:func:`jibcrane_core.mathematics.theorem1.robust_lq_gain`) is
checked by beyond the vertices, for any
:class:`~jibcrane_core.mathematics.descriptor.AffineDescriptorSystem`: at every point of a
grid of the box, the Riccati optimum (:func:`jibcrane_core.mathematics.lq.frozen_lqr`),
the gain's actual LQ cost (:func:`jibcrane_core.mathematics.closed_loop.frozen_lq_cost`)
and its closed-loop spectral abscissa; and the step response of the loop with integrator
at a frozen ``delta``. The crane's counterparts are in
:mod:`jibcrane_core.mathematics.closed_loop`.
"""

from __future__ import annotations

import itertools

import numpy as np
import scipy.linalg

from .checks import check_count, check_positive, check_vector
from .closed_loop import frozen_lq_cost, spectral_abscissa
from .descriptor import AffineDescriptorSystem
from .lq import frozen_lqr

__all__ = ["box_grid", "frozen_grid", "step_response"]


def _system(system):
    if not isinstance(system, AffineDescriptorSystem):
        raise ValueError(f"system must be an AffineDescriptorSystem, got {type(system).__name__}")
    return system


def box_grid(system, n_points):
    """A tensor grid of ``n_points`` per non-degenerate axis of the box, ``(N, k)``."""
    n_points = check_count("n_points", n_points, minimum=2)
    axes = [np.linspace(lo, hi, n_points) if hi > lo else np.array([lo])
            for lo, hi in _system(system).bounds]
    rows = list(itertools.product(*axes))
    return np.array(rows, dtype=float).reshape(len(rows), system.k)


def frozen_grid(system, K, Q_diag, R, n_points=61):
    """The gain ``K`` and the Riccati optimum at every point of a grid of the box.

    Parameters
    ----------
    system : AffineDescriptorSystem
    K : (n + 1,) array_like
        ``u = -K x~``, ``x~ = [x, z]``.
    Q_diag, R : weights of eq. (4) (:func:`jibcrane_core.mathematics.lq.validate_weights`).
    n_points : int >= 2
        Points per non-degenerate axis (:func:`box_grid`).

    Returns
    -------
    dict of ndarray
        ``delta`` (N, k); ``lqr_cost`` (``trace P`` of the Riccati solution: the best cost
        any gain reaches there, ``x~(0) ~ N(0, I)``); ``actual_cost`` (``K``'s cost, ``inf``
        when the loop is not stable); ``spectral_abscissa`` of ``A - B K``; ``stable``.
    """
    K = check_vector("K", np.ravel(K), _system(system).n + 1)
    deltas = box_grid(system, n_points)
    lqr, actual, abscissa = [], [], []
    for d in deltas:
        lqr.append(float(np.trace(frozen_lqr(system, d, Q_diag, R)[1])))
        actual.append(frozen_lq_cost(system, d, K, Q_diag, R))
        A, B, _, _ = system.augmented(d)
        abscissa.append(spectral_abscissa(A - B @ K[None, :]))
    abscissa = np.array(abscissa)
    return {"delta": deltas, "lqr_cost": np.array(lqr), "actual_cost": np.array(actual),
            "spectral_abscissa": abscissa, "stable": abscissa < 0}


def step_response(system, K, delta, t_final, n_points=601):
    """Output ``y(t)`` of the frozen loop for a unit step of ``r`` from rest, exactly sampled.

    ``x~' = (A - B K) x~ + B_r r`` (:meth:`AffineDescriptorSystem.augmented` at ``delta``),
    integrated by the matrix exponential of the loop over each sample step.

    Returns
    -------
    t, y : (n_points,) ndarray
    """
    K = check_vector("K", np.ravel(K), _system(system).n + 1)
    delta = check_vector("delta", np.ravel(delta), system.k)
    t_final = check_positive("t_final", t_final)
    n_points = check_count("n_points", n_points, minimum=2)
    A, B, B_r, C = system.augmented(delta)
    m = A.shape[0]
    t = np.linspace(0.0, t_final, n_points)
    M = np.zeros((m + 1, m + 1))
    M[:m, :m], M[:m, m] = A - B @ K[None, :], B_r[:, 0]
    step = scipy.linalg.expm(M * (t[1] - t[0]))
    x = np.zeros((n_points, m + 1))
    x[0, m] = 1.0  # the step's level rides along as a constant state
    for i in range(1, n_points):
        x[i] = step @ x[i - 1]
    return t, x[:, :m] @ C[0]
