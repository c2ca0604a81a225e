"""The sampled-data loop in closed form: a state feedback of eq. (11) computed every ``T_s``
from sampled positions, velocities by backward differences, held by a zero-order hold, with
an optional first-order current loop, on the linear plant of eq. (33) at a frozen rope length.

This is the loop the simulator runs with ``sample_time`` (and ``current_bandwidth``) at a
constant rope length without friction, noise or MRAC
(:func:`jibcrane_core.mathematics.simulate.rhs.sample_controller`), written as one discrete-time
system ``zeta_{k+1} = M zeta_k + N r`` over the sample instants, with

``zeta_k = [x(t_k) (4) | i(t_k) (current loop only) | z_k | xi_{k-1}, gamma_{k-1}]``,
``u_k = -K [xi_k, gamma_k, (xi_k - xi_{k-1}) / T_s, (gamma_k - gamma_{k-1}) / T_s, z_k]``,
``z_{k+1} = z_k + T_s (r - xi_k + l gamma_k)`` (the integrator input is held too), and the
plant (with the current loop) discretised exactly under the hold. The loop is stable at that
length iff the spectral radius of ``M`` is below 1 (:func:`sampled_spectral_radius`).

With the disturbance observer (``dob_bandwidth``, :mod:`jibcrane_core.mathematics.
disturbance_observer`) at the sample rate, ``zeta_k`` is extended by
``[xi_{k-2}, u_{k-1}, u_{k-2}, d^_{k-1}]``, the observer's update
``d^_k = a d^_{k-1} + (1 - a) [M (xi_k - 2 xi_{k-1} + xi_{k-2}) / T_s^2 - k_t (u_{k-1} + u_{k-2}) / 2
+ m_p g gamma_{k-1}]`` (``l'' = 0``) and ``u_k`` the command above minus ``d^_k / k_t``. (The
simulator's observer starts at ``k = 2``; that start is a transient, not part of ``M``.) The
Coulomb feed-forward is a bounded input (a function of the velocity's sign), not part of the
linear loop.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from .checks import check_dob_bandwidth, check_positive, check_vector
from .model import plant_state_space

__all__ = ["sampled_loop_matrices", "sampled_spectral_radius", "largest_stable_sample_time"]


def _hold_discretisation(A, B, T):
    """Exact zero-order-hold discretisation ``(Phi, Gamma)`` of ``x' = A x + B u`` over ``T``."""
    n, m = B.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n] = A * T
    block[:n, n:] = B * T
    E = scipy.linalg.expm(block)
    return E[:n, :n], E[:n, n:]


def sampled_loop_matrices(params, K, l, sample_time, current_bandwidth=None, dob_bandwidth=None):
    """``(M, N)`` of the sampled loop ``zeta_{k+1} = M zeta_k + N r`` at the frozen length ``l``.

    Parameters
    ----------
    params : CraneParameters
    K : array_like (5,)
        Gain of ``u = -K x~`` (eq. 11) at this length.
    l : float
        Rope length [m] (``l' = l'' = 0``).
    sample_time : float
        ``T_s`` [s].
    current_bandwidth : float, optional
        Bandwidth [rad/s] of the first-order current loop ``i' = w (u_k - i)``; the force is
        ``k_t i``. ``None``: the current is the held command.
    dob_bandwidth : float, optional
        Bandwidth ``omega`` [rad/s] of the sampled disturbance observer (module docstring);
        ``None``: none.

    Returns
    -------
    M : ndarray (n, n)
        ``n = 7`` (8 with the current loop; 4 more with the observer): see the module
        docstring for ``zeta``.
    N : ndarray (n,)
    """
    K = check_vector("K", K, 5)
    l = check_positive("l", l)
    T = check_positive("sample_time", sample_time)
    A_s, B_s = plant_state_space(params, (l, 0.0, 0.0))
    if current_bandwidth is None:
        A_w, B_w = A_s, B_s
    else:
        w = check_positive("current_bandwidth", current_bandwidth)
        A_w = np.zeros((5, 5))
        A_w[:4, :4] = A_s
        A_w[:4, 4:] = B_s
        A_w[4, 4] = -w
        B_w = np.zeros((5, 1))
        B_w[4, 0] = w
    Phi, Gam = _hold_discretisation(A_w, B_w, T)
    n_w = A_w.shape[0]
    iz, ixp, igp = n_w, n_w + 1, n_w + 2  # z_k, xi_{k-1}, gamma_{k-1}
    observer = dob_bandwidth is not None
    n = n_w + 3 + 4 * observer
    # u_k = -F zeta_k
    F = np.zeros(n)
    F[0] = K[0] + K[2] / T
    F[1] = K[1] + K[3] / T
    F[ixp] = -K[2] / T
    F[igp] = -K[3] / T
    F[iz] = K[4]
    if observer:  # xi_{k-2}, u_{k-1}, u_{k-2}, d^_{k-1}
        ix2, iu1, iu2, id1 = n_w + 3, n_w + 4, n_w + 5, n_w + 6
        a = np.exp(-check_dob_bandwidth("dob_bandwidth", dob_bandwidth) * T)
        D = np.zeros(n)  # d^_k = D zeta_k
        D[0] = params.trolley_mass / T**2
        D[ixp] = -2.0 * params.trolley_mass / T**2
        D[ix2] = params.trolley_mass / T**2
        D[iu1] = D[iu2] = -0.5 * params.k_t
        D[igp] = params.m_p * params.g
        D *= 1.0 - a
        D[id1] = a
        F += D / params.k_t
    M = np.zeros((n, n))
    M[:n_w, :n_w] = Phi
    M[:n_w, :] -= np.outer(Gam[:, 0], F)
    M[iz, iz] = 1.0
    M[iz, 0] = -T
    M[iz, 1] = T * l
    M[ixp, 0] = 1.0
    M[igp, 1] = 1.0
    if observer:
        M[ix2, ixp] = 1.0
        M[iu1] = -F
        M[iu2, iu1] = 1.0
        M[id1] = D
    N = np.zeros(n)
    N[iz] = T
    return M, N


def sampled_spectral_radius(params, K, l_values, sample_time, current_bandwidth=None,
                            dob_bandwidth=None):
    """Largest spectral radius of the sampled loop's ``M`` over the frozen lengths ``l_values``.

    ``K`` is a constant gain (5,) or a callable ``l -> K(l)``. Below 1: the sampled loop is
    stable at every length given (a necessary condition for the moving rope, as the frozen
    poles are for the continuous law).
    """
    gain = K if callable(K) else (lambda l, K=check_vector("K", K, 5): K)
    return float(max(np.abs(np.linalg.eigvals(
        sampled_loop_matrices(params, gain(float(l)), float(l), sample_time,
                              current_bandwidth, dob_bandwidth)[0])).max()
        for l in np.atleast_1d(l_values)))


def largest_stable_sample_time(params, K, l_values, current_bandwidth=None, upper=0.1,
                               rtol=1e-3, dob_bandwidth=None, record=None):
    """Largest sample time below ``upper`` [s] up to which the sampled loop is stable at every
    length of ``l_values`` (bisection on :func:`sampled_spectral_radius`, to ``rtol``).

    Assumes stability is lost once as ``T_s`` grows (checked on a grid of 40 points: a
    second stable interval raises ``RuntimeError``). Returns ``upper`` if stable there and 0
    if unstable at ``upper * 1e-4``. ``dob_bandwidth``: with the sampled disturbance observer.
    ``record`` (a dict, optional) receives ``evaluations`` (spectral radii computed, each over
    every length), ``grid_points``, ``bisection_steps`` and the final ``bracket`` [s].
    """
    upper = check_positive("upper", upper)
    if dob_bandwidth is not None:
        check_dob_bandwidth("dob_bandwidth", dob_bandwidth)
    log = record if record is not None else {}
    log.update(evaluations=0, grid_points=40, bisection_steps=0, bracket=None)

    def stable(T):
        log["evaluations"] += 1
        return sampled_spectral_radius(params, K, l_values, T, current_bandwidth,
                                       dob_bandwidth) < 1.0

    grid = upper * np.logspace(-4, 0, 40)
    flags = np.array([stable(T) for T in grid])
    if flags.all():
        return upper
    if not flags[0]:
        return 0.0
    first_bad = int(np.argmin(flags))
    if flags[first_bad:].any():
        raise RuntimeError("the sampled loop is stable again at a longer sample time: "
                           f"{grid[first_bad:][flags[first_bad:]][0]:.3g} s")
    lo, hi = grid[first_bad - 1], grid[first_bad]
    while hi - lo > rtol * lo:
        mid = 0.5 * (lo + hi)
        log["bisection_steps"] += 1
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    log["bracket"] = (float(lo), float(hi))
    return float(lo)
