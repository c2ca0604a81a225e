"""A disturbance observer (DOB) of the lumped trolley force and a Coulomb feed-forward, added to
a state feedback ``u_nom = -K x~`` (eq. 11): their laws (compiled by the simulator) and their
frozen linear loops.

The observer
------------
Adding the two rows of eq. (25) eliminates ``gamma''`` and the ``l'`` terms:

``(m_j - m_p) xi'' = k_t I + d + m_p (l'' - g) gamma``,

where ``d`` is the lumped force on the trolley *in the direction of the motor force*: for the
linear plant ``d = -F_n`` (the friction of eqs. 24, 36, sign as printed), and on the nonlinear
plant or with a current loop it also holds what eq. (25) and the commanded current leave out
(the Lagrange terms, ``k_t (i - I)``). Everything but ``d`` is known: ``I`` is the command, ``xi'``
and ``gamma`` are measured, ``l''`` comes from the hoist. A first-order **momentum observer**
estimates it: with the momentum ``p = M xi'``, ``M = m_j - m_p``,

``d^' = omega (d - d^)``  (``omega`` = ``dob_bandwidth`` [rad/s], ``d^(0) = 0``),

realised without ``xi''`` as ``d^ = eta + omega M xi'``,
``eta' = -omega eta - omega (k_t I + m_p (l'' - g) gamma + omega M xi')``, ``eta(0) = -omega M xi'(0)``
(:func:`observer_rate`, :func:`observer_estimate`). The compensation is

``I = u_nom - d^ / k_t``

(so ``d^ = d`` cancels ``d``), saturated and passed to the current loop like any command.
A constant ``d`` is estimated as ``d^(t) = d (1 - exp(-omega t))``
(:func:`observer_step_response`), whatever the loop does: for eq. (25) the estimation error
``e = d^ - d`` obeys ``e' = -omega e - d'`` exactly, at every ``(l, l', l'')``.

Sampled (``sample_time = T``), the observer reads what every design reads: the sampled,
quantized, noisy ``xi_k``, ``gamma_k`` and the backward difference ``v_k = (xi_k - xi_{k-1}) / T``.
It is the same filter at the sample rate (:func:`sampled_observer_update`):

``d^_k = a d^_{k-1} + (1 - a) [M (xi_k - 2 xi_{k-1} + xi_{k-2}) / T^2
- k_t (I_{k-1} + I_{k-2}) / 2 - m_p (l''_{k-1} - g) gamma_{k-1}]``, ``a = exp(-omega T)``,

``d^_0 = d^_1 = 0``. The second difference of ``xi`` under a held current is exactly the mean of
the last two intervals' accelerations, hence the mean of the two held currents; ``gamma`` and
``l''`` are continuous and enter at the middle sample. A constant ``d`` is then estimated as
``d^_k = d (1 - a^(k-1))`` for ``k >= 1`` (:func:`sampled_step_response`), up to the
``O(T^2)`` of the ``gamma`` term.

Coulomb feed-forward
--------------------
``I = u_nom + f^_c sgn(xi') / k_t`` with one nominal level ``f^_c`` (``coulomb_ff_level`` [N];
eq. (36) has three, unknown to the design) and ``sgn(0) = 0``: the measured velocity (the
backward difference when sampled; while the trolley sticks, none), so it chatters where the
velocity estimate changes sign (:func:`coulomb_feedforward`).

Stability
---------
:func:`frozen_dob_loop_matrix` assembles the frozen linear loop (reduced model of eq. 33
with the integrator, the observer state, optionally the current loop and the viscous part
``f_v`` of eq. (36)); without current loop and viscous friction its eigenvalues are Theorem 1's
and ``-omega`` (the estimation error decouples). The sampled loop with the observer is
:func:`jibcrane_core.mathematics.sampled.sampled_loop_matrices` with ``dob_bandwidth``.
Theorem 1's certificate covers ``x~`` only: the observer's loop is not part of it. (For eq. (25)
with the synthesis' ``m_j, m_p, k_t``, no friction, the continuous law and no current loop, the
loop is Theorem 1's driven by ``e`` with ``e' = -omega e``: a cascade, exponentially stable for
any rope motion in the box if Theorem 1's common Lyapunov function holds there. That is an
argument, not a computed certificate; the current loop, the sampling, the friction (``d``
depends on ``xi'``), the nonlinear plant and an observer with another trolley mass than the
plant's are outside it.)
"""

from __future__ import annotations

import numpy as np

from .checks import check_dob_bandwidth, check_nonnegative, check_positive, check_vector
from .closed_loop import spectral_abscissa
from .model import N_AUG, augmented_state_space

__all__ = ["observer_rate", "observer_estimate", "sampled_observer_update", "coulomb_feedforward",
           "observer_step_response", "sampled_step_response", "frozen_dob_loop_matrix",
           "frozen_dob_spectral_abscissa"]


# ------------------------------------------------------- the laws (compiled by the simulator)

def observer_rate(eta, omega, M, k_t, m_p, g, ldd, gamma, xi_d, current):
    """``eta'`` of the continuous momentum observer (module docstring); plain arithmetic, so
    the simulator compiles this very function."""
    return -omega * eta - omega * (k_t * current + m_p * (ldd - g) * gamma + omega * M * xi_d)


def observer_estimate(eta, omega, M, xi_d):
    """``d^ = eta + omega M xi'`` of the continuous momentum observer [N]."""
    return eta + omega * M * xi_d


def sampled_observer_update(d_prev, a, M, k_t, m_p, g, T, xi, xi_1, xi_2, current_1, current_2,
                            ldd_1, gamma_1):
    """``d^_k`` of the sampled observer (module docstring) from ``d^_{k-1}``, ``a = exp(-omega
    T)``, the samples ``xi_k, xi_{k-1}, xi_{k-2}``, the currents held over the last two
    intervals and ``l''``, ``gamma`` at the middle sample."""
    measured = (M * (xi - 2.0 * xi_1 + xi_2) / (T * T) - 0.5 * k_t * (current_1 + current_2)
                - m_p * (ldd_1 - g) * gamma_1)
    return a * d_prev + (1.0 - a) * measured


def coulomb_feedforward(level, velocity, k_t):
    """``f^_c sgn(velocity) / k_t`` [A], ``sgn(0) = 0``."""
    if velocity > 0.0:
        return level / k_t
    if velocity < 0.0:
        return -level / k_t
    return 0.0


# ------------------------------------------------------------------------- closed forms

def observer_step_response(d, bandwidth, t):
    """``d^(t) = d (1 - exp(-omega t))``: the continuous observer's estimate of a constant ``d``."""
    omega = check_dob_bandwidth("dob_bandwidth", bandwidth)
    return d * (1.0 - np.exp(-omega * np.asarray(t, dtype=float)))


def sampled_step_response(d, bandwidth, sample_time, k):
    """``d^_k = d (1 - a^(k-1))`` for ``k >= 1`` (0 at ``k = 0``), ``a = exp(-omega T)``: the
    sampled observer's estimate of a constant ``d``."""
    omega = check_dob_bandwidth("dob_bandwidth", bandwidth)
    T = check_positive("sample_time", sample_time)
    k = np.asarray(k, dtype=float)
    return np.where(k >= 1, d * (1.0 - np.exp(-omega * T * np.maximum(k - 1.0, 0.0))), 0.0)


# ------------------------------------------------------------------ frozen linear loops

def frozen_dob_loop_matrix(params, K, theta, dob_bandwidth, current_bandwidth=None,
                           viscous_friction=0.0, observer_params=None):
    """Frozen linear loop of ``u_nom = -K x~`` with the momentum observer, ``w' = A_cl w``.

    The reduced model of eq. (33) with its integrator (:func:`~jibcrane_core.mathematics.model.
    augmented_state_space` at ``theta = (l, l', l'')``), ``r = 0``, the command
    ``I = -K x~ - d^ / k_t``, the observer of the module docstring on the exact states, the
    plant force ``k_t i - f_v xi'``.

    Parameters
    ----------
    params : CraneParameters
    K : array_like (5,)
    theta : array_like (3,)
    dob_bandwidth : float
        ``omega`` [rad/s].
    current_bandwidth : float, optional
        First-order current loop ``i' = w_c (I - i)`` between command and motor current
        (the observer uses the command ``I``).
    viscous_friction : float
        ``f_v`` [N s/m] of the plant (the linear part of eq. (36)), 0 for none.
    observer_params : CraneParameters, optional
        The masses, force constant and ``g`` the observer and its compensation assume
        (default ``params``: the simulator's case); another trolley mass or ``k_t`` shows what
        a wrong model costs the frozen loop.

    Returns
    -------
    A_cl : ndarray (6, 6), or (7, 7) with the current loop
        State ``w = [x~ (5) | i (current loop only) | eta]``.
    """
    K = check_vector("K", K, N_AUG)
    omega = check_dob_bandwidth("dob_bandwidth", dob_bandwidth)
    f_v = check_nonnegative("viscous_friction", viscous_friction)
    theta = check_vector("theta", theta, 3)
    A, B, _, _ = augmented_state_space(params, theta)
    B = B[:, 0]
    model = params if observer_params is None else observer_params
    M, k_t, m_p, g = model.trolley_mass, model.k_t, model.m_p, model.g
    loop = current_bandwidth is not None
    n = N_AUG + 1 + loop
    i_eta = n - 1
    # the command I = c . w: -K x~ - (eta + omega M xi') / k_t
    c = np.zeros(n)
    c[:N_AUG] = -K
    c[2] -= omega * M / k_t
    c[i_eta] = -1.0 / k_t
    A_cl = np.zeros((n, n))
    A_cl[:N_AUG, :N_AUG] = A
    A_cl[:N_AUG, 2] -= B * f_v / params.k_t  # friction -f_v xi': the current -f_v xi' / k_t
    if loop:
        w_c = check_positive("current_bandwidth", current_bandwidth)
        A_cl[:N_AUG, N_AUG] += B  # the plant is driven by the motor current i
        A_cl[N_AUG] = w_c * c
        A_cl[N_AUG, N_AUG] -= w_c
    else:
        A_cl[:N_AUG] += np.outer(B, c)
    # eta' = -omega eta - omega (k_t I + m_p (l'' - g) gamma + omega M xi')
    A_cl[i_eta] = -omega * k_t * c
    A_cl[i_eta, i_eta] -= omega
    A_cl[i_eta, 1] -= omega * m_p * (theta[2] - g)
    A_cl[i_eta, 2] -= omega * omega * M
    return A_cl


def frozen_dob_spectral_abscissa(params, K, thetas, dob_bandwidth, current_bandwidth=None,
                                 viscous_friction=0.0, observer_params=None):
    """Largest real part of :func:`frozen_dob_loop_matrix` over the rows of ``thetas`` (or
    the rope lengths ``thetas`` (n,), ``l' = l'' = 0``); ``K`` (5,) or ``l -> K(l)``.

    Returns ``(worst real part [1/s], theta where it is reached)``; the loop is stable at every
    ``theta`` given iff the first is ``< 0``.
    """
    thetas = np.asarray(thetas, dtype=float)
    if thetas.ndim == 1:
        thetas = np.column_stack([thetas, np.zeros_like(thetas), np.zeros_like(thetas)])
    if thetas.ndim != 2 or thetas.shape[1] != 3 or len(thetas) == 0:
        raise ValueError(f"thetas must be rope lengths (n,) or rows (n, 3), got {thetas.shape}")
    gain = K if callable(K) else (lambda l, K=check_vector("K", K, N_AUG): K)
    re = spectral_abscissa(np.stack([frozen_dob_loop_matrix(
        params, gain(float(th[0])), th, dob_bandwidth, current_bandwidth, viscous_friction,
        observer_params) for th in thetas]))
    i = int(np.argmax(re))  # the first theta reaching the largest real part
    return float(re[i]), thetas[i].copy()
