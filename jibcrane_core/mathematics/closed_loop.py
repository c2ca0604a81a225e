"""Frozen and time-varying closed loops of a state feedback ``u = -K x~``: poles, LQ cost,
the rope profile at the limits of the box (29), and the linear time-varying response.

:func:`frozen_lq_cost` and :func:`ltv_lq_cost` are the actual LQ cost of a gain (what the
bound of Theorem 1 bounds), at a frozen ``theta`` and along the rope sweep.

These check a gain of Theorem 1 (:mod:`jibcrane_core.mathematics.theorem1`) beyond the vertices of the box.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from scipy.integrate import solve_ivp

from .model import N_AUG, augmented_state_space
from .checks import check_positive, check_vector
from .lq import reduced_lq_weights
from .printed import PAPER_Q_DIAG

__all__ = ["closed_loop_matrix", "closed_loop_poles", "spectral_abscissa", "check_hurwitz",
           "frozen_loop_is_hurwitz", "frozen_loops_are_hurwitz", "frozen_poles_on_grid",
           "check_frozen_stable",
           "frozen_lq_cost",
           "rope_sweep_profile", "ltv_closed_loop_response", "ltv_lq_cost",
           "LTV_INITIAL_STATE"]

#: Initial state (xi [m], gamma [rad], xi', gamma', z) of the time-varying runs of chapters 2 and 8.
LTV_INITIAL_STATE = (0.1, 0.05, 0.0, 0.0, 0.0)


def _gains(K, n=None):
    """``K`` (5,) checked as :func:`~jibcrane_core.mathematics.checks.check_vector` does, or
    rows ``K`` (n, 5) checked at once (every entry finite; the message names ``K[i, j]``)."""
    if not (isinstance(K, np.ndarray) and K.ndim == 2):
        return check_vector("K", K, N_AUG)
    K = K.astype(float, copy=False)
    if K.shape[1] != N_AUG or (n is not None and K.shape[0] != n):
        raise ValueError(f"K must have shape ({N_AUG},) or ({n if n is not None else 'N'}, "
                         f"{N_AUG}) (one gain per theta), got {K.shape}")
    finite = np.isfinite(K)
    if not finite.all():
        i, j = np.argwhere(~finite)[0]
        raise ValueError(f"K[{i}, {j}] must be finite, got {float(K[i, j])!r}")
    return K


def closed_loop_matrix(params, theta, K):
    """Frozen closed loop ``A(theta) - B(theta) K`` of the reduced 5-state model.

    ``theta`` (3,) and ``K`` (5,) give one (5, 5) matrix; rows ``theta`` (N, 3) give the
    N matrices stacked, (N, 5, 5), with one gain ``K`` (5,) for all or one per row (N, 5).
    """
    theta = np.asarray(theta, dtype=float)
    K = _gains(K, theta.shape[0] if theta.ndim == 2 else None)
    if K.ndim == 2 and theta.ndim != 2:
        raise ValueError(f"K of shape {K.shape} needs rows theta (N, 3), got shape {theta.shape}")
    A, B, _, _ = augmented_state_space(params, theta)
    return A - B @ K[..., None, :]


def closed_loop_poles(params, thetas, K):
    """Eigenvalues of the frozen closed loop at each row of ``thetas``; shape ``(N, 5)``."""
    thetas = np.atleast_2d(np.asarray(thetas, dtype=float))
    return np.linalg.eigvals(closed_loop_matrix(params, thetas, K))


def spectral_abscissa(A):
    """Largest real part of the eigenvalues of ``A``; ``A`` is Hurwitz iff it is ``< 0``.

    Vectorised over leading axes: ``A`` of shape ``(..., n, n)`` gives shape ``(...)``.
    """
    return np.linalg.eigvals(np.asarray(A, dtype=float)).real.max(axis=-1)


def check_hurwitz(A, message):
    """Return the spectral abscissae of the matrices ``A`` if all are Hurwitz, else raise.

    The one test of matrices given (``A`` of shape ``(n, n)`` or ``(N, n, n)``): every
    largest real part must be ``< 0``. ``message(i, worst)`` words the ``ValueError`` for the
    first matrix ``i`` that fails, ``worst`` its largest real part.
    """
    worst = np.atleast_1d(spectral_abscissa(A))
    bad = np.flatnonzero(~(worst < 0))
    if bad.size:
        raise ValueError(message(int(bad[0]), float(worst[bad[0]])))
    return worst


def frozen_loops_are_hurwitz(params, K, l_values):
    """:func:`frozen_loop_is_hurwitz` of several gains, each on its own rope lengths, at once.

    One stack of frozen closed loops (:func:`closed_loop_matrix` at ``theta = (l, 0, 0)``)
    and one eigenvalue call for all of them.

    Parameters
    ----------
    params : CraneParameters
    K : array_like (5,), (M, 5) or callable
        One gain for every set of lengths, one gain per set, or a gain scheduled on the rope
        length ``l -> K(l)`` (5,).
    l_values : array_like (M, n)
        ``M`` sets of ``n >= 1`` rope lengths [m].

    Returns
    -------
    stable : (M,) bool ndarray
    worst_real_part : (M,) ndarray
        The largest real part over each set's lengths [1/s].
    l_worst : (M,) ndarray
        The first length of each set at which it is reached [m].
    """
    gain = K if callable(K) else None
    K = None if gain else _gains(K)
    l_values = np.asarray(l_values, dtype=float)
    if l_values.ndim != 2 or l_values.size == 0:
        raise ValueError(f"l_values must be sets of rope lengths (M, n) with M, n >= 1, got "
                         f"shape {l_values.shape}")
    m, n = l_values.shape
    if K is not None and K.ndim == 2 and K.shape[0] != m:
        raise ValueError(f"K must have one gain per set of lengths ({m}), got {K.shape[0]}")
    flat = l_values.ravel()
    thetas = np.zeros((flat.size, 3))
    thetas[:, 0] = flat
    if gain:
        gains = np.stack([gain(l) for l in flat])
    else:
        gains = K if K.ndim == 1 else np.repeat(K, n, axis=0)
    re = spectral_abscissa(closed_loop_matrix(params, thetas, gains)).reshape(m, n)
    i = np.argmax(re, axis=1)  # the first length reaching the largest real part
    worst = re[np.arange(m), i]
    return worst < 0.0, worst, l_values[np.arange(m), i]


def frozen_poles_on_grid(params, K, thetas):
    """Poles of the frozen closed loops ``A(theta) - B(theta) K(l)`` at every point of a grid, at once.

    The stacked form of a loop of :func:`closed_loop_poles` over the rows of ``thetas``: the
    gain is evaluated once per distinct rope length of the grid (a box grid repeats each
    ``l`` for every ``(l', l'')``), then one stack of closed loops (:func:`closed_loop_matrix`)
    and one eigenvalue call.

    Parameters
    ----------
    params : CraneParameters
    K : array_like (5,) or callable
        ``u = -K x~``, or a gain scheduled on the rope length ``l -> K(l)`` (5,).
    thetas : array_like (N, 3)
        Frozen points ``(l, l', l'')`` (e.g. :meth:`UncertaintyBox.grid`).

    Returns
    -------
    poles : (N, 5) complex ndarray
        The eigenvalues at each point (in :func:`numpy.linalg.eigvals` order).
    stable : bool
        Every real part ``< 0`` at every point.
    """
    thetas = np.asarray(thetas, dtype=float)
    if thetas.ndim != 2 or thetas.shape[1] != 3 or thetas.shape[0] == 0:
        raise ValueError(f"thetas must be frozen points (N, 3) with N >= 1, got shape "
                         f"{thetas.shape}")
    if callable(K):
        lengths, where = np.unique(thetas[:, 0], return_inverse=True)
        gains = np.stack([check_vector("K(l)", K(l), N_AUG) for l in lengths])[where.ravel()]
    else:
        gains = np.broadcast_to(check_vector("K", K, N_AUG), (thetas.shape[0], N_AUG)).copy()
    poles = np.linalg.eigvals(closed_loop_matrix(params, thetas, gains))
    return poles, bool(np.all(poles.real < 0.0))


def frozen_loop_is_hurwitz(params, K, l_values):
    """Whether the frozen closed loop ``A(l) - B(l) K(l)`` is Hurwitz at every rope length given.

    The reduced 5-state model (:func:`closed_loop_matrix`) at ``theta = (l, 0, 0)`` for each
    ``l`` of ``l_values``: a necessary condition for the time-varying loop (frozen ``l``).

    Parameters
    ----------
    params : CraneParameters
    K : array_like (5,) or callable
        ``u = -K x~``, or a gain scheduled on the rope length ``l -> K(l)`` (5,) (e.g. a
        :class:`~jibcrane_core.mathematics.simulate.GainSchedule`).
    l_values : array_like
        Rope lengths [m] (at least one).

    Returns
    -------
    stable : bool
        Largest real part ``< 0`` at every length.
    worst_real_part : float
        The largest real part over all lengths [1/s].
    l_worst : float
        The first length at which it is reached [m].
    """
    K = K if callable(K) else check_vector("K", K, N_AUG)
    l_values = np.atleast_1d(np.asarray(l_values, dtype=float))
    if l_values.size == 0:
        raise ValueError("l_values must hold at least one rope length")
    stable, worst, l_worst = frozen_loops_are_hurwitz(params, K, l_values.reshape(1, -1))
    return bool(stable[0]), float(worst[0]), float(l_worst[0])


def check_frozen_stable(name, params, K, l_values):
    """Return the worst real part if :func:`frozen_loop_is_hurwitz`, else raise ``ValueError``.

    The message starts with ``name`` (the parameter that chose the gain) and gives the gain,
    the rope length and the largest real part.
    """
    stable, worst, l_worst = frozen_loop_is_hurwitz(params, K, l_values)
    if not stable:
        shown = "K(l)" if callable(K) else f"K={np.round(np.asarray(K, dtype=float), 6).tolist()}"
        raise ValueError(f"{name}: {shown} does not stabilise the frozen closed loop at "
                         f"l={l_worst:.4g} m (largest real part {worst:.4g} 1/s)")
    return worst


def frozen_lq_cost(params, theta, K, Q_diag=None, R=1.0):
    """LQ cost ``trace P`` of the frozen closed loop (``x~(0) ~ N(0, I)``), eq. (4).

    Solves ``A_cl^T P + P A_cl + Q_K = 0`` with the reduced weights of
    :func:`jibcrane_core.mathematics.lq.reduced_lq_weights` and ``u = -K x~``; ``inf`` if ``A_cl`` is
    not Hurwitz. ``Q_diag`` defaults to eq. (31). ``params`` may also be an
    :class:`~jibcrane_core.mathematics.descriptor.AffineDescriptorSystem` (``theta`` its
    ``delta``, ``Q_diag`` required).
    """
    A, B, Qr, Rr, Nr = reduced_lq_weights(params, theta, Q_diag, R)
    K = check_vector("K", K, B.shape[0])
    A_cl = A - B @ K[None, :]
    if spectral_abscissa(A_cl) >= 0:
        return float("inf")
    Kc = K[None, :]
    Q_K = Qr - Nr @ Kc - Kc.T @ Nr.T + Kc.T @ Rr @ Kc
    return float(np.trace(scipy.linalg.solve_continuous_lyapunov(A_cl.T, -Q_K)))


def rope_sweep_profile(box, t):
    """Rope length ``(l, l', l'')`` that sweeps the box at its limits (bang-bang ``l''``).

    Starting at rest at ``l_min``: ``l'' = +ldd_max`` until ``l' = ld_max``, cruise, then
    ``l'' = -ldd_max`` to stop exactly at ``l_max``, and back; repeated. Uses
    ``ld_max = min(|ld_bounds|)``, ``ldd_max = min(|ldd_bounds|)`` so it stays in the box.

    Returns
    -------
    l, ld, ldd : ndarray
        Same shape as ``t``.
    """
    t = np.asarray(t, dtype=float)
    l_lo, l_hi = box.l_bounds
    v = min(abs(box.ld_bounds[0]), abs(box.ld_bounds[1]))
    a = min(abs(box.ldd_bounds[0]), abs(box.ldd_bounds[1]))
    L = l_hi - l_lo
    if L == 0 or v == 0 or a == 0:
        return np.full_like(t, l_lo), np.zeros_like(t), np.zeros_like(t)
    v = min(v, np.sqrt(a * L))  # triangular profile when the range is too short to cruise
    ta = v / a
    tc = (L - v * ta) / v
    half = 2 * ta + tc
    tau = np.mod(t, 2 * half)
    back = tau >= half
    s = np.where(back, tau - half, tau)
    pos = np.where(s < ta, 0.5 * a * s**2,
                   np.where(s < ta + tc, 0.5 * a * ta**2 + v * (s - ta),
                            L - 0.5 * a * np.maximum(half - s, 0.0) ** 2))
    vel = np.where(s < ta, a * s, np.where(s < ta + tc, v, a * np.maximum(half - s, 0.0)))
    acc = np.where(s < ta, a, np.where(s < ta + tc, 0.0, -a))
    sign = np.where(back, -1.0, 1.0)
    l = np.where(back, l_hi - pos, l_lo + pos)
    return l, sign * vel, sign * acc


def _sweep_pieces(box, t_final):
    """``(a, b, l'')`` of the pieces of :func:`rope_sweep_profile` on ``[0, t_final]``.

    ``l''`` is constant on each piece (the breakpoints are where it switches).
    """
    probe = np.linspace(0.0, t_final, 200_001)
    acc = rope_sweep_profile(box, probe)[2]
    switch = probe[1:][np.diff(acc) != 0]
    edges = np.unique(np.concatenate([[0.0], switch, [t_final]]))
    return [(a, b, float(rope_sweep_profile(box, 0.5 * (a + b))[2]))
            for a, b in zip(edges[:-1], edges[1:])]


def ltv_closed_loop_response(params, K, box, x0, t_final, n_out=2000):
    """Linear time-varying closed loop ``x~' = (A(theta(t)) - B(theta(t)) K) x~``, r = 0.

    ``theta(t)`` from :func:`rope_sweep_profile`; integrated piecewise (``l''`` constant on
    each piece) with scipy's Radau method (the closed loop has a pole near -1e3).
    ``K`` may be a callable ``l -> (5,)`` (a gain scheduled on the rope length).

    Returns
    -------
    t : (n_out,) ndarray
    x : (n_out, 5) ndarray
    """
    gain = K if callable(K) else None
    K = None if gain else check_vector("K", K, N_AUG)
    x0 = check_vector("x0", x0, N_AUG)
    t_final = check_positive("t_final", t_final)
    t_out = np.linspace(0.0, t_final, n_out)
    xs = np.empty((n_out, N_AUG))
    x = x0
    for a, b, ldd_piece in _sweep_pieces(box, t_final):

        def rhs_piece(t, x, ldd_piece=ldd_piece):
            l, ld, _ = (float(c) for c in rope_sweep_profile(box, t))
            return closed_loop_matrix(params, (l, ld, ldd_piece),
                                      gain(l) if gain else K) @ x

        sol = solve_ivp(rhs_piece, (a, b), x, method="Radau", rtol=1e-8, atol=1e-10,
                        dense_output=True)
        if not sol.success:
            raise RuntimeError(f"LTV integration failed on [{a}, {b}]: {sol.message}")
        sel = (t_out >= a) & (t_out <= b)
        if sel.any():
            xs[sel] = sol.sol(t_out[sel]).T
        x = sol.y[:, -1]
    return t_out, xs


def ltv_lq_cost(params, K, box, Q_diag=None, R=1.0, t_final=25.0):
    """LQ cost of eq. (4) along the rope sweep, averaged over ``x~(0) ~ N(0, I)``.

    The closed loop ``x~' = A_cl(t) x~``, ``A_cl(t) = A(theta(t)) - B(theta(t)) K(l(t))``,
    with ``theta(t)`` of :func:`rope_sweep_profile` (from rest at ``l_min``, ``l'`` and
    ``l''`` at the limits of the box). Its transition matrix ``Phi`` gives
    ``E[J] = trace int_0^T Phi^T Q_K(t) Phi dt`` for ``x~(0) ~ N(0, I)`` (the sum of the
    costs from the five unit initial states), ``Q_K`` the weight of ``x~^T Q x~ + R u^2``
    with the reduced weights of :func:`jibcrane_core.mathematics.lq.reduced_lq_weights` at
    ``theta(t)`` (as :func:`frozen_lq_cost`, which it equals for a frozen box). Integrated
    with ``Phi`` (Radau, rtol 1e-6, piecewise like :func:`ltv_closed_loop_response`).

    Parameters
    ----------
    params : CraneParameters
    K : array_like (5,) or callable ``l -> (5,)``
    box : UncertaintyBox
    Q_diag, R : weights of eq. (31) (``Q_diag`` defaults to it).
    t_final : float
        Horizon ``T`` [s]; the cost from ``T`` on is left out (``Phi_T`` bounds it).

    Returns
    -------
    cost : float
        ``E[J]`` on ``[0, T]``.
    Phi_T : (5, 5) ndarray
        ``Phi(T)``: the cost from ``T`` on is ``trace Phi_T^T P_T Phi_T`` for the cost-to-go
        matrix ``P_T`` (for a certified design at most ``X11(l(T))^-1``).
    l_T : float
        ``l(T)`` [m].
    """
    Q_diag = PAPER_Q_DIAG if Q_diag is None else Q_diag
    gain = K if callable(K) else None
    K = None if gain else check_vector("K", K, N_AUG)
    t_final = check_positive("t_final", t_final)
    n2 = N_AUG * N_AUG

    def loop(t, ldd):
        l, ld, _ = (float(c) for c in rope_sweep_profile(box, t))
        Kt = (gain(l) if gain else K)[None, :]
        A, B, Qr, Rr, Nr = reduced_lq_weights(params, (l, ld, ldd), Q_diag, R)
        return A - B @ Kt, Qr - Nr @ Kt - Kt.T @ Nr.T + Kt.T @ Rr @ Kt

    y = np.concatenate([np.eye(N_AUG).ravel(), [0.0]])
    for a, b, ldd in _sweep_pieces(box, t_final):

        def rhs(t, y, ldd=ldd):
            A_cl, Q_K = loop(t, ldd)
            Phi = y[:n2].reshape(N_AUG, N_AUG)
            return np.concatenate([(A_cl @ Phi).ravel(), [np.sum(Phi * (Q_K @ Phi))]])

        def jac(t, y, ldd=ldd):
            A_cl, Q_K = loop(t, ldd)
            Phi = y[:n2].reshape(N_AUG, N_AUG)
            J = np.zeros((n2 + 1, n2 + 1))
            J[:n2, :n2] = np.kron(A_cl, np.eye(N_AUG))
            J[n2, :n2] = (2.0 * Q_K @ Phi).ravel()
            return J

        sol = solve_ivp(rhs, (a, b), y, method="Radau", rtol=1e-6, atol=1e-9, jac=jac)
        if not sol.success:
            raise RuntimeError(f"LTV cost integration failed on [{a}, {b}]: {sol.message}")
        y = sol.y[:, -1]
    return float(y[n2]), y[:n2].reshape(N_AUG, N_AUG), float(rope_sweep_profile(box, t_final)[0])
