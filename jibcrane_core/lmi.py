"""Theorem 1: robust LQ state feedback in the redundant descriptor form, eqs. (5)-(7).

Convention (fixed for the package): ``u = -K x~`` with ``x~ = [xi, gamma, xi', gamma', z]``,
``z' = r - y``, ``y = xi - l gamma``; ``K = [K_x | K_I]``. With this sign of ``z`` a
*negative* ``K_I`` means ``u = ... + |K_I| * integral(r - y)``, as in eq. (11).

The LMI, read with ``He[A] = A^T + A`` and the closed loop ``A~_d - B~_d K_d``, is

.. math::

    \\begin{bmatrix} He[A_v X_d - B Y_d] & X_d^T Q^{1/2} & Y_d^T R^{1/2} \\\\
    Q^{1/2} X_d & -I & 0 \\\\ R^{1/2} Y_d & 0 & -1 \\end{bmatrix} < 0 \\quad (5)

at every vertex ``A_v`` of the box of eq. (29), ``X_d = [[X11, 0], [X21, X22]]``,
``Y_d = [Y, 0]`` (6), ``[[Z, I], [I, X11]] > 0`` and ``min trace Z`` (7); ``K = Y X11^-1``.
Pre/post-multiplying (5) by ``X_d^-T``/``X_d^-1`` gives the descriptor Lyapunov inequality
for ``V = x^T X11^-1 x`` with ``V' <= -(x_d^T Q x_d + u^T R u)``, so
``J <= x~(0)^T X11^-1 x~(0)`` and ``trace Z >= trace X11^-1`` bounds the cost averaged over
``x~(0) ~ N(0, I)``. Because ``V`` does not depend on ``theta`` the bound also holds while
``(l, l', l'')`` moves inside the box (quadratic stability).

Why the literal problem is ill posed, and what is solved instead
-----------------------------------------------------------------
* The optimum is not attained: at a frozen point the LMI reproduces the Riccati cost only in
  the limit ``X22 -> 0`` (the (2,2) block ``He[A22 X22]`` must vanish), and at the optimum
  (5) and (7) are singular. An interior-point solver chases a boundary point with a zero
  block and stalls or stops early. We therefore require a *margin*: (5) ``<= -eps I`` and
  (7) ``>= eps I``. This makes the optimum attained and interior to the strict LMI, and
  costs ``O(eps)`` in the bound.
* The data span many decades (``k_t/M ~ 17``, Riccati ``P`` entries from ~2 to ~1400,
  a closed-loop pole near -1700). The problem is solved in scaled coordinates
  ``x~_d = T x^_d``, rows scaled by ``D`` (``D_1 = T_1^-1`` keeps ``E~_d``), chosen so that
  the nominal Riccati matrix has unit diagonal and the algebraic rows have unit size.
  This is a congruence of (5) and (7) (``X_d = T X^_d D^-1``, ``Y_d = Y^_d D^-1``), so the
  feasible sets and ``K`` are the same in exact arithmetic; only the conditioning changes.
  The same congruence shows that scaling the algebraic rows (e.g. ``m_j, m_p, k_t`` jointly)
  cannot change the optimal ``K``.
* LMI (5) is compiled in a *lifted* form: its cost rows ``C = [Q^{1/2} X_d; R^{1/2} Y_d]``
  are the same at every vertex, and (5) is ``He[A_v X_d - B Y_d] + C^T C < 0`` (Schur
  complement), so one symmetric ``S`` with ``[[S, C^T], [C, I]] >= 0`` and
  ``He[A_v X_d - B Y_d] + diag(S, 0) < 0`` at the vertices describes exactly the same
  ``(X_d, Y_d)``. ``C`` has zero acceleration columns unless ``Q`` weights an acceleration,
  so ``S`` is 5x5 and Clarabel sees eight 7x7 blocks and one 11x11 block instead of eight
  13x13 ones (15x15 literally; rows of zero weight are dropped either way): about half
  the time, with ``K`` and the bound within ~2e-5 of the literal program (a test). A
  frozen box (one vertex) keeps the per-vertex form. If Clarabel does not reach
  ``optimal`` on the compiled program, the literal 15x15 one is solved instead.
  Certification always evaluates the literal 15x15 LMI (5) in the paper's coordinates.
* Clarabel is called directly on the conic data of cvxpy's parametrised program
  (:class:`_ClarabelProgram`): the same data, settings and status map as
  ``Problem.solve``, re-filled from the Parameters by one matrix-vector product instead
  of cvxpy's per-call reductions. SCS goes through ``Problem.solve``.
* The scaling must fit the weights: fitted to eq. (31) only, a frozen point with
  ``Q = diag(10, 10, 1, 1, 1)``, ``R = 0.1`` missed the Riccati ``K`` by 14 %. A frozen box
  is scaled by the Riccati ``P`` of its own ``Q``/``R`` (exact) and solved once with the
  tie-break in the objective (lossless there, see :func:`_solve_theorem1`). For a robust
  box the weights are first normalised, ``(Q, R) -> (Q/c, R/c)`` with ``c`` from
  :func:`weight_normalisation` (same ``K``, bound divided by ``c``), so that they sit on
  the scale of eq. (31); ``Q^{1/2}`` and ``R^{1/2}`` are cvxpy Parameters of a problem
  scaled once per ``(params, box, margin)`` and compiled once per zero pattern of
  ``Q_diag``, so a new ``Q``/``R`` is a re-solve only: one Clarabel solve of ~15
  iterations (~25 ms, >90 % of the time).
* No tie-break for a robust box. Step 1 (``min trace Z`` with the margin) has a
  reproducible optimum: its ``K`` agrees to <= 5e-5 between the lifted and the literal
  program and between margins 1e-5 and 3e-6 (23 plants and weights). An optional step 2
  (``refine_rel > 0``) minimises the balanced ``trace(Z^)`` within ``(1 + refine_rel)`` of
  the bound; it moves ``K`` along the flat valley of the optimum by an amount set by
  ``refine_rel`` itself (1.4 % between 1e-5 and 1e-4, 4.6 % at 1e-3), so it is not the
  default. It is more robust to poor coordinates (when the pilot scaling fails, the step-1
  ``K`` moves by ~2 %, the tie-break ``K`` by ~0.2 %), which is why chapter 7's plant fit
  uses it. The default before this change was step 1 + step 2 with ``refine_rel = 1e-4``.

Every solve is certified: each vertex LMI (5), LMI (7) and ``X11 > 0`` are evaluated with
numpy at the returned point, both in the scaled coordinates (margin beyond the solver
tolerance) and in the paper's coordinates (strict sign), see :func:`certify_lmis`.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from .model import (
    N_AUG,
    N_DESC,
    augmented_state_space,
    descriptor_affine_terms,
    descriptor_matrices,
)
from .validation import check_nonnegative, check_positive, check_vector

__all__ = [
    "PAPER_K",
    "PAPER_Q_DIAG",
    "DEFAULT_MARGIN",
    "TIEBREAK_REFINE_REL",
    "LMICertificationError",
    "lmi_margins",
    "certify_lmis",
    "SynthesisInfo",
    "RobustLQResult",
    "validate_weights",
    "theorem1_lmi_blocks",
    "robust_lq_gain",
    "reduced_lq_weights",
    "weight_normalisation",
    "frozen_lqr",
    "closed_loop_matrix",
    "closed_loop_poles",
    "frozen_lq_cost",
    "rope_sweep_profile",
    "ltv_closed_loop_response",
]

#: Eq. (32), in the package convention u = -K x~ (the paper's own).
PAPER_K = np.array([0.1127, 0.2957, 0.1228, 0.1327, -0.0236])
PAPER_K.setflags(write=False)
#: Eq. (31): Q over the descriptor state [xi, gamma, xi', gamma', z, xi'', gamma''].
PAPER_Q_DIAG = (2000.0, 500.0, 100.0, 100.0, 100.0, 0.0, 0.0)
#: Margin required of (5) and (7) in the scaled coordinates (see module notes).
DEFAULT_MARGIN = 1e-5
#: Relative slack on the step-1 bound allowed to the optional tie-break step of a robust box
#: (``refine_rel``; off by default, see :func:`robust_lq_gain`; chapter 7's fit uses it).
TIEBREAK_REFINE_REL = 1e-4
#: Weight of the balanced trace(Z^)/m beside trace Z for a frozen box (lossless there).
FROZEN_TIEBREAK = 1.0

_CLARABEL_DEFAULTS = {
    # 1e-8: two decades below the certified scaled margin (DEFAULT_MARGIN / 10); at 1e-9
    # the tie-break step of a robust box often ends "AlmostSolved" (optimal_inaccurate)
    # one iteration short, its residuals at the floating-point floor.
    "tol_gap_abs": 1e-8,
    "tol_gap_rel": 1e-8,
    "tol_feas": 1e-8,
    "tol_ktratio": 1e-7,
    "max_iter": 200,
    # Clarabel's default here is faer with 2 threads; for KKT systems of a few hundred
    # rows the single-threaded QDLDL is ~1.5x faster (and leaves the other core to a
    # sweep worker).
    "direct_solve_method": "qdldl",
}
#: Tighter tolerances for a frozen box (one vertex, the Riccati oracle: there the tie-break
#: is in the one objective and K's agreement with control.lqr degrades from ~4e-4 to ~2e-3,
#: worst of 68 cases, at 1e-8) and for the pilot solve that sets a robust box's scaling.
_CLARABEL_TIGHT = {"tol_gap_abs": 1e-9, "tol_gap_rel": 1e-9, "tol_feas": 1e-9}
_PAPER_COORD_REL_TOL = 100 * np.finfo(float).eps
_SCS_DEFAULTS = {"eps_abs": 1e-7, "eps_rel": 1e-7, "max_iters": 100_000}


# --------------------------------------------------------------------------------------
# Certification (shared with eq. (15) and Theorem 2 in jibcrane_core.adaptive)
# --------------------------------------------------------------------------------------
class LMICertificationError(RuntimeError):
    """An LMI solve that cannot be handed on: bad solver status or failed numpy check.

    Attributes
    ----------
    status : str
        Solver status (``"optimal"`` when the solver was satisfied but numpy was not),
        ``"infeasible"``, ``"solver_error"``, ...
    margins : dict
        Signed margins found (see :func:`lmi_margins`); for an infeasible problem the
        best achievable margin of the normalised stabilisation LMI under ``"best_margin"``.
    """

    def __init__(self, status, margins, message):
        self.status = status
        self.margins = dict(margins or {})
        super().__init__(f"[{status}] {message}")


def _as_symmetric(name, M):
    M = np.asarray(M, dtype=float)
    if M.ndim != 2 or M.shape[0] != M.shape[1]:
        raise ValueError(f"LMI block {name!r} must be a square matrix, got shape {M.shape}")
    if not np.all(np.isfinite(M)):
        raise ValueError(f"LMI block {name!r} has non-finite entries")
    scale = max(1.0, np.abs(M).max())
    if np.abs(M - M.T).max() > 1e-9 * scale:
        raise ValueError(f"LMI block {name!r} is not symmetric (assembly error)")
    return 0.5 * (M + M.T)


def lmi_margins(blocks, required_sign=-1):
    """Signed margins of LMI blocks: ``-lambda_max`` for ``< 0`` and ``lambda_min`` for ``> 0``.

    Parameters
    ----------
    blocks : dict[str, array_like]
        Symmetric left-hand sides evaluated at a candidate point.
    required_sign : {-1, +1} or dict[str, int]
        ``-1``: the block must be negative definite; ``+1``: positive definite. A dict gives
        the sign per block.

    Returns
    -------
    dict[str, float]
        For each block the distance of its extreme eigenvalue into the required side:
        positive means satisfied strictly (``-lambda_max(M)`` for ``M < 0``,
        ``lambda_min(M)`` for ``M > 0``).
    """
    return _margins_and_norms(blocks, required_sign)[0]


def _margins_and_norms(blocks, required_sign):
    """:func:`lmi_margins` and the spectral norms (``max |eig|``) from the same eigenvalues."""
    out, norms = {}, {}
    for name, M in blocks.items():
        sign = required_sign[name] if isinstance(required_sign, dict) else required_sign
        if sign not in (-1, 1):
            raise ValueError(f"required_sign for {name!r} must be -1 or +1, got {sign!r}")
        eig = np.linalg.eigvalsh(_as_symmetric(name, M))
        out[name] = float(-eig[-1]) if sign < 0 else float(eig[0])
        norms[name] = float(max(-eig[0], eig[-1]))
    return out, norms


def certify_lmis(blocks, required_sign=-1, tol=1e-9, *, rel_tol=0.0, status="optimal",
                 context="", equilibrate=False):
    """Check LMIs at a solver's point with numpy; return margins or raise.

    A block passes when its margin (see :func:`lmi_margins`) exceeds
    ``max(tol, rel_tol * ||M||_2)``: strictly inside the cone by more than the solver's
    tolerance, not merely "feasible to tolerance".

    Parameters
    ----------
    blocks : dict[str, array_like]
        Left-hand sides of the LMIs at the returned point.
    required_sign : {-1, +1} or dict[str, int]
        Required sign per block (``-1``: ``< 0``).
    tol : float
        Absolute margin required.
    rel_tol : float
        Margin required relative to the block's spectral norm.
    status : str
        Solver status, carried into the error.
    context : str
        Text prefixed to the error message (which problem).
    equilibrate : bool
        Decide on the diagonally equilibrated block ``D M D``, ``D = |diag M|^{-1/2}``: a
        congruence, so the same LMI (Sylvester's law of inertia), but its eigenvalues are
        resolved to ``~eps`` of an O(1) norm instead of ``eps ||M||``. Needed for blocks
        graded over many decades (the paper's coordinates, where raw eigenvalue margins
        sink below floating-point resolution). The raw margins are still returned.

    Returns
    -------
    dict[str, float]
        Signed margins (positive = strictly satisfied).

    Raises
    ------
    LMICertificationError
        If any block misses its required margin; carries ``status`` and all margins.
    """
    margins, norms = _margins_and_norms(blocks, required_sign)
    tested = margins
    if equilibrate:
        scaled = {}
        for name, M in blocks.items():
            M = _as_symmetric(name, M)
            d = np.sqrt(np.abs(np.diag(M)))
            d[d == 0.0] = 1.0
            scaled[name] = M / d[:, None] / d[None, :]
        tested, norms = _margins_and_norms(scaled, required_sign)
    failed = []
    for name in blocks:
        need = max(tol, rel_tol * norms[name])
        if not tested[name] > need:
            what = "equilibrated margin" if equilibrate else "margin"
            failed.append(f"{name}: {what} {tested[name]:.3e} <= required {need:.1e}")
    if failed:
        prefix = f"{context}: " if context else ""
        raise LMICertificationError(
            status, margins, prefix + "LMI certification failed: " + "; ".join(failed)
        )
    return margins


# --------------------------------------------------------------------------------------
# Result records
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SynthesisInfo:
    """How a Theorem 1 solution was obtained and how well it is certified.

    ``margins`` are signed (positive = strict) per block in the paper's coordinates,
    ``scaled_margins`` the same blocks in the solver's scaled coordinates; ``lmi_margin``
    is ``-min(margins)``, i.e. the largest eigenvalue over all LMI left-hand sides written
    as ``... < 0`` (so it is negative for a certified point). ``phase_times_s`` splits the
    time per step (``"bound"``, ``"refine"``: conic-data refill, Clarabel setup and
    iterations, unpacking; or the whole ``Problem.solve``) plus the numpy certification.
    ``weight_scale`` is the ``c`` of :func:`weight_normalisation` (the solver saw
    ``Q/c``, ``R/c``; ``bound_step1`` and every returned matrix are for ``Q``, ``R``).
    """

    solver: str
    settings: dict
    status: str
    iterations: int | None
    solve_time_s: float
    setup_time_s: float
    margins: dict
    scaled_margins: dict
    lmi_margin: float
    design_margin: float
    trace_X11_inv: float
    bound_step1: float
    refine_rel: float
    refined: bool
    weight_scale: float = 1.0
    phase_times_s: dict = field(default_factory=dict)


@dataclass(frozen=True)
class RobustLQResult:
    """Result of :func:`robust_lq_gain`: ``K`` (``u = -K x~``), the cost bound and the LMI point."""

    K: np.ndarray
    cost_bound: float
    X11: np.ndarray
    X21: np.ndarray
    X22: np.ndarray
    Y: np.ndarray
    Z: np.ndarray
    info: SynthesisInfo

    @property
    def K_x(self):
        """State-feedback part ``[K_xi, K_gamma, K_xi', K_gamma']`` of eq. (8)."""
        return self.K[:4].copy()

    @property
    def K_I(self):
        """Integral gain of eq. (8) (``u`` contains ``-K_I z``, ``z' = r - y``)."""
        return float(self.K[4])

    @property
    def P(self):
        """Lyapunov matrix ``X11^-1`` of ``V = x~^T X11^-1 x~``."""
        return np.linalg.inv(self.X11)


# --------------------------------------------------------------------------------------
# Theorem 1
# --------------------------------------------------------------------------------------
def validate_weights(Q_diag, R):
    """Check the LQ weights of eq. (31); return ``(Q_diag as (7,) array, R as float)``."""
    q = check_vector("Q_diag", Q_diag, N_DESC, nonnegative=True)
    r = check_positive("R", R)
    if not np.any(q[:N_AUG] > 0):
        raise ValueError("Q_diag must weight at least one of the first 5 states (all are 0)")
    return q, r


def _box_vertices_A(params, box):
    """``A~_d`` at every vertex, built from the affine split (30)."""
    E_d, A0, A_i, B_d = descriptor_affine_terms(params)
    verts = np.asarray(box.vertices, dtype=float)
    A_v = A0[None] + np.einsum("vi,ijk->vjk", verts, A_i)
    return E_d, A_v, B_d, verts


def _lmi5_numpy(A, B, Xd, Yd, q_sqrt, r_sqrt, T=None):
    n = A.shape[0]
    M = A @ Xd - B @ Yd
    QX = q_sqrt[:, None] * (Xd if T is None else T @ Xd)
    RY = r_sqrt * Yd
    top = np.hstack([M + M.T, QX.T, RY.T])
    mid = np.hstack([QX, -np.eye(n), np.zeros((n, 1))])
    bot = np.hstack([RY, np.zeros((1, n)), -np.ones((1, 1))])
    return np.vstack([top, mid, bot])


def theorem1_lmi_blocks(params, box, Q_diag, R, X11, X21, X22, Y, Z):
    """Left-hand sides of LMIs (5) (every vertex), (7) and ``X11`` at a given point.

    Evaluated with numpy in the paper's coordinates; for :func:`certify_lmis`.

    Returns
    -------
    blocks : dict[str, ndarray]
        ``"lmi5[l=..,ld=..,ldd=..]"`` per vertex (must be ``< 0``), ``"lmi7"`` (the Schur
        complement ``Z - X11^-1`` of LMI (7)) and ``"X11"`` (must be ``> 0``).
    required_sign : dict[str, int]
    """
    q, r = validate_weights(Q_diag, R)
    _, A_v, B_d, verts = _box_vertices_A(params, box)
    Xd = np.block([[X11, np.zeros((N_AUG, 2))], [X21, X22]])
    Yd = np.hstack([np.atleast_2d(Y), np.zeros((1, 2))])
    blocks, sign = {}, {}
    for A, th in zip(A_v, verts):
        name = f"lmi5[l={th[0]:.4g},ld={th[1]:.4g},ldd={th[2]:.4g}]"
        blocks[name] = _lmi5_numpy(A, B_d, Xd, Yd, np.sqrt(q), np.sqrt(r))
        sign[name] = -1
    # LMI (7), [[Z, I], [I, X11]] > 0, is evaluated through its Schur complement
    # Z - X11^-1 > 0 (equivalent when X11 > 0, itself a block below). In the paper's
    # coordinates the 10x10 block is hopelessly graded: its smallest eigenvalue is ~1e-14 of
    # its norm (below floating-point resolution as soon as Q is scaled up), while the Schur
    # complement keeps a relative margin ~1e-7.
    X11 = np.asarray(X11, dtype=float)
    try:
        X11_inv = scipy.linalg.cho_solve(scipy.linalg.cho_factor(X11), np.eye(N_AUG))
    except np.linalg.LinAlgError:  # X11 not positive definite: its own block fails below
        X11_inv = np.linalg.pinv(X11)
    blocks["lmi7"] = np.asarray(Z, dtype=float) - 0.5 * (X11_inv + X11_inv.T)
    sign["lmi7"] = 1
    blocks["X11"] = X11
    sign["X11"] = 1
    return blocks, sign


def reduced_lq_weights(params, theta, Q_diag, R):
    """Reduced (5-state) LQ weights equivalent to the descriptor ``Q``, ``R`` at ``theta``.

    Eliminating ``x2 = [xi'', gamma''] = F x~ + G u`` from ``x_d^T Q x_d + R u^2`` gives
    ``x~^T (Q1 + F^T Q2 F) x~ + 2 x~^T F^T Q2 G u + u^T (R + G^T Q2 G) u``.

    Returns
    -------
    A, B, Qr, Rr, Nr : ndarray
        For ``control.lqr(A, B, Qr, Rr, Nr)``.
    """
    q, r = validate_weights(Q_diag, R)
    _, A_d, B_d = descriptor_matrices(params, theta)
    A21, A22, B2 = A_d[N_AUG:, :N_AUG], A_d[N_AUG:, N_AUG:], B_d[N_AUG:]
    F = -np.linalg.solve(A22, A21)
    G = -np.linalg.solve(A22, B2)
    Q1, Q2 = np.diag(q[:N_AUG]), np.diag(q[N_AUG:])
    A, B, _, _ = augmented_state_space(params, theta)
    return A, B, Q1 + F.T @ Q2 @ F, np.array([[r]]) + G.T @ Q2 @ G, F.T @ Q2 @ G


def frozen_lqr(params, theta, Q_diag=PAPER_Q_DIAG, R=1.0):
    """Riccati LQR of the reduced 5-state model at a frozen ``theta`` (the oracle).

    Returns
    -------
    K : (5,) ndarray
        ``u = -K x~``.
    P : (5, 5) ndarray
        Riccati solution; the optimal cost is ``x~(0)^T P x~(0)``.
    """
    import control

    A, B, Qr, Rr, Nr = reduced_lq_weights(params, theta, Q_diag, R)
    K, P, _ = control.lqr(A, B, Qr, Rr, Nr)
    return np.asarray(K).reshape(-1), np.asarray(P)


@dataclass
class _CompiledProblem:
    problem: object
    refine_problem: object
    gamma_cap: object
    W_paper: np.ndarray
    variables: dict
    q_param: object
    r_param: object
    T1: np.ndarray
    t2: np.ndarray
    d2: np.ndarray
    sigma_u: float
    T: np.ndarray
    A_hat: np.ndarray
    B_hat: np.ndarray
    tiebreak: object = None
    frozen: bool = False
    rows: tuple = ()
    lifted: bool = False
    programs: dict = field(default_factory=dict)
    phase_times: dict = field(default_factory=dict)


_PROBLEM_CACHE: dict = {}
_ALL_ROWS = tuple(range(N_DESC))
#: Compile LMI (5) with only the rows of ``Q^{1/2} X_d`` whose weight is non-zero (13x13
#: instead of 15x15 for eq. (31)); the literal 15x15 problem is the fallback.
_REDUCED_ROWS = True
#: Compile LMI (5) in the lifted form (one ``S >= C^T C`` shared by the vertices, see
#: :func:`_build_problem`); ``False`` gives the per-vertex blocks of the literal LMI (5).
_LIFTED = True
#: Call Clarabel on the conic data of cvxpy's parametrised program directly (see
#: :class:`_ClarabelProgram`) instead of through ``Problem.solve``.
_DIRECT_CLARABEL = True


def _algebraic_scaling(params, theta0, T1):
    """``(t2, d2)``: scales of the acceleration variables and of the algebraic rows.

    The margin on the algebraic block costs ~ ``margin * ||A^12 A^22^-1||^2`` (Schur
    complement of the (2,2) block), and ``A^12 A^22^-1 = T1^-1 A12 A22^-1 D2^-1``: ``d2``
    makes its columns unit, then ``t2`` makes ``A^22 = D2 A22 T2`` of unit size.
    """
    _, A_d, _ = descriptor_matrices(params, theta0)
    A22 = A_d[N_AUG:, N_AUG:]
    d2 = np.linalg.norm(np.linalg.solve(T1, A_d[:N_AUG, N_AUG:]) @ np.linalg.inv(A22), axis=0)
    d2 = np.maximum(d2, 1e-12)
    t2 = 1.0 / np.abs(d2[:, None] * A22).max(axis=0)
    return t2, d2


def _sym_sqrt(M, inverse=False):
    from scipy.linalg import eigh

    w, V = eigh(0.5 * (M + M.T))
    w = 1.0 / np.sqrt(w) if inverse else np.sqrt(w)
    return (V * w[None, :]) @ V.T


def _scaling_from_P(params, theta0, P):
    """Scaling ``(T1, t2, d2)`` that makes the Lyapunov matrix ``P`` the identity."""
    T1 = _sym_sqrt(P, inverse=True)
    return (T1, *_algebraic_scaling(params, theta0, T1))


def _compile(params, box, margin, q, r, literal=False, scaling_weights=None):
    """Scaled cvxpy problem for ``(params, box, margin)`` and the weights ``q``, ``r``.

    The state scaling ``T1`` makes the scaled Lyapunov matrix the identity at (an estimate
    of) the optimum, so the margin ``eps I`` and the tie-break weigh all directions alike:

    * frozen box (one vertex): ``T1 = P^-1/2`` from the Riccati LQR at this ``Q``/``R``
      (exact: it *is* the optimum), rebuilt whenever ``Q``/``R`` change (cheap: one
      Riccati equation and a one-vertex problem);
    * robust box: the frozen Riccati ``P`` at the box centre first, then
      ``T1 = X11_pilot^{1/2}`` from a pilot solve with eq. (31) weights (the robust ``P``
      differs from the frozen one by a factor ~10 and in shape), see
      :func:`_robust_scaling`. Cached per ``(params, box, margin)`` and reused for new
      ``Q``/``R`` (a parameter re-solve); if that solve fails for weights far from
      eq. (31), :func:`robust_lq_gain` retries once with the pilot at the caller's weights
      (``scaling_weights``). Re-scaling from the step-1 point of the new
      weights was measured and does not make a failing tie-break step succeed, so it is
      not done.

    The problem is compiled for the zero pattern of ``q`` (:data:`_REDUCED_ROWS`): the rows
    of ``Q^{1/2} X_d`` with zero weight are identically zero, and with their ``-1`` diagonal
    they only add a constant block to LMI (5), so they are left out. A robust box is
    compiled in the lifted form (:data:`_LIFTED`, see :func:`_build_problem`).
    ``literal=True`` gives the literal 15x15 per-vertex program (the fallback). The non-zero
    weights stay cvxpy Parameters; a new pattern is a new compiled problem.
    """
    centre = box.bounds.mean(axis=1)
    theta0 = (centre[0], 0.0, 0.0)
    frozen = len(box.vertices) == 1
    rows = _weighted_rows(q) if _REDUCED_ROWS and not literal else _ALL_ROWS
    # The lifted form pays off when vertices share S; a frozen box has one vertex.
    lifted = _LIFTED and not literal and not frozen
    key = (params, box, float(margin), rows, lifted) + ((tuple(q), float(r)) if frozen else ())
    if scaling_weights is not None and not frozen:
        key += ("scaled for", tuple(np.asarray(scaling_weights[0], float)), float(scaling_weights[1]))
    if key in _PROBLEM_CACHE:
        return _PROBLEM_CACHE[key]
    if frozen:
        _, P0 = frozen_lqr(params, theta0, q, r)
        cpb = _build_problem(params, box, margin, *_scaling_from_P(params, theta0, P0),
                             rows=rows, lifted=lifted)
        cpb.frozen = True
    else:
        cpb = _build_problem(params, box, margin,
                             *_robust_scaling(params, box, margin, scaling_weights), rows=rows,
                             lifted=lifted)
    _cache_put(_PROBLEM_CACHE, key, cpb, 16)  # ~20-50 MB per compiled problem: bounded
    return cpb


def _weighted_rows(q):
    """Indices of the non-zero entries of ``Q_diag``: the rows of ``Q^{1/2} X_d`` kept."""
    return tuple(int(i) for i in np.flatnonzero(np.asarray(q) > 0))


def _cache_put(cache, key, value, cap):
    if len(cache) >= cap:  # FIFO
        cache.pop(next(iter(cache)))
    cache[key] = value


_SCALING_CACHE: dict = {}


def _robust_scaling(params, box, margin, weights=None):
    """``(T1, t2, d2)`` for a robust box: ``T1 = X11_pilot^{1/2}`` (see :func:`_compile`).

    The pilot is the full (unreduced) problem with ``weights = (q, r)`` (default eq. (31)),
    scaled by the frozen Riccati ``P`` at the box centre; if it fails, that frozen scaling
    is kept.
    """
    q_pilot, r_pilot = (np.asarray(PAPER_Q_DIAG, dtype=float), 1.0) if weights is None \
        else (np.asarray(weights[0], dtype=float), float(weights[1]))
    key = (params, box, float(margin), tuple(q_pilot), r_pilot)
    if key in _SCALING_CACHE:
        return _SCALING_CACHE[key]
    centre = box.bounds.mean(axis=1)
    theta0 = (centre[0], 0.0, 0.0)
    _, P0 = frozen_lqr(params, theta0, q_pilot, r_pilot)
    scaling = _scaling_from_P(params, theta0, P0)
    # The literal program, so the coordinates do not depend on the formulation flags.
    pilot = _build_problem(params, box, margin, *scaling, rows=_ALL_ROWS, lifted=False)
    pilot.q_param.value = np.sqrt(q_pilot)
    pilot.r_param.value = np.sqrt(r_pilot)
    pilot.tiebreak.value = 0.0
    try:
        status, _ = _solve_step(pilot.problem, "CLARABEL",
                                {**_CLARABEL_DEFAULTS, **_CLARABEL_TIGHT}, "pilot")
    except LMICertificationError:
        status = "solver_error"
    # The pilot only sets coordinates (the final answer is certified on its own), so an
    # "optimal_inaccurate" point is good enough if its X11 is positive definite; falling
    # back to the frozen scaling instead cost ~1 % of the bound (e.g. plant x10).
    X11 = pilot.variables["X11"].value if status in ("optimal", "optimal_inaccurate") else None
    if X11 is not None and np.all(np.isfinite(X11)):
        X11 = pilot.T1 @ X11 @ pilot.T1.T
        X11 = 0.5 * (X11 + X11.T)
        if np.linalg.eigvalsh(X11)[0] > 0:
            scaling = _scaling_from_P(params, theta0, np.linalg.inv(X11))
    _cache_put(_SCALING_CACHE, key, scaling, 64)
    return scaling


def _lifted_cost_columns(rows):
    """Columns of ``C = [Q^{1/2} X_d; R^{1/2} Y_d]`` that can be non-zero (lifted form).

    ``X_d``'s first block row is ``[X11, 0]`` and ``Y_d = [Y, 0]``, so ``C`` has zero
    acceleration columns unless ``Q`` weights an acceleration row.
    """
    return N_AUG if max(rows) < N_AUG else N_DESC


def _build_problem(params, box, margin, T1, t2, d2, su=1.0, rows=None, lifted=None):
    import cvxpy as cp

    lifted = _LIFTED if lifted is None else lifted
    _, A_v, B_d, _ = _box_vertices_A(params, box)
    m, n = N_AUG, N_DESC
    T = np.zeros((n, n))
    T[:m, :m], T[m:, m:] = T1, np.diag(t2)
    D = np.zeros((n, n))
    D[:m, :m], D[m:, m:] = np.linalg.inv(T1), np.diag(d2)
    A_hat = np.einsum("ij,vjk,kl->vil", D, A_v, T)
    B_hat = D @ B_d * su
    X11 = cp.Variable((m, m), symmetric=True, name="X11")
    X21 = cp.Variable((2, m), name="X21")
    X22 = cp.Variable((2, 2), name="X22")
    Y = cp.Variable((1, m), name="Y")
    Z = cp.Variable((m, m), symmetric=True, name="Z")
    variables = {"X11": X11, "X21": X21, "X22": X22, "Y": Y, "Z": Z}
    rows = list(range(n)) if rows is None else list(rows)
    k = len(rows)
    q_par = cp.Parameter(k, nonneg=True, name="q_sqrt")
    r_par = cp.Parameter(nonneg=True, name="r_sqrt_scaled")
    Xd = cp.bmat([[X11, np.zeros((m, 2))], [X21, X22]])
    Yd = cp.hstack([Y, np.zeros((1, 2))])
    # Q^{1/2} X_d W = Q^{1/2} T X^_d: Q stays diagonal in the paper's coordinates.
    # Only the rows of non-zero weight: the others are identically zero (with their -1
    # diagonal they only add decoupled directions to the cone).
    QX = cp.multiply(cp.reshape(q_par, (k, 1), order="F") @ np.ones((1, n)), (T @ Xd)[rows, :])
    RY = r_par * Yd
    cons = []
    if lifted:
        # LMI (5) is [[He M_v, C^T], [C, -I]] < 0 with C = [Q^1/2 X_d; R^1/2 Y_d] the same at
        # every vertex, i.e. He M_v + C^T C < 0. One S >= C^T C (a Schur complement) serves
        # all vertices: exactly the same feasible set in (X_d, Y_d), with 8 blocks of 7x7
        # and one of (s + k + 1) instead of 8 of (7 + k + 1).
        s_cols = _lifted_cost_columns(rows)
        S = cp.Variable((s_cols, s_cols), symmetric=True, name="S")
        variables["S"] = S
        C = cp.vstack([QX[:, :s_cols], RY[:, :s_cols]])
        cons.append(cp.bmat([[S, C.T], [C, np.eye(k + 1)]]) >> margin * np.eye(s_cols + k + 1))
        S_full = S if s_cols == n else cp.bmat(
            [[S, np.zeros((m, n - m))], [np.zeros((n - m, m)), np.zeros((n - m, n - m))]])
        for A in A_hat:
            M = A @ Xd - B_hat @ Yd
            cons.append(M + M.T + S_full << -margin * np.eye(n))
    else:
        for A in A_hat:
            M = A @ Xd - B_hat @ Yd
            lmi = cp.bmat(
                [
                    [M + M.T, QX.T, RY.T],
                    [QX, -np.eye(k), np.zeros((k, 1))],
                    [RY, np.zeros((1, k)), -np.ones((1, 1))],
                ]
            )
            cons.append(lmi << -margin * np.eye(n + k + 1))
    # (7) in scaled coordinates: Z^ >= X^11^-1, Z = T1^-T Z^ T1^-1 (a congruence).
    cons.append(cp.bmat([[Z, np.eye(m)], [np.eye(m), X11]]) >> margin * np.eye(2 * m))
    # trace Z = trace(W Z^) with W = T1^-1 T1^-T = P_nom; normalised by its trace.
    W = np.linalg.inv(T1) @ np.linalg.inv(T1).T
    W_paper = W / np.trace(W)
    # Objective: trace Z (normalised) + tiebreak * balanced trace(Z^)/m. At a frozen point
    # both terms have the Riccati P as minimiser, so any weight is lossless there and a
    # weight of 1 pins K in one solve (see the step-2 note below for why it is needed).
    tiebreak = cp.Parameter(nonneg=True, name="tiebreak")
    prob = cp.Problem(cp.Minimize(cp.trace(W_paper @ Z) + tiebreak * cp.trace(Z) / m), cons)
    # Optional step 2 (tie-break, refine_rel > 0): among points within (1 + rho) of the
    # step-1 bound, minimise the balanced trace(Z^) = trace(P_nom^-1 P). The cost is flat
    # along the gain of the fast (~-1e3 rad/s) mode; step 2 selects a point of that valley
    # that depends on rho (see the module notes), so it is off by default.
    gamma_cap = cp.Parameter(nonneg=True, name="gamma_cap")
    refine = cp.Problem(cp.Minimize(cp.trace(Z) / m),
                        cons + [cp.trace(W_paper @ Z) <= gamma_cap])
    compiled = _CompiledProblem(
        prob, refine, gamma_cap, W_paper, variables, q_par, r_par,
        T1, t2, d2, su, T, A_hat, B_hat, tiebreak, rows=tuple(rows), lifted=bool(lifted),
    )
    return compiled


def _best_stabilisation_margin(cp_problem, solver, settings):
    """Best margin of the normalised stabilisation LMI ``He[A_v X_d - B Y_d] <= s I``.

    Normalised in the scaled coordinates by ``I <= X11^``, ``trace X11^ <= 5e3`` and entries
    of ``X21^, X22^, Y^`` bounded by 1e4 (the LMI is homogeneous, so this only excludes
    extremely ill-conditioned certificates). ``s < 0`` means a robust quadratically
    stabilising controller of this structure exists (and then Theorem 1 is feasible);
    ``s >= 0`` is reported as infeasibility with this number.
    """
    import cvxpy as cp

    m, n = N_AUG, N_DESC
    X11 = cp.Variable((m, m), symmetric=True)
    X21 = cp.Variable((2, m))
    X22 = cp.Variable((2, 2))
    Y = cp.Variable((1, m))
    s = cp.Variable()
    Xd = cp.bmat([[X11, np.zeros((m, 2))], [X21, X22]])
    Yd = cp.hstack([Y, np.zeros((1, 2))])
    cons = [X11 >> np.eye(m), cp.trace(X11) <= 1e3 * m, cp.abs(X21) <= 1e4,
            cp.abs(X22) <= 1e4, cp.abs(Y) <= 1e4]
    for A in cp_problem.A_hat:
        M = A @ Xd - cp_problem.B_hat @ Yd
        cons.append(M + M.T << s * np.eye(n))
    prob = cp.Problem(cp.Minimize(s), cons)
    try:
        prob.solve(solver=solver, **settings)
    except cp.error.SolverError:
        return float("nan")
    ok = prob.status in ("optimal", "optimal_inaccurate") and s.value is not None
    return float(s.value) if ok else float("nan")


def _solve_step(problem, solver, settings, what, cpb=None):
    """Solve one cvxpy problem; returns ``(cvxpy status, iterations)``.

    With Clarabel and :data:`_DIRECT_CLARABEL`, ``cpb`` given: through the cached
    :class:`_ClarabelProgram` of ``problem`` (same data, settings and status map as
    ``Problem.solve``, without its per-call reductions).
    """
    import cvxpy as cp

    if solver == "CLARABEL" and _DIRECT_CLARABEL and cpb is not None:
        prog = cpb.programs.get(what)
        if prog is None:
            prog = cpb.programs[what] = _ClarabelProgram(problem)
        out = prog.solve(settings, what)
        cpb.phase_times[what] = dict(prog.last_times)
        return out
    t0 = time.perf_counter()
    try:
        problem.solve(solver=solver, **settings)
    except cp.error.SolverError as exc:
        raise LMICertificationError("solver_error", {}, f"{solver} failed ({what} step): "
                                    f"{exc}") from exc
    if cpb is not None:
        cpb.phase_times[what] = {"cvxpy_solve": time.perf_counter() - t0}
    it = getattr(problem.solver_stats, "num_iters", None)
    return problem.status, None if it is None else int(it)


class _ClarabelProgram:
    """Clarabel conic data of a parametrised cvxpy problem, re-filled from its Parameters.

    Built once from ``problem.get_problem_data(cp.CLARABEL)``: the data ``A(p), b(p), c(p)``
    of cvxpy's parametrised cone program are affine in the parameter values ``p``, so they
    are stored as ``base + coefficients @ p`` (one evaluation of cvxpy's
    ``apply_parameters`` per scalar parameter, sparsity kept fixed and checked) and
    re-filled with one small matrix-vector product per solve. Clarabel is then called on
    exactly the data ``Problem.solve`` would pass it; the solution is mapped back to the
    cvxpy Variables by the gather that cvxpy's own ``split_solution`` /
    ``recover_value_for_leaf`` perform (probed once, checked; no per-call validation).
    """

    def __init__(self, problem):
        import cvxpy as cp
        from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import (
            dims_to_solver_cones,
        )

        data, _, _ = problem.get_problem_data(cp.CLARABEL)
        self.problem = problem
        self.pp = data["param_prob"]
        self.cones = dims_to_solver_cones(data["dims"])
        self.parameters = list(problem.parameters())
        self.variables = list(problem.variables())
        current = self._param_vector()
        # Affine decomposition: evaluate at p = 0 and at each unit vector.
        c0, A0, b0 = self._evaluate(np.zeros_like(current))
        self.A_indices, self.A_indptr, self.A_shape = A0.indices, A0.indptr, A0.shape
        cols_A, cols_b, cols_c = [], [], []
        for j in range(current.size):
            e = np.zeros_like(current)
            e[j] = 1.0
            c1, A1, b1 = self._evaluate(e)
            if not (np.array_equal(A1.indices, A0.indices)
                    and np.array_equal(A1.indptr, A0.indptr)):
                raise RuntimeError("cvxpy conic data changed sparsity with a parameter")
            cols_A.append(A1.data - A0.data)
            cols_b.append(b1 - b0)
            cols_c.append(c1 - c0)
        self.A0, self.b0, self.c0 = A0.data, b0, c0
        self.GA = np.array(cols_A).T
        self.Gb = np.array(cols_b).T
        self.Gc = np.array(cols_c).T
        # The solution x maps to each Variable by a gather (cvxpy's split_solution and
        # recover_value_for_leaf copy entries, symmetric ones into both triangles): found
        # once by probing with x = 0, 1, 2, ..., checked with a random x.
        from cvxpy.reductions.cvx_attr2constr import recover_value_for_leaf

        n_x = c0.size
        probe = np.arange(n_x, dtype=float)
        parts = self.pp.split_solution(probe)
        self.gathers = [np.rint(recover_value_for_leaf(v, parts[v.id])).astype(np.intp)
                        for v in self.variables]
        x_test = np.random.default_rng(0).standard_normal(n_x)
        parts = self.pp.split_solution(x_test)
        for v, g in zip(self.variables, self.gathers):
            if not np.array_equal(x_test[g], recover_value_for_leaf(v, parts[v.id])):
                raise RuntimeError(f"cvxpy solution map of {v.name()} is not a gather")
        # The data are affine in p (cvxpy's DPP canonicalisation): check at the values set.
        c_ref, A_ref, b_ref = self._evaluate(current)
        A_fit, b_fit, c_fit = self._data(current)
        scale = max(1.0, np.abs(A_ref.data).max())
        if (np.abs(A_fit.data - A_ref.data).max() > 1e-12 * scale
                or np.abs(b_fit - b_ref).max() > 1e-12 * max(1.0, np.abs(b_ref).max())
                or np.abs(c_fit - c_ref).max() > 1e-12 * max(1.0, np.abs(c_ref).max())):
            raise RuntimeError("cvxpy conic data are not affine in the parameters")

    def _param_vector(self):
        return np.concatenate([np.ravel(np.asarray(p.value, dtype=float), order="F")
                               for p in self.parameters])

    def _evaluate(self, pvec):
        values, k = {}, 0
        for p in self.parameters:
            size = int(np.prod(p.shape)) if p.shape else 1
            values[p.id] = pvec[k:k + size].reshape(p.shape, order="F")
            k += size
        c, _, A, b = self.pp.apply_parameters(values, keep_zeros=True)
        # As cvxpy's ConicSolver.apply: A x + s = b with s in the cones means data -A.
        return np.asarray(c, dtype=float), -A.tocsc(), np.asarray(b, dtype=float)

    def _data(self, pvec):
        import scipy.sparse as sp

        A = sp.csc_matrix((self.A0 + self.GA @ pvec, self.A_indices, self.A_indptr),
                          shape=self.A_shape)
        return A, self.b0 + self.Gb @ pvec, self.c0 + self.Gc @ pvec

    def solve(self, settings, what):
        """Solve at the current Parameter values; set the Variables; ``(status, iters)``."""
        import clarabel
        import scipy.sparse as sp
        from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import CLARABEL

        t0 = time.perf_counter()
        A, b, c = self._data(self._param_vector())
        opts = clarabel.DefaultSettings()
        opts.verbose = False
        for key, value in settings.items():
            try:
                setattr(opts, key, value)
            except (AttributeError, TypeError) as exc:
                raise ValueError(f"unknown or ill-typed Clarabel setting {key!r}") from exc
        n = c.size
        try:
            t1 = time.perf_counter()
            solver = clarabel.DefaultSolver(sp.csc_matrix((n, n)), c, A, b, self.cones, opts)
            t2 = time.perf_counter()
            sol = solver.solve()
            t3 = time.perf_counter()
        except Exception as exc:  # noqa: BLE001 - any solver exception means "no gain"
            raise LMICertificationError("solver_error", {}, f"CLARABEL failed ({what} "
                                        f"step): {exc}") from exc
        status = CLARABEL.STATUS_MAP.get(str(sol.status), "solver_error")
        if status in ("optimal", "optimal_inaccurate"):
            x = np.asarray(sol.x, dtype=float)
            for var, gather in zip(self.variables, self.gathers):
                var.save_value(x[gather])
        self.last_times = {"data": t1 - t0, "clarabel_setup": t2 - t1,
                           "clarabel_solve": t3 - t2, "unpack": time.perf_counter() - t3}
        return status, int(sol.iterations)


def _set_weights(cpb, q, r):
    cpb.q_param.value = np.sqrt(q)[list(cpb.rows)]
    cpb.r_param.value = float(np.sqrt(r) * cpb.sigma_u)


def _bound_value(cpb):
    """Normalised ``trace Z`` at the current point (the step-1 objective without tie-break)."""
    return float(np.trace(cpb.W_paper @ cpb.variables["Z"].value))


def _raise_unsolved(cpb, solver, status, failure):
    """Tell "no robust controller exists" apart from a numerical failure, then raise."""
    # The normalised stabilisation LMI has a negative optimum iff a controller exists.
    best = _best_stabilisation_margin(cpb, "CLARABEL", _CLARABEL_DEFAULTS)
    if status.startswith("infeasible") or (np.isfinite(best) and best >= 0):
        raise LMICertificationError(
            "infeasible",
            {"best_margin": best},
            f"no robust LQ controller for this box ({solver} status {status!r}): the "
            f"best largest eigenvalue of the normalised stabilisation LMI "
            f"He[A_v X_d - B Y_d] over all vertices is {best:.3e} (must be < 0)",
        ) from failure
    raise LMICertificationError(
        status, {"best_margin": best},
        f"{solver} returned status {status!r}; no gain is handed on (the box is robustly "
        f"stabilisable: stabilisation margin {best:.3e})") from failure


def _step1(cpb, solver, settings, tiebreak):
    cpb.tiebreak.value = float(tiebreak)
    try:
        status, iterations = _solve_step(cpb.problem, solver, settings, "bound", cpb)
        failure = None
    except LMICertificationError as exc:
        status, iterations, failure = exc.status, None, exc
    return status, iterations, failure


def _step2(cpb, solver, settings, gamma_step1, refine_rel):
    cpb.gamma_cap.value = gamma_step1 * (1.0 + refine_rel)
    try:
        return _solve_step(cpb.refine_problem, solver, settings, "refine", cpb)
    except LMICertificationError:
        return "solver_error", None


def _solve_theorem1(cpb, params, box, margin, q, r, solver, settings, refine_rel):
    """Bound and tie-break for Theorem 1; returns ``(cpb, status, iters, gamma1, refined)``.

    Frozen box: one solve of ``trace Z + FROZEN_TIEBREAK * trace(Z^)/m`` in the exact
    Riccati scaling (both terms share the minimiser there, so the weight costs nothing).
    Robust box: step 1 (``min trace Z``) and, if ``refine_rel > 0``, step 2 (tie-break
    within ``refine_rel`` of the bound); if step 2 fails, the step-1 point (kept, not
    re-solved) is handed on.
    """
    cpb.phase_times = {}
    _set_weights(cpb, q, r)
    tb = FROZEN_TIEBREAK if cpb.frozen and refine_rel > 0 else 0.0
    status, iterations, failure = _step1(cpb, solver, settings, tb)
    literal = cpb.rows == _ALL_ROWS and not cpb.lifted
    if status != "optimal" and not literal and not status.startswith("infeas"):
        # Same LMI, but a numerically different cone program: try the literal one.
        full = _compile(params, box, margin, q, r, literal=True)
        return _solve_theorem1(full, params, box, margin, q, r, solver, settings, refine_rel)
    if status != "optimal":
        _raise_unsolved(cpb, solver, status, failure)
    if cpb.frozen:
        return cpb, status, iterations, _bound_value(cpb), tb > 0
    gamma_step1 = _bound_value(cpb)
    if refine_rel == 0:
        return cpb, status, iterations, gamma_step1, False
    step1_point = {k: v.value.copy() for k, v in cpb.variables.items()}
    status2, it2 = _step2(cpb, solver, settings, gamma_step1, refine_rel)
    iterations = None if iterations is None or it2 is None else iterations + it2
    if status2 == "optimal":
        return cpb, status2, iterations, gamma_step1, True
    # The tie-break only selects among near-optimal points; without it the step-1
    # optimum is handed on (after the same certification), flagged refined=False.
    warnings.warn(f"Theorem 1 tie-break step: {solver} status {status2!r}; using the "
                  "step-1 optimum", RuntimeWarning, stacklevel=3)
    for k, v in cpb.variables.items():
        v.value = step1_point[k]
    return cpb, status, iterations, gamma_step1, False


def robust_lq_gain(params, box, Q_diag=PAPER_Q_DIAG, R=1.0, *, solver="CLARABEL",
                   margin=DEFAULT_MARGIN, refine_rel=None, certify_tol=None,
                   **solver_opts):
    """Robust LQ gain of Theorem 1, eqs. (5)-(7), over the vertices of the box (29).

    Parameters
    ----------
    params : CraneParameters
    box : UncertaintyBox
        Box of ``(l, l', l'')``; a frozen box (``UncertaintyBox.frozen``) gives the
        single-vertex problem (the Riccati oracle).
    Q_diag : sequence of 7 floats >= 0
        Diagonal of ``Q`` over ``[xi, gamma, xi', gamma', z, xi'', gamma'']`` (eq. 31).
    R : float > 0
    solver : {"CLARABEL", "SCS"}
    margin : float
        Margin required of (5) (``<= -margin I``) and (7) (``>= margin I``) in the scaled
        coordinates; makes the optimum attained (see module notes).
    refine_rel : float, optional
        Robust box: ``> 0`` adds step 2 (tie-break), which may raise the step-1 bound by
        this relative amount while it minimises the balanced trace; default (``None``) and
        ``0``: the step-1 optimum of Theorem 1 itself, one solve. Frozen box: ``> 0`` and
        the default add the balanced trace with weight :data:`FROZEN_TIEBREAK` to the one
        objective (lossless at a frozen point, and what pins the Riccati ``K``); ``0``
        solves ``min trace Z`` alone. See the module notes for why a robust box needs no
        tie-break.
    certify_tol : float, optional
        Margin the numpy check demands of every scaled block; default ``margin / 10``
        (ten times the solver tolerance at least).
    **solver_opts
        Override the explicit solver settings (Clarabel: ``tol_gap_abs``, ``tol_gap_rel``,
        ``tol_feas``, ``tol_ktratio``, ``max_iter``, ``direct_solve_method``, or any other
        Clarabel setting; SCS: ``eps_abs``, ``eps_rel``, ``max_iters``).

    Returns
    -------
    RobustLQResult
        ``K`` with ``u = -K x~``, ``x~ = [xi, gamma, xi', gamma', z]``, ``z' = r - y``;
        ``cost_bound = trace Z`` (``>= trace X11^-1``, the guaranteed cost averaged over
        unit initial states); ``info`` with solver, settings, status, iterations, times
        and the certified margins.

    Raises
    ------
    ValueError
        Bad ``Q_diag``/``R``/``margin``/``solver`` (before any solve).
    LMICertificationError
        Solver status other than ``optimal`` (``infeasible`` carries the best achievable
        stabilisation margin), solver exception, or failed numpy certification.
    """
    q, r = validate_weights(Q_diag, R)
    margin = check_positive("margin", margin)
    frozen = len(box.vertices) == 1
    if refine_rel is None:  # robust: the Theorem 1 optimum itself; frozen: lossless tie-break
        refine_rel = TIEBREAK_REFINE_REL if frozen else 0.0
    refine_rel = check_nonnegative("refine_rel", refine_rel)
    solver = str(solver).upper()
    if solver == "CLARABEL":
        settings = {**_CLARABEL_DEFAULTS, **(_CLARABEL_TIGHT if frozen else {}), **solver_opts}
        solver_tol = max(settings["tol_feas"], settings["tol_gap_abs"])
    elif solver == "SCS":
        settings = {**_SCS_DEFAULTS, **solver_opts}
        solver_tol = max(settings["eps_abs"], settings["eps_rel"])
    else:
        raise ValueError(f"solver must be 'CLARABEL' or 'SCS', got {solver!r}")
    certify_tol = max(margin / 10.0, 10.0 * solver_tol) if certify_tol is None else \
        check_positive("certify_tol", certify_tol)

    # K is invariant under (Q, R) -> (Q/c, R/c) (X_d, Y_d -> c X_d, c Y_d; the bound scales
    # by 1/c), so a robust box is solved with Q on the scale of eq. (31), the weights its
    # scaling is fitted to: Q x 100 used to end in solver_error, Q x 10 without tie-break.
    # A frozen box is scaled by its own Riccati P, exact for any weights.
    c = 1.0 if frozen else weight_normalisation(q)
    qs, rs = q / c, r / c

    def attempt(settings, scaling_weights=None):
        t_setup = time.perf_counter()
        cpb = _compile(params, box, margin, qs, rs, scaling_weights=scaling_weights)
        return _synthesise(cpb, params, box, qs, rs, margin, solver, settings, refine_rel,
                           certify_tol, time.perf_counter() - t_setup, (q, r, c))

    try:
        return attempt(settings)
    except LMICertificationError as first:
        if first.status == "infeasible" or solver != "CLARABEL":
            raise
        robust_settings = {**_CLARABEL_DEFAULTS, **solver_opts}
        if frozen and settings != robust_settings:
            # The tight frozen tolerances can end at a point the certification refuses
            # (e.g. l = 0.1, R = 0.01: margin -1e-5); the package's robust-box tolerances
            # are the one fallback, and their answer is certified the same way.
            return attempt(robust_settings)
        if frozen or (np.allclose(qs, PAPER_Q_DIAG) and rs == 1.0):
            raise
    # The cached scaling was fitted to eq. (31); weights far from it in shape can leave the
    # solver badly conditioned. Retry once with a pilot at the caller's weights.
    return attempt(settings, scaling_weights=(qs, rs))


def weight_normalisation(Q_diag):
    """Scale ``c`` of the weights solved for a robust box: ``sum Q[:5]`` over eq. (31)'s.

    Theorem 1 for ``(Q/c, R/c)`` has the same ``K`` and the cost bound divided by ``c``
    (``(X_d, Y_d, Z) -> (c X_d, c Y_d, Z / c)`` maps the feasible sets onto each other); the
    bound is dominated by ``Q`` (it moves by < 1 % over ``R`` from 0.01 to 100), so this
    puts the solver's variables on the scale its coordinates are fitted to.
    """
    q = np.asarray(Q_diag, dtype=float)
    return float(q[:N_AUG].sum() / np.sum(PAPER_Q_DIAG[:N_AUG]))


def _synthesise(cpb, params, box, q, r, margin, solver, settings, refine_rel, certify_tol,
                setup_time, caller_weights):
    """Solve a compiled Theorem 1 problem, certify it with numpy, map to paper coordinates.

    ``q, r`` are the weights solved for, ``caller_weights = (Q_diag, R, c)`` the caller's
    with ``q = Q_diag / c``, ``r = R / c`` (see :func:`weight_normalisation`); the point is
    mapped back to the caller's weights and certified for them.
    """
    t0 = time.perf_counter()
    cpb, status, iterations, gamma_step1, refined = _solve_theorem1(
        cpb, params, box, margin, q, r, solver, settings, refine_rel)
    solve_time = time.perf_counter() - t0
    t_certify = time.perf_counter()

    v = cpb.variables
    Xh = {k: np.asarray(var.value, dtype=float) for k, var in v.items()}
    # Scaled-coordinate certificate (well conditioned; margin beyond solver tolerance).
    n = N_DESC
    Xd_h = np.block([[Xh["X11"], np.zeros((N_AUG, 2))], [Xh["X21"], Xh["X22"]]])
    Yd_h = np.hstack([Xh["Y"], np.zeros((1, 2))])
    blocks_h, sign_h = {}, {}
    if cpb.lifted:
        # The blocks the solver was given: S >= C^T C and He M_v + S < 0 (see _build_problem).
        rows, s_cols = list(cpb.rows), Xh["S"].shape[0]
        C = np.vstack([np.sqrt(q)[rows, None] * (cpb.T @ Xd_h)[rows, :s_cols],
                       cpb.r_param.value * Yd_h[:, :s_cols]])
        blocks_h["lifted_cost"] = np.block([[Xh["S"], C.T], [C, np.eye(len(rows) + 1)]])
        sign_h["lifted_cost"] = 1
        S_full = np.zeros((n, n))
        S_full[:s_cols, :s_cols] = Xh["S"]
        for idx, A in enumerate(cpb.A_hat):
            M = A @ Xd_h - cpb.B_hat @ Yd_h
            blocks_h[f"lmi5_lifted[v{idx}]"] = M + M.T + S_full
            sign_h[f"lmi5_lifted[v{idx}]"] = -1
    else:
        for idx, A in enumerate(cpb.A_hat):
            blocks_h[f"lmi5[v{idx}]"] = _lmi5_numpy(A, cpb.B_hat, Xd_h, Yd_h,
                                                    np.sqrt(q), cpb.r_param.value,
                                                    T=cpb.T)
            sign_h[f"lmi5[v{idx}]"] = -1
    blocks_h["lmi7"] = np.block([[Xh["Z"], np.eye(N_AUG)], [np.eye(N_AUG), Xh["X11"]]])
    sign_h["lmi7"] = 1
    blocks_h["X11"] = Xh["X11"]
    sign_h["X11"] = 1
    scaled_margins = certify_lmis(blocks_h, sign_h, tol=certify_tol, status=status,
                                  context=f"Theorem 1 ({solver}, scaled coordinates)")

    # Map back: X_d = T X^_d D^-T, Y_d = sigma_u Y^_d D^-T, Z = T1^-T Z^ T1^-1.
    T1, t2, d2, su = cpb.T1, cpb.t2, cpb.d2, cpb.sigma_u
    T1inv = np.linalg.inv(T1)
    X11 = T1 @ Xh["X11"] @ T1.T
    X21 = t2[:, None] * Xh["X21"] @ T1.T
    X22 = t2[:, None] * Xh["X22"] / d2[None, :]
    Y = su * Xh["Y"] @ T1.T
    Z = T1inv.T @ Xh["Z"] @ T1inv
    # Back to the caller's weights (Q_diag, R) = c (q, r): X_d / c, Y_d / c, Z c.
    q_caller, r_caller, c = caller_weights
    X11, X21, X22, Y, Z = X11 / c, X21 / c, X22 / c, Y / c, Z * c
    X11 = 0.5 * (X11 + X11.T)
    Z = 0.5 * (Z + Z.T)
    # Paper-coordinate certificate: strict sign beyond the floating-point error of the
    # eigenvalues, decided on the diagonally equilibrated blocks (same inertia): raw blocks
    # have norms up to ~1e5 with margins graded down to ~1e-9, below eps ||M|| once Q or R
    # move away from eq. (31). The raw margins are what info.margins reports.
    blocks, sign = theorem1_lmi_blocks(params, box, q_caller, r_caller, X11, X21, X22, Y, Z)
    margins = certify_lmis(blocks, sign, tol=0.0, rel_tol=_PAPER_COORD_REL_TOL, status=status,
                           context=f"Theorem 1 ({solver}, paper coordinates)",
                           equilibrate=True)
    K = np.linalg.solve(X11, Y.reshape(-1))  # K = Y X11^-1 (X11 symmetric)
    info = SynthesisInfo(
        solver=solver,
        settings=dict(settings),
        status=status,
        iterations=None if iterations is None else int(iterations),
        solve_time_s=float(solve_time),
        setup_time_s=float(setup_time),
        margins=margins,
        scaled_margins=scaled_margins,
        lmi_margin=float(-min(margins.values())),
        design_margin=margin,
        trace_X11_inv=float(np.trace(np.linalg.inv(X11))),
        bound_step1=float(c * gamma_step1 * np.trace(np.linalg.inv(T1) @ np.linalg.inv(T1).T)),
        weight_scale=float(c),
        refine_rel=refine_rel,
        refined=refined,
        phase_times_s={**{k: dict(t) for k, t in cpb.phase_times.items()},
                       "certify_and_map": time.perf_counter() - t_certify},
    )
    return RobustLQResult(K=K, cost_bound=float(np.trace(Z)), X11=X11, X21=X21, X22=X22,
                          Y=Y.reshape(-1), Z=Z, info=info)


# --------------------------------------------------------------------------------------
# Checks beyond the vertices
# --------------------------------------------------------------------------------------
def closed_loop_matrix(params, theta, K):
    """Frozen closed loop ``A(theta) - B(theta) K`` of the reduced 5-state model."""
    K = check_vector("K", K, N_AUG)
    A, B, _, _ = augmented_state_space(params, theta)
    return A - B @ K[None, :]


def closed_loop_poles(params, thetas, K):
    """Eigenvalues of the frozen closed loop at each row of ``thetas``; shape ``(N, 5)``."""
    thetas = np.atleast_2d(np.asarray(thetas, dtype=float))
    A_cl = np.stack([closed_loop_matrix(params, th, K) for th in thetas])
    return np.linalg.eigvals(A_cl)


def frozen_lq_cost(params, theta, K, Q_diag=PAPER_Q_DIAG, R=1.0):
    """LQ cost ``trace P`` of the frozen closed loop (``x~(0) ~ N(0, I)``), eq. (4).

    Solves ``A_cl^T P + P A_cl + Q_K = 0`` with the reduced weights of
    :func:`reduced_lq_weights` and ``u = -K x~``; ``inf`` if ``A_cl`` is not Hurwitz.
    """
    from scipy.linalg import solve_continuous_lyapunov

    K = check_vector("K", K, N_AUG)
    A, B, Qr, Rr, Nr = reduced_lq_weights(params, theta, Q_diag, R)
    A_cl = A - B @ K[None, :]
    if np.linalg.eigvals(A_cl).real.max() >= 0:
        return float("inf")
    Kc = K[None, :]
    Q_K = Qr - Nr @ Kc - Kc.T @ Nr.T + Kc.T @ Rr @ Kc
    P = solve_continuous_lyapunov(A_cl.T, -Q_K)
    return float(np.trace(P))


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


def ltv_closed_loop_response(params, K, box, x0, t_final, n_out=2000):
    """Linear time-varying closed loop ``x~' = (A(theta(t)) - B(theta(t)) K) x~``, r = 0.

    ``theta(t)`` from :func:`rope_sweep_profile`; integrated piecewise (``l''`` constant on
    each piece) with scipy's Radau method (the closed loop has a pole near -1e3).

    Returns
    -------
    t : (n_out,) ndarray
    x : (n_out, 5) ndarray
    """
    from scipy.integrate import solve_ivp

    K = check_vector("K", K, N_AUG)
    x0 = check_vector("x0", x0, N_AUG)
    t_final = check_positive("t_final", t_final)
    t_out = np.linspace(0.0, t_final, n_out)
    # Breakpoints of the profile: where l'' switches.
    probe = np.linspace(0.0, t_final, 200_001)
    acc = rope_sweep_profile(box, probe)[2]
    switch = probe[1:][np.diff(acc) != 0]
    edges = np.unique(np.concatenate([[0.0], switch, [t_final]]))

    xs = np.empty((n_out, N_AUG))
    x = x0
    for a, b in zip(edges[:-1], edges[1:]):
        ldd_piece = float(rope_sweep_profile(box, 0.5 * (a + b))[2])

        def rhs_piece(t, x, ldd_piece=ldd_piece):
            l, ld, _ = (float(c) for c in rope_sweep_profile(box, t))
            return closed_loop_matrix(params, (l, ld, ldd_piece), K) @ x

        sol = solve_ivp(rhs_piece, (a, b), x, method="Radau", rtol=1e-8, atol=1e-10,
                        dense_output=True)
        if not sol.success:
            raise RuntimeError(f"LTV integration failed on [{a}, {b}]: {sol.message}")
        sel = (t_out >= a) & (t_out <= b)
        if sel.any():
            xs[sel] = sol.sol(t_out[sel]).T
        x = sol.y[:, -1]
    return t_out, xs
