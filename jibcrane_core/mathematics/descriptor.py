"""Affine descriptor systems over a box, eq. (1), and their redundant descriptor form, eqs. (2)-(3).

Section 2 of the paper is written for any single-input single-output system

    E(delta) x' = A(delta) x + B(delta) u,   y = C(delta) x,

each matrix affine in ``delta = (delta_1, ..., delta_k)``, ``M(delta) = M_0 + sum_i delta_i M_i``,
with ``delta`` in a box; Section 3 applies it to the crane
(:func:`jibcrane_core.mathematics.model.crane_system`). :class:`AffineDescriptorSystem` holds
the matrices and the box, checked at once; :func:`redundant_descriptor_form` builds the
descriptor form with the integrator ``z' = r - y`` on which Theorem 1
(:func:`jibcrane_core.mathematics.theorem1.robust_lq_gain`) is solved at the box's vertices.

The redundant form
------------------
Eq. (2) makes ``x'`` (and ``u``) descriptor variables so that ``delta`` sits in one matrix
only. Where a derivative is already a ``delta``-free combination of the states (a kinematic
row: row and column ``i`` of every ``E_j`` are those of the identity, row ``i`` of every
``A_j`` and ``B_j``, ``j >= 1``, is zero) the variable is not needed: ``x_i' = A_0[i] x +
B_0[i] u`` stays a differential row, as the paper does for ``q'`` in eq. (28). Every other
state ``x_j`` gets ``w_j = x_j'`` with the differential row ``x_j' = w_j`` and an algebraic
row ``0 = A(delta)[j] x - E(delta)[j, J] w + B(delta)[j] u`` (``J`` the non-kinematic
states). ``u_s = u`` (the last row ``0 = -u_s + u``) is added only when ``B`` depends on
``delta``, so that the input matrix of the form is constant. The state is

    x~_d = [x, z, w, (u_s)]       (differential states first),

``E~_d = diag(I_{n+1}, 0)`` and ``A~_d(delta) = A~_0 + sum_i delta_i A~_i``. For the crane
this is eq. (28) entry for entry (with the printed typo of row 3 fixed).
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass

import numpy as np

from .checks import check_bounds

__all__ = ["AffineDescriptorSystem", "RedundantDescriptorForm", "redundant_descriptor_form",
           "box_vertices", "E_CONDITION_LIMIT"]

#: ``E(delta)`` counts as singular at a vertex when its condition number exceeds this.
E_CONDITION_LIMIT = 1e12


def box_vertices(bounds):
    """Distinct vertices of a box given as ``(k, 2)`` bounds (a degenerate axis gives one value).

    Ordered as ``itertools.product`` over the axes (the last axis fastest); shape
    ``(n_vertices, k)``; a box of no parameter has the single empty vertex.
    """
    corners = [sorted(set(map(float, b))) for b in np.asarray(bounds, dtype=float)]
    rows = list(itertools.product(*corners))
    return np.array(rows, dtype=float).reshape(len(rows), len(corners))


def _terms(name, value, k, shape):
    """``value`` as the stack ``[M_0, M_1, ..., M_k]``; one matrix means ``delta``-free."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a matrix or a list of k+1 matrices [M_0, M_1, ...], "
                         f"got {value!r}") from None
    if arr.ndim == 2:
        arr = np.concatenate([arr[None], np.zeros((k,) + arr.shape)])
    if arr.ndim != 3 or arr.shape[0] != k + 1:
        got = arr.shape[0] if arr.ndim == 3 else f"an array of shape {arr.shape}"
        raise ValueError(f"{name} must be affine in the {k} parameter(s) of the box: one matrix "
                         f"or {k + 1} matrices [M_0, M_1, ..., M_{k}], got {got}")
    if arr.shape[1:] != shape:
        raise ValueError(f"{name} matrices must have shape {shape}, got {arr.shape[1:]}")
    if not np.isfinite(arr).all():
        i, r, c = np.argwhere(~np.isfinite(arr))[0]
        raise ValueError(f"{name}[{i}] must be finite, got {arr[i, r, c]!r} at ({r}, {c})")
    return arr


@dataclass(frozen=True, eq=False)
class AffineDescriptorSystem:
    """``E(delta) x' = A(delta) x + B(delta) u``, ``y = C(delta) x`` over a box of ``delta``, eq. (1).

    Parameters
    ----------
    E, A : (n, n) array_like or sequence of k + 1 of them
        ``[M_0, M_1, ..., M_k]`` with ``M(delta) = M_0 + sum_i delta_i M_i``; a single
        matrix does not depend on ``delta``.
    B : (n, 1) array_like or sequence of k + 1 of them
        One input (Theorem 1 as printed is single-input).
    C : (1, n) array_like or sequence of k + 1 of them
        One output, the one the integrator ``z' = r - y`` acts on.
    bounds : (k, 2) array_like
        ``(lower, upper)`` of every ``delta_i``; ``lower == upper`` freezes it.
    names : sequence of k str, optional
        Names of the ``delta_i`` (used in the names of the LMI blocks); default
        ``delta1, ...``.

    Raises
    ------
    ValueError
        Naming the argument: a matrix list not affine in the box's ``k`` parameters (wrong
        number of terms or shapes), a non-finite entry, more than one input or output, an
        empty (reversed) or non-finite box, or ``E(delta)`` singular at a vertex.

    Examples
    --------
    Two unit masses joined by a spring ``k in [0.5, 2]``, the force on mass 1
    (``x = [x1, x2, v1, v2]``):

    >>> import numpy as np
    >>> from jibcrane_core.mathematics.descriptor import AffineDescriptorSystem
    >>> A0 = np.zeros((4, 4)); A0[0, 2] = A0[1, 3] = 1.0
    >>> Ak = np.zeros((4, 4)); Ak[2, :2] = [-1.0, 1.0]; Ak[3, :2] = [1.0, -1.0]
    >>> system = AffineDescriptorSystem(E=np.eye(4), A=[A0, Ak], B=[[0], [0], [1], [0]],
    ...                                 C=[[0, 1, 0, 0]], bounds=[(0.5, 2.0)], names=["k"])
    >>> system.n, system.k, len(system.vertices)
    (4, 1, 2)
    """

    E: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    bounds: np.ndarray
    names: tuple = None

    def __post_init__(self):
        raw = np.asarray(self.bounds, dtype=float) if np.size(self.bounds) else np.zeros((0, 2))
        if raw.ndim != 2 or raw.shape[1] != 2:
            raise ValueError(f"bounds must be k pairs (lower, upper), got shape {raw.shape}")
        bounds = np.array([check_bounds(f"bounds[{i}]", b) for i, b in enumerate(raw)],
                          dtype=float).reshape(-1, 2)
        k = bounds.shape[0]
        names = tuple(f"delta{i + 1}" for i in range(k)) if self.names is None \
            else tuple(str(s) for s in self.names)
        if len(names) != k:
            raise ValueError(f"names must name the {k} parameter(s) of the box, got {len(names)}")
        E0 = np.asarray(self.E[0] if np.ndim(self.E) == 3 else self.E, dtype=float)
        if E0.ndim != 2 or E0.shape[0] != E0.shape[1] or E0.shape[0] == 0:
            raise ValueError(f"E must be square (n x n), got shape {E0.shape}")
        n = E0.shape[0]
        E = _terms("E", self.E, k, (n, n))
        A = _terms("A", self.A, k, (n, n))
        B = _terms("B", np.reshape(self.B, (-1, 1)) if np.ndim(self.B) == 1 else self.B,
                   k, (n, 1))
        C = _terms("C", np.reshape(self.C, (1, -1)) if np.ndim(self.C) == 1 else self.C,
                   k, (1, n))
        for name, value in (("E", E), ("A", A), ("B", B), ("C", C), ("bounds", bounds),
                            ("names", names)):
            object.__setattr__(self, name, value)
        for v in self.vertices:
            cond = np.linalg.cond(self.at(v)[0])
            if not cond < E_CONDITION_LIMIT:
                where = ", ".join(f"{s}={x:.6g}" for s, x in zip(names, v))
                raise ValueError(f"E: E(delta) is singular at the vertex ({where}) (condition "
                                 f"number {cond:.3g}); eq. (1) needs it invertible")

    @property
    def n(self):
        """Number of states."""
        return self.E.shape[1]

    @property
    def k(self):
        """Number of uncertain parameters ``delta_i``."""
        return self.bounds.shape[0]

    @property
    def vertices(self):
        """Distinct vertices of the box, ``(n_vertices, k)`` (:func:`box_vertices`)."""
        return box_vertices(self.bounds)

    @property
    def centre(self):
        """Centre of the box, ``(k,)``."""
        return self.bounds.mean(axis=1)

    def at(self, delta):
        """``(E, A, B, C)`` at one ``delta`` (k,)."""
        d = np.r_[1.0, np.asarray(delta, dtype=float).reshape(self.k)]
        return tuple(np.tensordot(d, M, axes=1) for M in (self.E, self.A, self.B, self.C))

    @functools.cached_property  # the frozen system's arrays: found once, not at every point
    def kinematic(self):
        """States whose derivative is a ``delta``-free combination, ``x_i' = A_0[i] x + B_0[i] u``.

        Row and column ``i`` of every ``E_j`` are those of the identity and row ``i`` of
        every ``A_j``, ``B_j`` (``j >= 1``) is zero (module notes).
        """
        E, A, B, eye = self.E, self.A, self.B, np.eye(self.n)
        return tuple(i for i in range(self.n)
                     if np.array_equal(E[0, i], eye[i]) and np.array_equal(E[0, :, i], eye[i])
                     and not E[1:, i].any() and not E[1:, :, i].any()
                     and not A[1:, i].any() and not B[1:, i].any())

    def state_space(self, delta):
        """``(A_s, B_s, C) = (E^-1 A, E^-1 B, C)`` at ``delta``: eq. (1) solved for ``x'``.

        ``E`` is the identity on the kinematic states, so only its block on the others is
        inverted.
        """
        E, A, B, C = self.at(delta)
        kinematic = self.kinematic
        J = [j for j in range(self.n) if j not in kinematic]
        A_s, B_s = A.copy(), B.copy()
        if J:
            E_inv = np.linalg.inv(E[np.ix_(J, J)])
            A_s[J], B_s[J] = E_inv @ A[J], E_inv @ B[J]
        return A_s, B_s, C

    def augmented(self, delta):
        """Plant with the integrator ``z' = r - y`` on ``x~ = [x, z]`` at ``delta``.

        Returns ``(A, B, B_r, C)`` of ``x~' = A x~ + B u + B_r r``, ``y = C x~``.
        """
        A_s, B_s, C_s = self.state_space(delta)
        n = self.n
        A = np.zeros((n + 1, n + 1))
        A[:n, :n], A[n, :n] = A_s, -C_s[0]
        B_r = np.zeros((n + 1, 1))
        B_r[n, 0] = 1.0
        return A, np.vstack([B_s, [[0.0]]]), B_r, np.hstack([C_s, [[0.0]]])


@dataclass(frozen=True, eq=False)
class RedundantDescriptorForm:
    """``E~_d x~_d' = A~_d(delta) x~_d + B~_d u`` of eqs. (2)-(3) (see the module notes).

    Attributes
    ----------
    system : AffineDescriptorSystem
    E_d : (N, N) ndarray
        ``diag(I_{n+1}, 0)``.
    A_terms : (k + 1, N, N) ndarray
        ``[A~_0, A~_1, ..., A~_k]``.
    B_d : (N, 1) ndarray
    kinematic : tuple of int
        States whose derivative is not a descriptor variable.
    n_aug : int
        ``n + 1``: the differential states ``[x, z]``.
    """

    system: AffineDescriptorSystem
    E_d: np.ndarray
    A_terms: np.ndarray
    B_d: np.ndarray
    kinematic: tuple

    @property
    def n_aug(self):
        return self.system.n + 1

    @property
    def n_desc(self):
        return self.E_d.shape[0]

    def A_at(self, delta):
        """``A~_d(delta)``."""
        d = np.r_[1.0, np.asarray(delta, dtype=float).reshape(self.system.k)]
        return np.tensordot(d, self.A_terms, axes=1)

    def vertex_matrices(self):
        """``(A~_d at every vertex (V, N, N), B~_d, vertices (V, k))``."""
        verts = self.system.vertices
        A = self.A_terms[0][None] + np.einsum("vi,ijk->vjk", verts, self.A_terms[1:])
        return A, self.B_d, verts

    def vertex_label(self, delta):
        """``"name=value,..."`` of a vertex, for the names of LMI blocks."""
        return ",".join(f"{s}={v:.4g}" for s, v in zip(self.system.names, delta))

    def eliminate(self, delta):
        """The algebraic variables as ``a = F x~ + G u`` at ``delta``: returns ``(F, G)``."""
        A_d, m = self.A_at(delta), self.n_aug
        A22 = A_d[m:, m:]
        if A22.size == 0:
            return np.zeros((0, m)), np.zeros((0, 1))
        return -np.linalg.solve(A22, A_d[m:, :m]), -np.linalg.solve(A22, self.B_d[m:])


def redundant_descriptor_form(system):
    """The redundant descriptor form of eqs. (2)-(3) of ``system`` (module notes).

    Parameters
    ----------
    system : AffineDescriptorSystem

    Returns
    -------
    RedundantDescriptorForm

    Examples
    --------
    >>> import numpy as np
    >>> from jibcrane_core.mathematics.descriptor import (AffineDescriptorSystem,
    ...                                                    redundant_descriptor_form)
    >>> A0 = np.zeros((4, 4)); A0[0, 2] = A0[1, 3] = 1.0
    >>> Ak = np.zeros((4, 4)); Ak[2, :2] = [-1.0, 1.0]; Ak[3, :2] = [1.0, -1.0]
    >>> system = AffineDescriptorSystem(np.eye(4), [A0, Ak], [[0], [0], [1], [0]],
    ...                                 [[0, 1, 0, 0]], [(0.5, 2.0)])
    >>> form = redundant_descriptor_form(system)
    >>> form.kinematic, form.n_desc          # x = [x1, x2, v1, v2], z, v1', v2'
    ((0, 1), 7)
    """
    if not isinstance(system, AffineDescriptorSystem):
        raise ValueError(f"system must be an AffineDescriptorSystem, got {type(system).__name__}")
    E, A, B, C = system.E, system.A, system.B, system.C
    n, k, kin = system.n, system.k, system.kinematic
    J = [j for j in range(n) if j not in kin]
    with_us = bool(B[1:].any())
    N = n + 1 + len(J) + int(with_us)
    w = {j: n + 1 + a for a, j in enumerate(J)}  # column of w_j
    A_t = np.zeros((k + 1, N, N))
    B_d = np.zeros((N, 1))
    for i in range(n):  # differential rows
        if i in kin:
            A_t[:, i, :n] = A[:, i]
            if with_us:
                A_t[:, i, N - 1] = B[:, i, 0]
            else:
                B_d[i] = B[0, i]
        else:
            A_t[0, i, w[i]] = 1.0
    A_t[:, n, :n] = -C[:, 0]  # z' = r - y
    for a, j in enumerate(J):  # 0 = A[j] x - E[j, J] w + B[j] u
        row = n + 1 + a
        A_t[:, row, :n] = A[:, j]
        A_t[:, row, n + 1:n + 1 + len(J)] = -E[:, j][:, J]
        if with_us:
            A_t[:, row, N - 1] = B[:, j, 0]
        else:
            B_d[row] = B[0, j]
    if with_us:  # 0 = -u_s + u
        A_t[0, N - 1, N - 1] = -1.0
        B_d[N - 1] = 1.0
    E_d = np.diag(np.r_[np.ones(n + 1), np.zeros(N - n - 1)])
    A_t += 0.0  # no negative zeros from -C, -E
    return RedundantDescriptorForm(system, E_d, A_t, B_d, kin)
