"""Frozen-loop LQ of a redundant descriptor form: the weights of eq. (4) checked, reduced to
the state space with integrator (the algebraic variables eliminated), and the Riccati LQR at
a frozen parameter -- the oracle of Theorem 1 at a single point.

Every function takes the plant as an
:class:`~jibcrane_core.mathematics.descriptor.AffineDescriptorSystem` (its ``delta``) or,
for the crane, as :class:`~jibcrane_core.mathematics.model.CraneParameters` (its
``theta = (l, l', l'')``, the form of :func:`~jibcrane_core.mathematics.model.crane_system`,
eq. (28), where ``Q_diag`` defaults to eq. (31)).

The closed-loop checks of a gain (poles, frozen LQ cost, LTV response) are in
:mod:`jibcrane_core.mathematics.closed_loop`.
"""

from __future__ import annotations

import functools

import numpy as np
import scipy.linalg

from .checks import check_positive, check_vector
from .descriptor import AffineDescriptorSystem, RedundantDescriptorForm, \
    redundant_descriptor_form
from .model import N_AUG, N_DESC, check_theta, crane_system
from .printed import PAPER_Q_DIAG

__all__ = ["validate_weights", "descriptor_form_of", "reduced_lq_weights", "frozen_lqr"]


@functools.lru_cache(maxsize=32)
def _crane_form(params):
    return redundant_descriptor_form(crane_system(params))


def descriptor_form_of(plant):
    """The :class:`RedundantDescriptorForm` of ``plant`` (a system, a form, or the crane's
    ``CraneParameters``: eq. (28))."""
    if isinstance(plant, RedundantDescriptorForm):
        return plant
    if isinstance(plant, AffineDescriptorSystem):
        return redundant_descriptor_form(plant)
    return _crane_form(plant)


def validate_weights(Q_diag, R, form=None):
    """Check the LQ weights of eq. (4); return ``(Q_diag over x~_d as an array, R as float)``.

    ``form`` None: the crane's 7 weights of eq. (31). Else ``Q_diag`` has one weight per
    state of the form's ``x~_d``, or one per differential state ``[x, z]`` (the algebraic
    variables then get weight 0).
    """
    n_desc, n_aug = (N_DESC, N_AUG) if form is None else (form.n_desc, form.n_aug)
    if form is not None and np.ndim(Q_diag) == 1 and len(Q_diag) == n_aug:
        Q_diag = np.r_[np.asarray(Q_diag, dtype=float), np.zeros(n_desc - n_aug)]
    q = check_vector("Q_diag", Q_diag, n_desc, nonnegative=True)
    r = check_positive("R", R)
    if not np.any(q[:n_aug] > 0):
        raise ValueError(f"Q_diag must weight at least one of the first {n_aug} states "
                         "(all are 0)")
    return q, r


def _point(plant, form, theta):
    """``theta`` checked: the crane's ``(l, l', l'')`` rule, else ``k`` finite numbers."""
    if not isinstance(plant, (AffineDescriptorSystem, RedundantDescriptorForm)):
        return np.array(check_theta(theta))
    return check_vector("delta", np.ravel(theta), form.system.k)


def reduced_lq_weights(plant, theta, Q_diag=None, R=1.0):
    """Reduced LQ weights equivalent to the descriptor ``Q``, ``R`` at ``theta``, eq. (4).

    Eliminating the algebraic variables ``a = F x~ + G u`` (:meth:`eliminate`) from
    ``x~_d^T Q x~_d + R u^2`` gives
    ``x~^T (Q1 + F^T Q2 F) x~ + 2 x~^T F^T Q2 G u + u^T (R + G^T Q2 G) u``.

    Returns
    -------
    A, B, Qr, Rr, Nr : ndarray
        For ``control.lqr(A, B, Qr, Rr, Nr)``; ``A``, ``B`` of the plant with the
        integrator (``AffineDescriptorSystem.augmented``).
    """
    form = descriptor_form_of(plant)
    Q_diag = PAPER_Q_DIAG if Q_diag is None and not isinstance(
        plant, (AffineDescriptorSystem, RedundantDescriptorForm)) else Q_diag
    if Q_diag is None:
        raise ValueError("Q_diag is required for a descriptor system (no default weights)")
    q, r = validate_weights(Q_diag, R, form)
    delta = _point(plant, form, theta)
    F, G = form.eliminate(delta)
    m = form.n_aug
    Q1, Q2 = np.diag(q[:m]), np.diag(q[m:])
    A, B, _, _ = form.system.augmented(delta)
    return A, B, Q1 + F.T @ Q2 @ F, np.array([[r]]) + G.T @ Q2 @ G, F.T @ Q2 @ G


def frozen_lqr(plant, theta, Q_diag=None, R=1.0):
    """Riccati LQR of the reduced model at a frozen ``theta`` (the oracle of Theorem 1).

    Solves the continuous algebraic Riccati equation with cross term (scipy).

    Parameters
    ----------
    plant : AffineDescriptorSystem or CraneParameters
    theta : array_like
        ``delta`` (k,), or the crane's ``(l, l', l'')``.
    Q_diag, R : weights of eq. (4) (:func:`validate_weights`); the crane's default eq. (31).

    Returns
    -------
    K : (n + 1,) ndarray
        ``u = -K x~``.
    P : (n + 1, n + 1) ndarray
        Riccati solution; the optimal cost is ``x~(0)^T P x~(0)``.
    """
    A, B, Qr, Rr, Nr = reduced_lq_weights(plant, theta, Q_diag, R)
    P = scipy.linalg.solve_continuous_are(A, B, Qr, Rr, s=Nr)
    K = np.linalg.solve(Rr, B.T @ P + Nr.T)
    return K.reshape(-1), 0.5 * (P + P.T)
