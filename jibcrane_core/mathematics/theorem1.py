"""Theorem 1: robust LQ state feedback in the redundant descriptor form, eqs. (5)-(7).

For any system of eq. (1) (:mod:`jibcrane_core.mathematics.descriptor`; the crane's is
eq. 28). Convention: ``u = -K x~``, ``x~ = [x, z]``, ``z' = r - y`` (the crane: ``x = [xi,
gamma, xi', gamma']``, ``y = xi - l gamma``), ``K = [K_x | K_I]`` (a negative ``K_I`` adds
``|K_I| int(r - y)``, eq. 11). LMI (5) ``[[He[A_v X_d - B Y_d], X_d^T Q^1/2, Y_d^T R^1/2],
[Q^1/2 X_d, -I, 0], [R^1/2 Y_d, 0, -1]] < 0`` at every vertex ``A_v`` of the box, ``X_d =
[[X11, 0], [X21, X22]]``, ``Y_d = [Y, 0]`` (6), ``[[Z, I], [I, X11]] > 0``, ``min trace Z``
(7); ``K = Y X11^-1``. Then ``J <= x~(0)^T X11^-1 x~(0)`` for every motion of ``delta``
in the box, and ``trace Z`` bounds the cost for ``x~(0) ~ N(0, I)``.

How it is solved
----------------
* Margin: the optimum is not attained (at a frozen point only as ``X22 -> 0``), so (5)
  ``<= -eps I`` and (7) ``>= eps I`` in the solver's coordinates; the bound loses ``O(eps)``.
* Coordinates from the data: ``x~_d = T x^_d``, rows scaled by ``D`` (``D_1 = T_1^-1`` keeps
  ``E~_d``), ``u = sigma_u u^``, with ``T1 = P^-1/2`` for an estimate ``P`` of ``X11^-1``,
  ``D_2, T_2`` giving the algebraic rows and accelerations unit size and ``sigma_u`` the
  scaled input column unit norm. A congruence (``X_d = T X^_d D^-T``, ``Y_d = sigma_u Y^_d
  D^-T``, ``Z = T1^-T Z^ T1^-1``): same feasible set, and the exact invariances (``u -> c u``,
  ``m_j, m_p, k_t`` scaled jointly, ``(Q, R) -> c (Q, R)``) reach the solver as the same
  problem. ``P``: frozen box, the Riccati solution (the exact optimum); robust box, its
  diagonal at the box centre, then ``X11^-1`` of that first solve.
* One formulation: (5) is ``He[A_v X_d - B Y_d] + C^T C < 0`` with the vertex-independent
  ``C = [Q^1/2 X_d; R^1/2 Y_d]``; one ``S`` with ``[[S, C^T], [C, I]] >= eps I`` and
  ``He[A_v X_d - B Y_d] + diag(S, 0) <= -eps I`` carries it (zero-weight rows dropped). The
  conic data are assembled with numpy and handed to Clarabel.
* The package's one solve policy (:func:`jibcrane_core.mathematics.sdp.solve_certified`):
  a robust box is solved first in the coordinates above (a pilot: its ``X11`` gives the
  balanced coordinates of the accepted solve); a failed step is repeated in coordinates from
  its own point, or from a stabilising point of the normalised stabilisation LMI
  (:func:`_stabilisation_test`), whose numpy-checked dual is the only "infeasible" verdict.
  A point Clarabel ends ``optimal_inaccurate`` but numpy certifies is a valid answer
  (``info.inaccurate_certified``), taken when no step ends ``optimal`` (degenerate boxes:
  ``l' = 0`` or ``l'' = 0`` or a fixed ``l``).
* Tie-breaks: a frozen box minimises ``trace Z + trace(Z^)/(n+1)`` (lossless, pins ``K``);
  a robust box the ``min trace Z`` point, ``refine_rel > 0`` adds a step minimising
  ``trace Z^`` within ``(1 + refine_rel)`` of it.

Every returned point is certified with numpy (:func:`~jibcrane_core.mathematics.certify.certify_lmis`):
the blocks the solver saw, and the literal LMIs (5) at every vertex, (7), ``X11 > 0`` in the
paper's coordinates. The Riccati oracle is :func:`jibcrane_core.mathematics.lq.frozen_lqr`.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .certify import LMIInfeasibleError, certify_lmis, margin_summary
from .checks import check_nonnegative, check_positive
from .descriptor import AffineDescriptorSystem, RedundantDescriptorForm
from .lq import descriptor_form_of, frozen_lqr, validate_weights
from .model import UncertaintyBox, crane_system
from .printed import PAPER_Q_DIAG
from .config import CLARABEL_SETTINGS, DEFAULT_MARGIN, FROZEN_TIEBREAK, INFEASIBILITY_TOL, \
    PAPER_REL_TOL, TIEBREAK_REFINE_REL, scaled_certify_tol
from .sdp import Certified, LMIProblem, Program, SolveInfo, clarabel_solve, he, mul, \
    solve_certified, svec_index

__all__ = ["DEFAULT_MARGIN", "TIEBREAK_REFINE_REL", "FROZEN_TIEBREAK", "INFEASIBILITY_TOL",
           "SynthesisInfo", "RobustLQResult", "Coordinates", "solver_coordinates",
           "lmi5_block", "theorem1_lmi_blocks", "robust_lq_gain"]



# --------------------------------------------------------------------------------------
# Result records
# --------------------------------------------------------------------------------------
#: The info record of a Theorem 1 solve: the package's one record
#: (:class:`jibcrane_core.mathematics.sdp.SolveInfo`). Its ``extra`` entries, read as
#: attributes: ``scaled_margins`` (the blocks the solver saw), ``design_margin``,
#: ``trace_X11_inv``, ``bound_step1``, ``refine_rel``, ``refined``, ``phase_times_s``
#: (``total``, ``certify``) and, in the package's one convention (positive = satisfied,
#: :func:`jibcrane_core.mathematics.certify.margin_summary`) over the blocks of
#: :func:`theorem1_lmi_blocks` in the paper's coordinates: ``worst_block`` (the block of
#: ``worst_margin``), ``worst_relative_margin`` (smallest ``margin / ||block||_2``),
#: ``worst_equilibrated_margin`` (after equilibration: what the certification tests,
#: against ``acceptance_rel_tol``) and ``gain_relative_margin`` (``Y`` replaced by
#: ``K X11`` for the returned ``K``: the gain as stored, rounding included).
SynthesisInfo = SolveInfo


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
        """State-feedback part of eq. (8) (the crane's ``[K_xi, K_gamma, K_xi', K_gamma']``)."""
        return self.K[:-1].copy()

    @property
    def K_I(self):
        """Integral gain of eq. (8) (``u`` contains ``-K_I z``, ``z' = r - y``)."""
        return float(self.K[-1])

    @property
    def P(self):
        """Lyapunov matrix ``X11^-1`` of ``V = x~^T X11^-1 x~``."""
        return np.linalg.inv(self.X11)


# --------------------------------------------------------------------------------------
# Theorem 1 in the paper's coordinates (numpy)
# --------------------------------------------------------------------------------------
def _form_and_args(plant, args):
    """``(form, rest of args)`` of ``f(system, ...)`` or the crane's ``f(params, box, ...)``."""
    if isinstance(plant, (AffineDescriptorSystem, RedundantDescriptorForm)):
        return descriptor_form_of(plant), args
    if not args or not isinstance(args[0], UncertaintyBox):
        raise ValueError("box: the crane's call is f(params, box, ...) with an UncertaintyBox")
    return descriptor_form_of(crane_system(plant, args[0])), args[1:]


def lmi5_block(A, B, Xd, Yd, q_sqrt, r_sqrt):
    n = A.shape[0]
    M = A @ Xd - B @ Yd
    QX, RY = q_sqrt[:, None] * Xd, r_sqrt * Yd
    return np.block([[M + M.T, QX.T, RY.T], [QX, -np.eye(n), np.zeros((n, 1))],
                     [RY, np.zeros((1, n)), -np.ones((1, 1))]])


def theorem1_lmi_blocks(plant, *args):
    """Left-hand sides of LMIs (5) (every vertex, literal), (7) and ``X11`` at a point.

    Called as ``theorem1_lmi_blocks(system, Q_diag, R, X11, X21, X22, Y, Z)`` or, for the
    crane, ``theorem1_lmi_blocks(params, box, Q_diag, R, X11, X21, X22, Y, Z)``. Evaluated
    with numpy in the paper's coordinates; for :func:`certify_lmis`. LMI (7) is evaluated
    through its Schur complement ``Z - X11^-1`` (equivalent when ``X11 > 0``, itself a
    block), which keeps a resolvable relative margin.

    Returns
    -------
    blocks : dict[str, ndarray]
        ``"lmi5[l=..,ld=..,ldd=..]"`` per vertex (``< 0``; the names of the system's
        parameters), ``"lmi7"`` and ``"X11"`` (``> 0``).
    required_sign : dict[str, int]
    """
    form, (Q_diag, R, X11, X21, X22, Y, Z) = _form_and_args(plant, args)
    return _paper_blocks(form, *validate_weights(Q_diag, R, form), X11, X21, X22, Y, Z)


def _paper_blocks(form, q, r, X11, X21, X22, Y, Z):
    """:func:`theorem1_lmi_blocks` of checked weights ``q``, ``r`` on ``form``."""
    A_v, B_d, verts = form.vertex_matrices()
    m, n_alg = form.n_aug, form.n_desc - form.n_aug
    Xd = np.block([[X11, np.zeros((m, n_alg))],
                   [np.reshape(X21, (n_alg, m)), np.reshape(X22, (n_alg, n_alg))]])
    Yd = np.hstack([np.atleast_2d(Y), np.zeros((1, n_alg))])
    blocks, sign = {}, {}
    for A, th in zip(A_v, verts):
        name = f"lmi5[{form.vertex_label(th)}]"
        blocks[name], sign[name] = lmi5_block(A, B_d, Xd, Yd, np.sqrt(q), np.sqrt(r)), -1
    X11 = np.asarray(X11, dtype=float)
    try:
        X11_inv = scipy.linalg.cho_solve(scipy.linalg.cho_factor(X11), np.eye(m))
    except np.linalg.LinAlgError:  # X11 not positive definite: its own block fails
        X11_inv = np.linalg.pinv(X11)
    blocks["lmi7"], sign["lmi7"] = np.asarray(Z, float) - 0.5 * (X11_inv + X11_inv.T), 1
    blocks["X11"], sign["X11"] = X11, 1
    return blocks, sign


# --------------------------------------------------------------------------------------
# Coordinates and the scaled programs
# --------------------------------------------------------------------------------------
@dataclass
class Coordinates:
    """Congruence of the solver (module notes), scaled vertex matrices, ``P``'s ``source``."""

    T1: np.ndarray
    t2: np.ndarray
    d2: np.ndarray
    sigma_u: float
    A_hat: np.ndarray
    B_hat: np.ndarray
    source: str


def solver_coordinates(plant, *args):
    """Congruence that makes ``P`` the identity, the algebraic rows and the input unit.

    Called as ``solver_coordinates(system, P, source)`` or, for the crane,
    ``solver_coordinates(params, box, P, source)``; the algebraic rows are balanced at the
    box's centre.

    Returns
    -------
    Coordinates
    """
    form, (P, source) = _form_and_args(plant, args)
    A_v, B_d, _ = form.vertex_matrices()
    w, V = np.linalg.eigh(0.5 * (P + P.T))
    T1 = (V / np.sqrt(w)[None, :]) @ V.T  # P^-1/2
    A_c, m = form.A_at(form.system.centre), form.n_aug
    A22 = A_c[m:, m:]
    # d2: unit columns of T1^-1 A12 A22^-1 (what the margin on the algebraic block costs);
    # t2: then A^22 = D2 A22 T2 of unit size.
    d2, t2 = np.ones(0), np.ones(0)
    if A22.size:
        d2 = np.linalg.norm(np.linalg.solve(T1, A_c[:m, m:]) @ np.linalg.inv(A22), axis=0)
        d2 = np.maximum(d2, 1e-300)
        t2 = 1.0 / np.abs(d2[:, None] * A22).max(axis=0)
    T = scipy.linalg.block_diag(T1, np.diag(t2))
    D = scipy.linalg.block_diag(np.linalg.inv(T1), np.diag(d2))
    sigma_u = 1.0 / np.linalg.norm(D @ B_d)
    return Coordinates(T1, t2, d2, sigma_u, np.einsum("ij,vjk,kl->vil", D, A_v, T),
                        D @ B_d * sigma_u, source)


def _structure(prog):
    """``X_d``, ``Y_d`` of eq. (6) as expressions of the program's variables."""
    X11, X21, X22, Y = (prog.expr(k) for k in ("X11", "X21", "X22", "Y"))
    m, n_alg, n1 = X11.shape[0], X22.shape[0], 1 + prog.n
    Xd = np.concatenate([np.concatenate([X11, np.zeros((m, n_alg, n1))], axis=1),
                         np.concatenate([X21, X22], axis=1)], axis=0)
    Yd = np.concatenate([Y, np.zeros((1, n_alg, n1))], axis=1)
    return Xd, Yd


def _declare(prog, co, extra):
    """Variables ``X11, X21, X22, Y`` of eq. (6) sized by the coordinates, then ``extra``."""
    m, n_alg = co.T1.shape[0], co.t2.shape[0]
    for name, shape, sym in (("X11", (m, m), True), ("X21", (n_alg, m), False),
                             ("X22", (n_alg, n_alg), False), ("Y", (1, m), False)) + extra:
        prog.add_var(name, shape, sym)


def _theorem1_program(co, q, r, margin):
    """Scaled Theorem 1 (lifted form); returns ``(program, checks, W)``.

    ``checks`` are the blocks handed to the solver without their margin (name, expression,
    required sign) for the scaled certificate; ``W = T1^-1 T1^-T`` gives ``trace Z``.
    """
    rows = [int(i) for i in np.flatnonzero(q > 0)]
    m, n_desc = co.T1.shape[0], co.A_hat.shape[1]
    s_cols = m if max(rows) < m else n_desc
    prog = Program()
    _declare(prog, co, (("Z", (m, m), True), ("S", (s_cols, s_cols), True)))
    Xd, Yd = _structure(prog)
    T = scipy.linalg.block_diag(co.T1, np.diag(co.t2))
    C = np.concatenate([np.sqrt(q)[rows, None, None] * mul(T, Xd)[rows, :s_cols],
                        np.sqrt(r) * co.sigma_u * Yd[:, :s_cols]], axis=0)
    k = len(rows) + 1
    S = prog.expr("S")
    lifted = np.concatenate([np.concatenate([S, C.transpose(1, 0, 2)], axis=1),
                             np.concatenate([C, prog.const(np.eye(k))], axis=1)], axis=0)
    checks = [("lifted_cost", lifted, 1)]
    S_full = np.zeros((n_desc, n_desc, 1 + prog.n))
    S_full[:s_cols, :s_cols] = S
    for v, A in enumerate(co.A_hat):
        checks.append((f"lmi5_lifted[v{v}]", he(mul(A, Xd) - mul(co.B_hat, Yd)) + S_full, -1))
    X11, Z, I5 = prog.expr("X11"), prog.expr("Z"), prog.const(np.eye(m))
    checks.append(("lmi7", np.concatenate([np.concatenate([Z, I5], axis=1),
                                           np.concatenate([I5, X11], axis=1)], axis=0), 1))
    for name, E, sign in checks:
        prog.psd(name, sign * E, margin)
    checks.append(("X11", X11, 1))
    Ti = np.linalg.inv(co.T1)
    return prog, checks, Ti @ Ti.T


def _stabilisation_test(co, settings):
    """Normalised stabilisation LMI: max ``s`` with ``-He[A^_v X^_d - B^ Y^_d] >= s I``.

    Subject to ``X^11 >= s I`` and ``|entries| <= 1`` in the coordinates ``co`` (the
    system is homogeneous, so this normalisation loses nothing). Returns
    ``(X11 in the paper's coordinates, record)`` for a stabilising point (``s > 0``
    re-checked with numpy), or ``(None, record)`` when undecided.

    Raises
    ------
    LMIInfeasibleError
        When the dual multipliers ``W_v, V`` (projected onto the PSD cone and normalised to
        total trace 1) prove with numpy that every point has ``s <= ||g||_1 max|x^|``,
        ``g`` being their adjoint, with ``||g||_1 <= INFEASIBILITY_TOL``.
    """
    prog = Program()
    _declare(prog, co, (("s", (1, 1), False),))
    Xd, Yd = _structure(prog)
    s_I = prog.expr("s")[0, 0][None, None, :] * np.eye(co.A_hat.shape[1])[:, :, None]
    L = [-he(mul(A, Xd) - mul(co.B_hat, Yd)) for A in co.A_hat] + [prog.expr("X11")]
    for v, Lv in enumerate(L):
        prog.psd(f"block{v}", Lv - s_I[:Lv.shape[0], :Lv.shape[0]])
    n_x = prog.n - 1
    unit = np.hstack([np.ones((n_x, 1)), np.eye(n_x), np.zeros((n_x, 1))])
    prog.nonneg("|x| <= 1", np.vstack([unit, unit * np.r_[1.0, -np.ones(n_x), 0.0]]))
    objective = np.zeros(1 + prog.n)
    objective[-1] = -1.0
    status, x, z, iters, _ = clarabel_solve(prog, objective, settings)
    rec = {"status": status, "iterations": iters}
    if status not in ("optimal", "optimal_inaccurate"):
        return None, rec
    rec["margin"] = s_num = float(min(np.linalg.eigvalsh(prog.evaluate(Lv, x))[0] for Lv in L))
    if s_num > 0:
        X11_h = prog.value("X11", x)
        return co.T1 @ X11_h @ co.T1.T, rec
    # Multipliers of the PSD blocks (Clarabel's svec), alternately projected onto the PSD
    # cone and the null space of their adjoint; the bound is recomputed from the PSD end point.
    svecs = [svec_index(Lv.shape[0]) for Lv in L]
    scale = [np.where(iu == ju, 1.0, np.sqrt(2.0)) for iu, ju in svecs]
    F = np.vstack([Lv[iu, ju, 1:-1] * c[:, None] for Lv, (iu, ju), c in zip(L, svecs, scale)])
    tr = np.concatenate([(iu == ju) * 1.0 for iu, ju in svecs])
    cuts = np.cumsum([0] + [len(c) for c in scale])
    eigs = []

    def psd_part(w):
        out = []
        for (iu, ju), c, lo, hi in zip(svecs, scale, cuts[:-1], cuts[1:]):
            M = np.zeros((iu.max() + 1,) * 2)
            M[iu, ju] = M[ju, iu] = w[lo:hi] / c
            lam, U = np.linalg.eigh(M)
            eigs.append(lam[0])
            out.append(((U * np.maximum(lam, 0.0)) @ U.T)[iu, ju] * c)
        return np.concatenate(out)

    w, F_pinv = z[:F.shape[0]], np.linalg.pinv(F.T)
    for _ in range(50):
        w = psd_part(w)
        if not tr @ w > 0:
            return None, rec
        w = w / (tr @ w)
        if np.abs(F.T @ w).sum() <= 1e-3 * INFEASIBILITY_TOL:
            break
        w = psd_part(w - F_pinv @ (F.T @ w))
    rec["min_eig_W"] = float(min(eigs[:len(L)]))
    g = F.T @ w
    n_v = len(svecs[-1][0])  # the multiplier of X11 >= s I
    rec.update(residual_l1=float(np.abs(g).sum()), trace_V=float(tr[-n_v:] @ w[-n_v:]))
    if rec["residual_l1"] <= INFEASIBILITY_TOL:
        raise LMIInfeasibleError(rec, (
            f"no robust LQ controller for this box: Theorem 1 is infeasible. No X_d, Y_d of "
            f"the structure (6) with X11 > 0 makes He[A_v X_d - B Y_d] < 0 at every vertex "
            f"by more than {rec['residual_l1']:.2e} x max|entry| (balanced coordinates). "
            f"Certificate checked with numpy: PSD multipliers of total trace 1 (smallest "
            f"eigenvalue before projection {rec['min_eig_W']:.1e}, trace on X11 "
            f"{rec['trace_V']:.3f}) whose adjoint residual is {rec['residual_l1']:.2e} (l1 "
            f"norm) <= {INFEASIBILITY_TOL:.0e}; best margin found {s_num:.2e}"))
    return None, rec


# --------------------------------------------------------------------------------------
# Theorem 1
# --------------------------------------------------------------------------------------
class _Theorem1(LMIProblem):
    """Theorem 1 on one box for :func:`jibcrane_core.mathematics.sdp.solve_certified`."""

    has_coordinates = True
    context = "Theorem 1"

    def __init__(self, form, q, r, margin, refine_rel, tiebreak, settings,
                 certify_tol, retry_unrefined):
        self.form, self.q, self.r, self.margin = form, q, r, margin
        self.refine_rel, self.tiebreak, self.settings = refine_rel, tiebreak, settings
        self.certify_tol, self.retry_unrefined = certify_tol, retry_unrefined
        self.frozen = len(form.system.vertices) == 1
        self.tight_first = self.frozen
        self.P0 = frozen_lqr(form, form.system.centre, q, r)[1]
        self.n_built = 0

    def initial(self):
        if self.frozen:
            return solver_coordinates(self.form, self.P0, "riccati@centre")
        return solver_coordinates(self.form, np.diag(np.diag(self.P0)), "diag(riccati@centre)")

    def is_pilot(self, co):
        # Accepted: coordinates balanced by a Theorem 1 point (exact Riccati when frozen).
        return not (self.frozen or co.source.startswith("theorem1"))

    def build(self, co):
        self.n_built += 1
        prog, checks, W = _theorem1_program(co, self.q, self.r, self.margin)
        Wn = W / np.trace(W)
        obj = prog.trace("Z", Wn) + self.tiebreak * prog.trace("Z") / self.form.n_aug
        return prog, obj, {"checks": checks, "W": W, "Wn": Wn, "coords": co}

    def second_stage(self, prog, x, aux, co):
        aux["gamma1"] = float(prog.trace("Z", aux["Wn"])[1:] @ x)
        if self.refine_rel <= 0 or self.frozen or self.is_pilot(co):
            return None
        prog.nonneg("bound cap", (aux["gamma1"] * (1 + self.refine_rel) * np.eye(1 + prog.n)[0]
                                  - prog.trace("Z", aux["Wn"]))[None, :])
        return prog.trace("Z") / self.form.n_aug

    def certify(self, prog, x, status, settings, aux, refined):
        certify_tol = scaled_certify_tol(self.margin, settings) if self.certify_tol is None \
            else self.certify_tol
        checks = aux["checks"]
        blocks = {name: prog.evaluate(E, x) for name, E, _ in checks}
        scaled = certify_lmis(blocks, {name: s for name, _, s in checks}, tol=certify_tol,
                              status=status, context="Theorem 1 (scaled coordinates)")
        X11, X21, X22, Y, Z = _to_paper(aux["coords"], prog, x)
        pb, ps = _paper_blocks(self.form, self.q, self.r, X11, X21, X22, Y, Z)
        margins = certify_lmis(pb, ps, tol=0.0, rel_tol=PAPER_REL_TOL, status=status,
                               context="Theorem 1 (paper coordinates)", equilibrate=True)
        gamma1 = aux.get("gamma1", float(prog.trace("Z", aux["Wn"])[1:] @ x))
        wanted = self.refine_rel > 0 and not self.frozen and not self.is_pilot(aux["coords"])
        return Certified((X11, X21, X22, Y, Z), margins,
                         complete=not (self.retry_unrefined and wanted and not refined),
                         extra={"scaled_margins": scaled,
                                "bound_step1": gamma1 * np.trace(aux["W"])})

    def recoordinate(self, prog, x, co, certified, settings):
        """From the last point's ``X11`` if it is ``> 0``, else a stabilising point."""
        X11_next, source, rec = None, f"theorem1 pass {self.n_built}", {}
        if certified is not None:
            X11_next = certified.point[0]
        elif x is not None:
            Xh = prog.value("X11", x)
            if np.all(np.isfinite(Xh)) and np.linalg.eigvalsh(Xh)[0] > 0:
                X11_next = co.T1 @ Xh @ co.T1.T
        if X11_next is None:
            X11_next, rec["stabilisation_test"] = _stabilisation_test(co, settings)
            source = f"stabilising point after pass {self.n_built}"
            if X11_next is None:
                return None, rec
        return solver_coordinates(self.form, np.linalg.inv(0.5 * (X11_next + X11_next.T)),
                                  source), rec


def _to_paper(co, prog, x):
    """The scaled point mapped back by the congruence: ``(X11, X21, X22, Y, Z)``."""
    Xh = {k: prog.value(k, x) for k in ("X11", "X21", "X22", "Y", "Z")}
    T1, t2, d2, su = co.T1, co.t2, co.d2, co.sigma_u
    Ti = np.linalg.inv(T1)
    X11 = T1 @ Xh["X11"] @ T1.T
    X11 = 0.5 * (X11 + X11.T)
    X21 = t2[:, None] * Xh["X21"] @ T1.T
    X22 = t2[:, None] * Xh["X22"] / d2[None, :]
    Y = (su * Xh["Y"] @ T1.T).reshape(-1)
    Z = Ti.T @ Xh["Z"] @ Ti
    return X11, X21, X22, Y, 0.5 * (Z + Z.T)


def _solve_options(form, solver, margin, refine_rel, certify_tol):
    """:func:`robust_lq_gain`'s ``(margin, refine_rel, tiebreak, certify_tol)`` checked, with
    the defaults of a frozen box (one vertex: the balanced-trace tie-break)."""
    margin = check_positive("margin", margin)
    if str(solver).upper() != "CLARABEL":
        raise ValueError(f"solver must be 'CLARABEL', got {solver!r}")
    frozen = len(form.system.vertices) == 1
    refine_rel = check_nonnegative("refine_rel", TIEBREAK_REFINE_REL if frozen and
                                   refine_rel is None else (refine_rel or 0.0))
    if certify_tol is not None:
        certify_tol = check_positive("certify_tol", certify_tol)
    tiebreak = FROZEN_TIEBREAK if frozen and refine_rel > 0 else 0.0
    return margin, refine_rel, tiebreak, certify_tol


def _plant_and_weights(plant, box, Q_diag, R):
    """``(form, q, r)`` of :func:`robust_lq_gain`'s two calls, the weights checked."""
    if isinstance(plant, (AffineDescriptorSystem, RedundantDescriptorForm)):
        if isinstance(box, UncertaintyBox):
            raise ValueError("box: a descriptor system carries its own box (its bounds)")
        if box is not None:  # robust_lq_gain(system, Q_diag, R)
            Q_diag, R = box, (R if Q_diag is None else Q_diag)
        if Q_diag is None:
            raise ValueError("Q_diag is required for a descriptor system (no default weights)")
        form = descriptor_form_of(plant)
    else:
        form, _ = _form_and_args(plant, (box,))
        Q_diag = PAPER_Q_DIAG if Q_diag is None else Q_diag
    return (form,) + validate_weights(Q_diag, R, form)


def _synthesis_info(si, problem, point, K, t_start):
    """The solve's record with Theorem 1's entries (:data:`SynthesisInfo`)."""
    form, q, r = problem.form, problem.q, problem.r
    X11, X21, X22, Y, Z = point
    summary = margin_summary(*_paper_blocks(form, q, r, X11, X21, X22, Y, Z))
    at_gain = margin_summary(*_paper_blocks(form, q, r, X11, X21, X22, K @ X11, Z))
    worst = min(summary, key=lambda k: summary[k]["margin"])
    return dataclasses.replace(si, worst_margin=summary[worst]["margin"], extra=dict(
        si.extra, design_margin=problem.margin,
        trace_X11_inv=float(np.trace(np.linalg.inv(X11))),
        bound_step1=float(si.bound_step1), refine_rel=problem.refine_rel,
        refined=bool(si.refined or problem.tiebreak > 0),
        phase_times_s={"total": time.perf_counter() - t_start, "certify": si.certify_time_s},
        worst_block=worst,
        worst_relative_margin=min(v["relative"] for v in summary.values()),
        worst_equilibrated_margin=min(v["equilibrated"] for v in summary.values()),
        gain_relative_margin=min(v["relative"] for v in at_gain.values()),
        acceptance_rel_tol=PAPER_REL_TOL))


def robust_lq_gain(plant, box=None, Q_diag=None, R=1.0, *, solver="CLARABEL",
                   margin=DEFAULT_MARGIN, refine_rel=None, certify_tol=None,
                   retry_unrefined=False, **solver_opts):
    """Robust LQ gain of Theorem 1, eqs. (5)-(7), over the vertices of the box of ``delta``.

    ``robust_lq_gain(system, Q_diag, R)`` for any affine descriptor system (eq. 1, with its
    box), ``robust_lq_gain(params, box, Q_diag, R)`` for the crane (eqs. 28-30, box (29)), as
    ``control.lqr`` takes a system or its matrices; the LMIs are those of the redundant form
    (:func:`~jibcrane_core.mathematics.descriptor.redundant_descriptor_form`).

    Parameters
    ----------
    plant : AffineDescriptorSystem or CraneParameters
    box : UncertaintyBox
        The crane's box of ``(l, l', l'')`` (not given with a system). A box of one vertex
        (``UncertaintyBox.frozen``) is the Riccati problem; degenerate intervals are allowed.
    Q_diag : sequence of floats >= 0
        Diagonal of ``Q`` over ``x~_d`` (the crane: ``[xi, gamma, xi', gamma', z, xi'',
        gamma'']``, default eq. (31)); for a system also one weight per ``[x, z]``.
    R : float > 0
    solver : {"CLARABEL"}
    margin : float
        Margin required of (5) and (7) in the solver's coordinates (:mod:`.config`).
    refine_rel : float, optional
        Robust box: ``> 0`` adds the tie-break step (bound may rise by this relative
        amount); default and ``0``: the ``min trace Z`` point. Frozen box: ``> 0`` and the
        default add the balanced trace with weight :data:`FROZEN_TIEBREAK` (lossless).
    certify_tol : float, optional
        Margin the numpy check demands of every scaled block; default
        ``max(margin / 10, 10 * solver tolerance)`` of each step.
    retry_unrefined : bool
        Keep a certified point whose tie-break step failed as a fallback (``info.refined``
        False) while the next rounds look for a refined one; default: accept it at once.
    **solver_opts
        Clarabel settings over the package's; the policy's steps scale these tolerances.

    Returns
    -------
    RobustLQResult
        ``K`` (``u = -K x~``, ``x~ = [x, z]``), ``cost_bound = trace Z``, ``info``
        (:data:`SynthesisInfo`: status, settings, margins, times, every attempt).

    Raises
    ------
    ValueError
        Bad ``Q_diag``/``R``/``margin``/``solver`` (before any solve).
    LMIInfeasibleError
        No solution exists, with a dual certificate checked in numpy.
    LMISolverError
        Every step of the policy failed (status, attempts, margins); nothing is claimed.

    Examples
    --------
    Two masses, spring ``k in [0.5, 2]``, output the position of mass 2:

    >>> import numpy as np
    >>> from jibcrane_core.mathematics.descriptor import AffineDescriptorSystem
    >>> from jibcrane_core.mathematics.theorem1 import robust_lq_gain
    >>> A0 = np.zeros((4, 4)); A0[0, 2] = A0[1, 3] = 1.0
    >>> Ak = np.zeros((4, 4)); Ak[2, :2] = [-1.0, 1.0]; Ak[3, :2] = [1.0, -1.0]
    >>> system = AffineDescriptorSystem(np.eye(4), [A0, Ak], [[0], [0], [1], [0]],
    ...                                 [[0, 1, 0, 0]], [(0.5, 2.0)], names=["k"])
    >>> res = robust_lq_gain(system, np.ones(5), 1.0)   # Q = I on [x1, x2, v1, v2, z]
    >>> res.K.shape, res.info.status
    ((5,), 'optimal')
    """
    form, q, r = _plant_and_weights(plant, box, Q_diag, R)
    margin, refine_rel, tiebreak, certify_tol = _solve_options(form, solver, margin,
                                                               refine_rel, certify_tol)
    t_start = time.perf_counter()
    problem = _Theorem1(form, q, r, margin, refine_rel, tiebreak,
                        {**CLARABEL_SETTINGS, **solver_opts}, certify_tol, bool(retry_unrefined))
    (X11, X21, X22, Y, Z), si = solve_certified(problem)
    K = np.linalg.solve(X11, Y)
    info = _synthesis_info(si, problem, (X11, X21, X22, Y, Z), K, t_start)
    return RobustLQResult(K=K, cost_bound=float(np.trace(Z)), X11=X11,
                          X21=X21, X22=X22, Y=Y, Z=Z, info=info)
