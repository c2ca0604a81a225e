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
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from .checks import check_positive, check_vector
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


def sampled_loop_matrices(params, K, l, sample_time, current_bandwidth=None):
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

    Returns
    -------
    M : ndarray (n, n)
        ``n = 7`` (8 with the current loop): see the module docstring for ``zeta``.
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
    n = n_w + 3
    # u_k = -F zeta_k
    F = np.zeros(n)
    F[0] = K[0] + K[2] / T
    F[1] = K[1] + K[3] / T
    F[ixp] = -K[2] / T
    F[igp] = -K[3] / T
    F[iz] = K[4]
    M = np.zeros((n, n))
    M[:n_w, :n_w] = Phi
    M[:n_w, :] -= np.outer(Gam[:, 0], F)
    M[iz, iz] = 1.0
    M[iz, 0] = -T
    M[iz, 1] = T * l
    M[ixp, 0] = 1.0
    M[igp, 1] = 1.0
    N = np.zeros(n)
    N[iz] = T
    return M, N


def sampled_spectral_radius(params, K, l_values, sample_time, current_bandwidth=None):
    """Largest spectral radius of the sampled loop's ``M`` over the frozen lengths ``l_values``.

    ``K`` is a constant gain (5,) or a callable ``l -> K(l)``. Below 1: the sampled loop is
    stable at every length given (a necessary condition for the moving rope, as the frozen
    poles are for the continuous law).
    """
    gain = K if callable(K) else (lambda l, K=check_vector("K", K, 5): K)
    return float(max(np.abs(np.linalg.eigvals(
        sampled_loop_matrices(params, gain(float(l)), float(l), sample_time,
                              current_bandwidth)[0])).max() for l in np.atleast_1d(l_values)))


def largest_stable_sample_time(params, K, l_values, current_bandwidth=None, upper=0.1,
                               rtol=1e-3):
    """Largest sample time below ``upper`` [s] up to which the sampled loop is stable at every
    length of ``l_values`` (bisection on :func:`sampled_spectral_radius`, to ``rtol``).

    Assumes stability is lost once as ``T_s`` grows (checked on a grid of 40 points: a
    second stable interval raises ``RuntimeError``). Returns ``upper`` if stable there and 0
    if unstable at ``upper * 1e-4``.
    """
    upper = check_positive("upper", upper)

    def stable(T):
        return sampled_spectral_radius(params, K, l_values, T, current_bandwidth) < 1.0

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
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return float(lo)
