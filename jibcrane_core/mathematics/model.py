"""Jib-crane model: plant parameters, eq. (25), the redundant descriptor form (28)-(30),
the reduced state space (33) and the full nonlinear equations of motion.

Conventions used throughout the package
---------------------------------------
* Generalised coordinates ``q = [xi, gamma]``: trolley position [m] and swing angle [rad].
  The load sits at ``x_p = xi - l sin(gamma)``, ``y_p = -l cos(gamma)``.
* ``m_j`` is the mass moved by the jib motor *including* the load (trolley + load) and
  ``m_p`` the load; ``M = m_j - m_p`` is the trolley mass. The Lagrange equations below
  linearise exactly to eq. (25) with this reading, which is why ``m_j > m_p`` is required.
* The input ``u = I_j`` is the jib-motor current [A]; the trolley force is ``k_t u``.
* Augmented state ``x~ = [xi, gamma, xi', gamma', z]`` with ``z' = r - y`` and
  ``y = xi - l gamma`` (row 5 of eq. (28)); descriptor state
  ``x~_d = [xi, gamma, xi', gamma', z, xi'', gamma'']``.
* Uncertain parameter ``theta = (l, l', l'')``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
from scipy.optimize import linear_sum_assignment

from .checks import check_bounds, check_positive
from .descriptor import AffineDescriptorSystem, redundant_descriptor_form
from .printed import PAPER_L_BOUNDS, PAPER_LD_BOUNDS, PAPER_LDD_BOUNDS

__all__ = [
    "check_mass_order",
    "CraneParameters",
    "UncertaintyBox",
    "mechanical_matrices",
    "crane_system",
    "check_theta",
    "descriptor_matrices",
    "descriptor_affine_terms",
    "plant_state_space",
    "augmented_state_space",
    "augmented_from_descriptor",
    "nonlinear_accelerations",
    "accelerations_affine_in_force",
    "load_position",
    "pendulum_frequency",
    "N_AUG",
    "N_DESC",
]

N_AUG = 5  # [xi, gamma, xi', gamma', z]
N_DESC = 7  # N_AUG + [xi'', gamma'']


def check_mass_order(m_j, m_p):
    """Raise ``ValueError`` unless ``m_j > m_p``: ``m_j`` is trolley + load, ``m_p`` the load."""
    if m_j <= m_p:
        raise ValueError(f"m_j must be > m_p (m_j is trolley + load), got m_j={m_j!r}, "
                         f"m_p={m_p!r}")


@dataclass(frozen=True)
class CraneParameters:
    """Physical parameters of the jib crane, eq. (25).

    The paper does not publish them; the defaults are this book's assumption for a
    laboratory jib crane (see ``book/intro.md``): a 1.5 kg trolley carrying a 1 kg load,
    driven by a current-controlled motor with a 25 N/A force constant.

    Parameters
    ----------
    m_j : float
        Trolley plus load mass [kg]; must exceed ``m_p``.
    m_p : float
        Load mass [kg], > 0.
    k_t : float
        Motor force constant [N/A], > 0.
    g : float
        Gravitational acceleration [m/s^2], > 0.
    """

    m_j: float = 2.5
    m_p: float = 1.0
    k_t: float = 25.0
    g: float = 9.81

    def __post_init__(self):
        for name in ("m_j", "m_p", "k_t", "g"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        check_mass_order(self.m_j, self.m_p)

    @property
    def trolley_mass(self):
        """``M = m_j - m_p`` of eq. (33) (printed there, wrongly, as 1/(m_j - m_p))."""
        return self.m_j - self.m_p

    def as_dict(self):
        """Plain dict for JSON results."""
        return {"m_j": self.m_j, "m_p": self.m_p, "k_t": self.k_t, "g": self.g}


@dataclass(frozen=True)
class UncertaintyBox:
    """Box of eq. (29) for ``theta = (l, l', l'')``.

    A bound pair may be degenerate (``lower == upper``) to freeze that parameter; the rope
    length must stay strictly positive.
    """

    l_bounds: tuple = PAPER_L_BOUNDS
    ld_bounds: tuple = PAPER_LD_BOUNDS
    ldd_bounds: tuple = PAPER_LDD_BOUNDS
    _vertices: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(
            self, "l_bounds", check_bounds("l_bounds", self.l_bounds, lower_min=0.0, strict_lower=True)
        )
        object.__setattr__(self, "ld_bounds", check_bounds("ld_bounds", self.ld_bounds))
        object.__setattr__(self, "ldd_bounds", check_bounds("ldd_bounds", self.ldd_bounds))
        corners = [sorted(set(b)) for b in (self.l_bounds, self.ld_bounds, self.ldd_bounds)]
        verts = np.array(list(itertools.product(*corners)), dtype=float)
        verts.setflags(write=False)
        object.__setattr__(self, "_vertices", verts)

    @classmethod
    def frozen(cls, l, ld=0.0, ldd=0.0):
        """A box collapsed to the single point ``theta = (l, ld, ldd)``."""
        return cls((l, l), (ld, ld), (ldd, ldd))

    @property
    def vertices(self):
        """Distinct vertices of the box, shape ``(n_vertices, 3)`` (8 for a full box)."""
        return self._vertices

    @property
    def bounds(self):
        """The three bound pairs as a ``(3, 2)`` array."""
        return np.array([self.l_bounds, self.ld_bounds, self.ldd_bounds], dtype=float)

    def contains(self, theta, tol=0.0):
        """Whether each row of ``theta`` (shape ``(..., 3)``) lies inside the box."""
        theta = np.asarray(theta, dtype=float)
        b = self.bounds
        return np.all((theta >= b[:, 0] - tol) & (theta <= b[:, 1] + tol), axis=-1)

    def grid(self, n):
        """A tensor grid of ``n`` points per (non-degenerate) axis, shape ``(N, 3)``."""
        axes = [np.linspace(lo, hi, n if hi > lo else 1) for lo, hi in self.bounds]
        return np.array(list(itertools.product(*axes)), dtype=float)

    def as_dict(self):
        """Plain dict for JSON results."""
        return {
            "l_bounds": list(self.l_bounds),
            "ld_bounds": list(self.ld_bounds),
            "ldd_bounds": list(self.ldd_bounds),
        }


def _theta(theta):
    """One ``theta = (l, l', l'')`` as three floats, checked by :func:`_thetas`."""
    l, ld, ldd, _ = _thetas(np.asarray(theta, dtype=float).reshape(-1))
    return float(l[0]), float(ld[0]), float(ldd[0])


_THETA_NAMES = ("l", "l'", "l''")


def check_theta(theta):
    """One ``theta = (l, l', l'')`` as three floats: finite, ``l > 0``, else raise naming it."""
    return _theta(theta)


def _thetas(theta):
    """``(l, l', l'')`` columns of ``theta`` (3,) or (N, 3), checked at once; and if stacked.

    Every entry finite and every ``l > 0`` (the model's domain); the message names the first
    offending entry, before any matrix is built.
    """
    theta = np.asarray(theta, dtype=float)
    stacked = theta.ndim == 2
    if stacked:
        if theta.shape[1] != 3 or theta.shape[0] == 0:
            raise ValueError(f"theta must be (l, l', l'') or rows of them (N, 3), got shape "
                             f"{theta.shape}")
    else:
        theta = theta.reshape(-1)
        if theta.shape != (3,):
            raise ValueError(f"theta must be (l, l', l''), got shape {theta.shape}")
        theta = theta[None, :]
    finite = np.isfinite(theta)
    if not finite.all():
        row, col = np.argwhere(~finite)[0]
        raise ValueError(f"{_THETA_NAMES[col]} must be finite, got {float(theta[row, col])!r}")
    bad = theta[:, 0] <= 0
    if bad.any():
        raise ValueError(f"l must be > 0, got {float(theta[np.argmax(bad), 0])!r}")
    return theta[:, 0], theta[:, 1], theta[:, 2], stacked


def mechanical_matrices(params, theta):
    """Matrices ``E(l), F(l'), G(l''), H`` of eq. (25).

    ``E q'' + F q' + G q = H I_j - [F_n, 0]^T`` with ``q = [xi, gamma]``. ``theta`` is one
    ``(l, l', l'')`` (matrices (2, 2), (2, 2), (2, 2), (2, 1)) or rows of them, shape (N, 3)
    (the same matrices stacked on a leading axis of length N).
    """
    l, ld, ldd, stacked = _thetas(theta)
    m_j, m_p, k_t, g = params.m_j, params.m_p, params.k_t, params.g
    n = l.size
    E = np.empty((n, 2, 2))
    E[:, 0, 0] = m_j
    E[:, 0, 1] = -m_p * l
    E[:, 1, 0] = -m_p
    E[:, 1, 1] = m_p * l
    F = np.zeros((n, 2, 2))
    F[:, 0, 1] = -2.0 * m_p * ld
    F[:, 1, 1] = 2.0 * m_p * ld
    G = np.zeros((n, 2, 2))
    G[:, 0, 1] = -m_p * ldd
    G[:, 1, 1] = m_p * g
    H = np.zeros((n, 2, 1))
    H[:, 0, 0] = k_t
    return (E, F, G, H) if stacked else (E[0], F[0], G[0], H[0])


def crane_system(params, box=None):
    """The crane of eq. (26) as an :class:`AffineDescriptorSystem` of eq. (1) over the box (29).

    ``x = [xi, gamma, xi', gamma']``, ``delta = (l, l', l'')`` (named ``l``, ``ld``, ``ldd``):
    ``E(l) = diag(I, E_25(l))``, ``A = [[0, I], [-G(l''), -F(l')]]``, ``B = [0, 0, k_t, 0]^T``,
    ``C = [1, -l, 0, 0]``; its redundant form
    (:func:`jibcrane_core.mathematics.descriptor.redundant_descriptor_form`) is eq. (28).

    Parameters
    ----------
    params : CraneParameters
    box : UncertaintyBox, optional
        Default: the paper's box (29).
    """
    box = UncertaintyBox() if box is None else box
    m_j, m_p, k_t, g = params.m_j, params.m_p, params.k_t, params.g
    E, A = np.zeros((4, 4, 4)), np.zeros((4, 4, 4))  # terms [1, l, l', l'']
    E[0, :2, :2] = np.eye(2)
    E[0, 2:, 2] = [m_j, -m_p]
    E[1, 2:, 3] = [-m_p, m_p]
    A[0, 0, 2] = A[0, 1, 3] = 1.0
    A[0, 3, 1] = -m_p * g
    A[2, 2:, 3] = [2.0 * m_p, -2.0 * m_p]
    A[3, 2, 1] = m_p
    B = np.zeros((4, 1))
    B[2, 0] = k_t
    C = np.zeros((4, 1, 4))
    C[0, 0, 0], C[1, 0, 1] = 1.0, -1.0
    return AffineDescriptorSystem(E, A, B, C, box.bounds, names=("l", "ld", "ldd"))


def descriptor_affine_terms(params):
    """Affine split ``A~_d(theta) = A~_d0 + sum_i theta_i A~_di`` of eq. (30).

    The redundant descriptor form
    (:func:`jibcrane_core.mathematics.descriptor.redundant_descriptor_form`) of
    :func:`crane_system`.

    Returns
    -------
    E_d : (7, 7) ndarray
        ``diag(1, 1, 1, 1, 1, 0, 0)`` of eq. (28).
    A0 : (7, 7) ndarray
        The parameter-free part.
    A_i : (3, 7, 7) ndarray
        Coefficients of ``l``, ``l'`` and ``l''``.
    B_d : (7, 1) ndarray
        Input matrix (``k_t`` in the trolley force balance, row 6).

    Notes
    -----
    Row 3 carries its 1 in column 6 (``d/dt xi' = xi''``); the paper prints rows 3 and 4
    identically (both in column 7), a typo. Rows 6-7 are ``0 = -(E q'' + F q' + G q) + H u``.
    """
    form = redundant_descriptor_form(crane_system(params))
    return form.E_d, form.A_terms[0], form.A_terms[1:], form.B_d


def descriptor_matrices(params, theta):
    """Redundant descriptor form ``E~_d x~_d' = A~_d(theta) x~_d + B~_d u`` of eq. (28).

    Built entry by entry from eq. (25) (not from the affine split, so that the two can be
    checked against each other).

    Returns
    -------
    E_d, A_d, B_d : ndarray
        Shapes (7, 7), (7, 7), (7, 1).
    """
    l, ld, ldd = _theta(theta)
    E, F, G, H = mechanical_matrices(params, (l, ld, ldd))
    E_d = np.diag([1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0])
    A_d = np.zeros((N_DESC, N_DESC))
    A_d[0:2, 2:4] = np.eye(2)  # q' = q'
    A_d[2:4, 5:7] = np.eye(2)  # (q')' = q''
    A_d[4, 0:2] = [-1.0, l]  # z' = r - y, y = xi - l gamma
    A_d[5:7, 0:2] = -G
    A_d[5:7, 2:4] = -F
    A_d[5:7, 5:7] = -E
    B_d = np.zeros((N_DESC, 1))
    B_d[5:7] = H
    return E_d, A_d, B_d


def plant_state_space(params, theta):
    """Plant ``x' = A_s x + B_s u`` with ``x = [xi, gamma, xi', gamma']``, eq. (33).

    At ``l' = l'' = 0`` this is eq. (33) with ``M = m_j - m_p``; for non-zero ``l'``,
    ``l''`` it is ``E(l)^-1`` applied to eq. (25). ``theta`` (3,) gives ``A_s`` (4, 4) and
    ``B_s`` (4, 1); rows ``theta`` (N, 3) give them stacked, (N, 4, 4) and (N, 4, 1).
    """
    E, F, G, H = mechanical_matrices(params, theta)
    Einv = np.linalg.inv(E)
    lead = E.shape[:-2]
    A = np.zeros(lead + (4, 4))
    A[..., 0:2, 2:4] = np.eye(2)
    A[..., 2:4, 0:2] = -Einv @ G
    A[..., 2:4, 2:4] = -Einv @ F
    B = np.zeros(lead + (4, 1))
    B[..., 2:4, :] = Einv @ H
    return A, B


def augmented_state_space(params, theta):
    """Plant with the integrator ``z' = r - y`` appended (the 5-state reduced model).

    ``theta`` (3,) gives the matrices below; rows ``theta`` (N, 3) give them stacked on a
    leading axis of length N.

    Returns
    -------
    A : (5, 5) ndarray
    B : (5, 1) ndarray
        Input matrix of ``u``.
    B_r : (5, 1) ndarray
        Input matrix of the reference ``r``.
    C : (1, 5) ndarray
        Output ``y = xi - l gamma``.
    """
    l, _, _, stacked = _thetas(theta)
    A_s, B_s = plant_state_space(params, theta)
    lead = A_s.shape[:-2]
    A = np.zeros(lead + (N_AUG, N_AUG))
    A[..., :4, :4] = A_s
    C = np.zeros(lead + (1, N_AUG))
    C[..., 0, 0] = 1.0
    C[..., 0, 1] = -l if stacked else -l[0]
    A[..., 4, :] = -C[..., 0, :]
    B = np.zeros(lead + (N_AUG, 1))
    B[..., :4, :] = B_s
    B_r = np.zeros(lead + (N_AUG, 1))
    B_r[..., 4, 0] = 1.0
    return A, B, B_r, C


def augmented_from_descriptor(E_d, A_d, B_d):
    """Eliminate the algebraic rows of a descriptor triple (7 states) to the 5-state form.

    ``0 = A21 x + A22 a + B2 u`` gives ``a = -A22^-1 (A21 x + B2 u)``; used to check the
    descriptor form against :func:`augmented_state_space`.
    """
    n = N_AUG
    if not np.allclose(E_d, np.diag([1.0] * n + [0.0] * (E_d.shape[0] - n))):
        raise ValueError("E_d must be diag(I_5, 0)")
    A11, A12 = A_d[:n, :n], A_d[:n, n:]
    A21, A22 = A_d[n:, :n], A_d[n:, n:]
    B1, B2 = B_d[:n], B_d[n:]
    S21 = np.linalg.solve(A22, A21)
    S2b = np.linalg.solve(A22, B2)
    return A11 - A12 @ S21, B1 - A12 @ S2b


def nonlinear_accelerations(params, q, qd, theta, force):
    """Full nonlinear equations of motion (Lagrange), returning ``q''``.

    With ``T = 1/2 M xi'^2 + 1/2 m_p |d/dt (x_p, y_p)|^2`` and ``V = -m_p g l cos(gamma)``,
    ``l(t)`` prescribed by the hoist:

    ``m_j xi'' - m_p l cos(g) gamma'' = f + m_p l'' sin(g) + 2 m_p l' gamma' cos(g) - m_p l gamma'^2 sin(g)``

    ``-m_p cos(g) xi'' + m_p l gamma'' = -2 m_p l' gamma' - m_p g sin(g)``

    Linearised about ``gamma = gamma' = 0`` this is eq. (25).

    Parameters
    ----------
    q, qd : array_like, shape (2, ...) 
        ``[xi, gamma]`` and ``[xi', gamma']``; trailing axes broadcast (batch).
    theta : array_like, shape (3, ...)
        ``(l, l', l'')``.
    force : array_like
        Net horizontal force on the trolley ``k_t I_j - F_n`` [N].
    """
    gam = np.asarray(q[1], dtype=float)
    gd = np.asarray(qd[1], dtype=float)
    l, ld, ldd = (np.asarray(t, dtype=float) for t in theta)
    a_xi, a_g, b_xi, b_g = accelerations_affine_in_force(
        params.m_j, params.m_p, params.g, np.sin(gam), np.cos(gam), gd, l, ld, ldd, True)
    f = np.asarray(force, dtype=float)
    return np.array([a_xi + b_xi * f, a_g + b_g * f])


def accelerations_affine_in_force(m_j, m_p, g, sin_g, cos_g, gd, l, ld, ldd, centripetal):
    """Lagrange equations solved as ``q'' = a + b f`` in the net trolley force ``f``.

    Plain arithmetic on floats or arrays, so that the compiled simulator
    (:mod:`jibcrane_core.mathematics.simulate`) compiles this very function instead of a copy. With
    ``sin_g = gamma``, ``cos_g = 1`` and ``centripetal=False`` it is the linear model,
    eq. (25); with ``sin``, ``cos`` and ``centripetal=True`` the full equations of
    :func:`nonlinear_accelerations`.

    Returns
    -------
    a_xi, a_gamma, b_xi, b_gamma
    """
    # 2x2 mass matrix [[m_j, -m_p l c], [-m_p c, m_p l]] inverted in closed form.
    quad = m_p * l * gd * gd * sin_g if centripetal else 0.0 * gd
    h1 = m_p * ldd * sin_g + 2.0 * m_p * ld * gd * cos_g - quad
    r2 = -2.0 * m_p * ld * gd - m_p * g * sin_g
    det = m_p * l * (m_j - m_p * cos_g * cos_g)
    a_xi = (m_p * l * h1 + m_p * l * cos_g * r2) / det
    a_g = (m_p * cos_g * h1 + m_j * r2) / det
    return a_xi, a_g, m_p * l / det, m_p * cos_g / det


def load_position(xi, gamma, l):
    """Horizontal load position ``x_p = xi - l sin(gamma)`` (the output of Fig. 3)."""
    xi, l, s = np.asarray(xi), np.asarray(l), np.sin(gamma)
    if (isinstance(s, np.ndarray) and np.result_type(xi, l, s) == np.float64
            and s.shape == np.broadcast_shapes(xi.shape, l.shape, s.shape)):
        return np.subtract(xi, np.multiply(l, s, out=s), out=s)  # in sin's array
    return xi - l * s


def pendulum_frequency(params, l):
    """Open-loop swing frequency ``sqrt(m_j g / (M l))`` [rad/s] of eq. (33) (free trolley)."""
    l = np.asarray(l, dtype=float)
    return np.sqrt(params.m_j * params.g / (params.trolley_mass * l))


# --- Consistency checks between the model forms (used by notebook 01 and the tests) -----


def _matched_max_distance(a, b):
    """Largest distance between two eigenvalue sets after optimal one-to-one pairing."""
    a, b = np.asarray(a), np.asarray(b)
    if a.size != b.size:
        return np.inf
    cost = np.abs(a[:, None] - b[None, :])
    rows, cols = linear_sum_assignment(cost)
    return float(cost[rows, cols].max())


#: The largest eigenvector condition number :func:`descriptor_eigenvalue_mismatch` divides by:
#: beyond it the loop is treated as defective, whose eigenvalues no check can resolve better.
EIGENVECTOR_CONDITION_CAP = 1e8


def descriptor_eigenvalue_mismatch(params, theta, K=None):
    """Distance between the finite generalised eigenvalues of (A~_d - B~_d [K 0], E~_d),
    eq. (28), and the eigenvalues of the 5-state reduced model ``A - B K``, relative to the
    largest eigenvalue and to the eigenvalues' sensitivity.

    ``K`` (5 gains, ``u = -K x~``; default none) closes the loop: in open loop the
    integrator row never shows in the eigenvalues (``z`` has a zero column), under
    feedback it does. Returns ``inf`` unless the pencil has exactly 5 finite eigenvalues.

    The distance is divided by ``max(1, |lambda|_max)`` and by the condition number of the
    eigenvector matrix of ``A - B K`` (at most :data:`EIGENVECTOR_CONDITION_CAP`): by the
    Bauer-Fike theorem rounding errors in the matrices move the eigenvalues by up to that
    factor, so a heavy crane or other units (a loop whose eigenvectors are far from
    orthogonal) meets the same tolerance as the default one, while a wrong entry still shows.
    """
    K = np.zeros(N_AUG) if K is None else np.asarray(K, dtype=float).reshape(N_AUG)
    E_d, A_d, B_d = descriptor_matrices(params, theta)
    K_d = np.concatenate([K, np.zeros(N_DESC - N_AUG)])[None, :]
    w_desc = sla.eigvals(A_d - B_d @ K_d, E_d)
    w_desc = w_desc[np.isfinite(w_desc)]
    A, B, _, _ = augmented_state_space(params, theta)
    w_red, V = np.linalg.eig(A - B @ K[None, :])
    condition = min(float(np.linalg.cond(V)), EIGENVECTOR_CONDITION_CAP)
    return (_matched_max_distance(w_desc, w_red) / max(1.0, float(np.abs(w_red).max()))
            / max(1.0, condition))


def _relative_difference(difference, reference):
    """Largest entry of ``difference`` over ``max(1, largest entry of reference)``."""
    return float(np.abs(difference).max()) / max(1.0, float(np.abs(reference).max()))


def affine_split_error(params, theta):
    """Largest entry of ``A~_d0 + sum theta_i A~_di - A~_d(theta)`` (eq. 30 vs eq. 28),
    relative to the largest entry of ``A~_d(theta)`` (when above 1): one tolerance for every
    crane and unit system."""
    _, A0, A_i, _ = descriptor_affine_terms(params)
    _, A_d, _ = descriptor_matrices(params, theta)
    return _relative_difference(A0 + np.tensordot(np.asarray(theta, float), A_i, axes=1) - A_d,
                                A_d)


def elimination_error(params, theta):
    """Largest entry of the descriptor form (28) with its algebraic rows eliminated
    (:func:`augmented_from_descriptor`) minus the 5-state model ``[A B]`` of
    :func:`augmented_state_space`, relative to the largest entry of ``[A B]`` (when above 1)."""
    eliminated = np.hstack(augmented_from_descriptor(*descriptor_matrices(params, theta)))
    reduced = np.hstack(augmented_state_space(params, theta)[:2])
    return _relative_difference(eliminated - reduced, reduced)


def nonlinear_jacobian(params, theta, x0=None, step=1e-6):
    """Central-difference Jacobians ``(A, B)`` of the Lagrange equations about ``x0``.

    ``x0 = [xi, gamma, xi', gamma']`` (default: rest), input ``u = I_j`` (force ``k_t u``).
    At ``gamma = gamma' = 0`` they must equal :func:`plant_state_space` (eq. 25).
    """
    x0 = np.zeros(4) if x0 is None else np.asarray(x0, dtype=float)

    def f(x, u):
        qdd = nonlinear_accelerations(params, x[:2], x[2:], theta, params.k_t * u)
        return np.concatenate([x[2:], qdd])

    A = np.empty((4, 4))
    for j in range(4):
        dx = np.zeros(4)
        dx[j] = step
        A[:, j] = (f(x0 + dx, 0.0) - f(x0 - dx, 0.0)) / (2 * step)
    B = ((f(x0, step) - f(x0, -step)) / (2 * step))[:, None]
    return A, B


def linearisation_error(params, theta, x0=None):
    """Largest entry of (finite-difference Jacobian of the Lagrange EOM) - eq. (25) model,
    relative to the largest entry of eq. (25)'s ``[A B]`` (when above 1)."""
    A_fd, B_fd = nonlinear_jacobian(params, theta, x0)
    A_s, B_s = plant_state_space(params, theta)
    return _relative_difference(np.hstack([A_fd - A_s, B_fd - B_s]), np.hstack([A_s, B_s]))
