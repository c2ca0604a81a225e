"""The LMIs of the gain-scheduled designs (:mod:`jibcrane_core.mathematics.scheduled`):
the literal blocks in the paper's coordinates, the certified margin of the quadratic-in-``l``
LMI (5) between grid nodes, and the program the solver sees (Theorem 1's congruence,
:func:`jibcrane_core.mathematics.theorem1.solver_coordinates`).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from .model import N_AUG, N_DESC, descriptor_affine_terms
from .config import PAPER_REL_TOL
from .sdp import Program, he, mul
from .theorem1 import lmi5_block

__all__ = ["rate_corners", "scheduled_lmi_blocks", "interval_margins", "scheduled_program",
           "scheduled_to_paper"]


def rate_corners(box):
    """Distinct ``(l', l'')`` corners of ``box``."""
    ld = sorted(set(box.ld_bounds))
    ldd = sorted(set(box.ldd_bounds))
    return [(a, b) for a in ld for b in ldd]


def _Xd(X11, X21, X22):
    return np.block([[X11, np.zeros((N_AUG, 2))], [X21, X22]])


def scheduled_lmi_blocks(params, box, q, r, point, l_values, schedule):
    """Left-hand sides of the scheduled LMIs in the paper's coordinates (numpy).

    ``q``, ``r`` are the weights as :func:`jibcrane_core.mathematics.lq.validate_weights`
    returns them, checked once where they enter (the design,
    :func:`~jibcrane_core.mathematics.scheduled.scheduled_lq_gain`) and trusted here, as
    :func:`scheduled_program` trusts its own.

    ``"lmi5[l=..,ld=..,ldd=..]"`` (the literal 15x15 block above, ``< 0``) at every
    ``l`` of ``l_values`` and every ``(l', l'')`` corner of ``box``; ``"lmi7[l=..]"`` (its
    Schur complement ``Z - X11(l)^-1``) and ``"X11[l=..]"`` (``> 0``) at the two ends of
    the ``l`` range.

    Returns
    -------
    blocks, required_sign : dict
    """
    _, A0, A_i, B_d = descriptor_affine_terms(params)
    X11, X21, X22, Y, Z = point
    blocks, sign = {}, {}
    for l in l_values:
        Xd = _Xd(X11[0] + l * X11[1], X21[0] + l * X21[1], X22[0] + l * X22[1])
        Yd = np.hstack([np.atleast_2d(Y[0] + l * Y[1]), np.zeros((1, 2))])
        for ld, ldd in rate_corners(box):
            A = A0 + l * A_i[0] + ld * A_i[1] + ldd * A_i[2]
            M = lmi5_block(A, B_d, Xd, Yd, np.sqrt(q), np.sqrt(r))
            M[:N_AUG, :N_AUG] -= ld * X11[1]
            name = f"lmi5[l={l:.6g},ld={ld:.4g},ldd={ldd:.4g}]"
            blocks[name], sign[name] = M, -1
    for l in sorted(set(box.l_bounds)):
        X = X11[0] + l * X11[1]
        X = 0.5 * (X + X.T)
        try:
            Xi = scipy.linalg.cho_solve(scipy.linalg.cho_factor(X), np.eye(N_AUG))
        except np.linalg.LinAlgError:
            Xi = np.linalg.pinv(X)
        blocks[f"lmi7[l={l:.6g}]"], sign[f"lmi7[l={l:.6g}]"] = Z - 0.5 * (Xi + Xi.T), 1
        blocks[f"X11[l={l:.6g}]"], sign[f"X11[l={l:.6g}]"] = X, 1
    return blocks, sign


def interval_margins(params, box, q, r, point, l_grid, depth=12):
    """Certified margin of the quadratic-in-``l`` LMI (5) on ``[l_grid[0], l_grid[-1]]``.

    Per interval ``[l_a, l_b]`` and ``(l', l'')`` corner: ``-(max(lambda_max D F(l_a) D,
    lambda_max D F(l_b) D) + h^2/4 max(0, -lambda_min D F2 D))`` with ``D`` the
    equilibrating diagonal of ``F(l_a)`` (one congruence for the interval) and
    ``F2 = He[A_l X_d1]``; an interval whose bound is not negative is bisected (up to
    ``depth`` times). Returns per corner ``(margin, l where it is smallest, violated)``;
    ``violated`` when a bisection point itself breaks the LMI. ``q``, ``r`` as
    :func:`scheduled_lmi_blocks` takes them (checked by the design).
    """
    _, A0, A_i, B_d = descriptor_affine_terms(params)
    X11, X21, X22, Y, _ = point
    Xd1 = _Xd(X11[1], X21[1], X22[1])
    n = 2 * N_DESC + 1
    F2 = np.zeros((n, n))
    F2[:N_DESC, :N_DESC] = A_i[0] @ Xd1 + (A_i[0] @ Xd1).T

    def F(l, ld, ldd):
        Xd = _Xd(X11[0] + l * X11[1], X21[0] + l * X21[1], X22[0] + l * X22[1])
        Yd = np.hstack([np.atleast_2d(Y[0] + l * Y[1]), np.zeros((1, 2))])
        A = A0 + l * A_i[0] + ld * A_i[1] + ldd * A_i[2]
        M = lmi5_block(A, B_d, Xd, Yd, np.sqrt(q), np.sqrt(r))
        M[:N_AUG, :N_AUG] -= ld * X11[1]
        return 0.5 * (M + M.T)

    def bound(la, lb, Fa, Fb):
        d = 1.0 / np.sqrt(np.abs(np.diag(Fa)))
        Da, Db = d[:, None] * Fa * d[None, :], d[:, None] * Fb * d[None, :]
        curv = max(0.0, -np.linalg.eigvalsh(d[:, None] * F2 * d[None, :])[0])
        ea, eb = np.linalg.eigvalsh(Da)[-1], np.linalg.eigvalsh(Db)[-1]
        return -(max(ea, eb) + (lb - la) ** 2 / 4 * curv), ea >= 0 or eb >= 0

    out = {}
    for ld, ldd in rate_corners(box):
        Fs = [F(l, ld, ldd) for l in l_grid]
        worst, where, violated = np.inf, float(l_grid[0]), False
        stack = [(float(l_grid[a]), float(l_grid[a + 1]), Fs[a], Fs[a + 1], depth)
                 for a in range(len(l_grid) - 1)]
        while stack:
            la, lb, Fa, Fb, dep = stack.pop()
            m, bad = bound(la, lb, Fa, Fb)
            if m > PAPER_REL_TOL:
                if m < worst:
                    worst, where = m, 0.5 * (la + lb)
                continue
            if bad or dep == 0:
                worst, where, violated = min(worst, m), 0.5 * (la + lb), bool(bad)
                break
            lm = 0.5 * (la + lb)
            Fm = F(lm, ld, ldd)
            stack += [(la, lm, Fa, Fm, dep - 1), (lm, lb, Fm, Fb, dep - 1)]
        out[(ld, ldd)] = (float(worst), float(where), violated)
    return out


def scheduled_program(co, affine, q, r, margin, l_nodes, box, schedule, frozen):
    """The scaled program of a design on the ``l`` nodes; returns ``(program, checks, W)``.

    ``checks``: the blocks handed to the solver (name, expression, required sign) without
    their margin; ``W = T1^-1 T1^-T`` gives ``trace Z``.
    """
    x_dep = schedule == "pdlf" and not frozen
    y_dep = not frozen
    rows = [int(i) for i in np.flatnonzero(q > 0)]
    s_cols = N_AUG if max(rows) < N_AUG else N_DESC
    prog = Program()
    shapes = (("X11", (5, 5), True), ("X21", (2, 5), False), ("X22", (2, 2), False),
              ("Y", (1, 5), False), ("S", (s_cols, s_cols), True))
    for name, shape, sym in shapes:
        prog.add_var(name + "0", shape, sym)
        if (name == "Y" and y_dep) or (name in ("X11", "X21", "X22") and x_dep) or \
                (name == "S" and y_dep):
            prog.add_var(name + "1", shape, sym)
    prog.add_var("Z", (5, 5), True)
    zero = {k: np.zeros(s + (1 + prog.n,)) for k, s, _ in shapes}

    def part(name, i):
        return prog.expr(f"{name}{i}") if f"{name}{i}" in prog.vars else zero[name]

    def at(name, l):
        return part(name, 0) + l * part(name, 1)

    def Xd_Yd(l):
        m, n1 = N_AUG, 1 + prog.n
        Xd = np.concatenate([np.concatenate([at("X11", l), np.zeros((m, 2, n1))], axis=1),
                             np.concatenate([at("X21", l), at("X22", l)], axis=1)], axis=0)
        Yd = np.concatenate([at("Y", l), np.zeros((1, 2, n1))], axis=1)
        return Xd, Yd

    T = scipy.linalg.block_diag(co.T1, np.diag(co.t2))
    D = scipy.linalg.block_diag(np.linalg.inv(co.T1), np.diag(co.d2))
    _, A0, A_i, _ = affine
    checks = []
    k = len(rows) + 1
    for l in sorted(set(box.l_bounds)):
        Xd, Yd = Xd_Yd(l)
        C = np.concatenate([np.sqrt(q)[rows, None, None] * mul(T, Xd)[rows, :s_cols],
                            np.sqrt(r) * co.sigma_u * Yd[:, :s_cols]], axis=0)
        S = at("S", l)
        lifted = np.concatenate([np.concatenate([S, C.transpose(1, 0, 2)], axis=1),
                                 np.concatenate([C, prog.const(np.eye(k))], axis=1)], axis=0)
        checks.append((f"lifted_cost[l={l:.6g}]", lifted, 1))
        I5 = prog.const(np.eye(N_AUG))
        checks.append((f"lmi7[l={l:.6g}]", np.concatenate(
            [np.concatenate([prog.expr("Z"), I5], axis=1),
             np.concatenate([I5, at("X11", l)], axis=1)], axis=0), 1))
    for l in l_nodes:
        Xd, Yd = Xd_Yd(l)
        S_full = np.zeros((N_DESC, N_DESC, 1 + prog.n))
        S_full[:s_cols, :s_cols] = at("S", l)
        for ld, ldd in rate_corners(box):
            A_hat = D @ (A0 + l * A_i[0] + ld * A_i[1] + ldd * A_i[2]) @ T
            E = he(mul(A_hat, Xd) - mul(co.B_hat, Yd)) + S_full
            if x_dep:
                E[:N_AUG, :N_AUG] -= ld * part("X11", 1)
            checks.append((f"lmi5_lifted[l={l:.6g},ld={ld:.4g},ldd={ldd:.4g}]", E, -1))
    for name, E, sign in checks:
        prog.psd(name, sign * E, margin)
    Ti = np.linalg.inv(co.T1)
    return prog, checks, Ti @ Ti.T


def scheduled_to_paper(co, prog, x):
    """Map the scaled point to the paper's coordinates (the congruence of Theorem 1)."""
    T1, t2, d2, su = co.T1, co.t2, co.d2, co.sigma_u
    Ti = np.linalg.inv(T1)

    def val(name):
        return [prog.value(f"{name}{i}", x) if f"{name}{i}" in prog.vars else
                np.zeros(prog.vars[f"{name}0"][0]) for i in (0, 1)]

    X11 = tuple(0.5 * (T1 @ M @ T1.T + (T1 @ M @ T1.T).T) for M in val("X11"))
    X21 = tuple(t2[:, None] * M @ T1.T for M in val("X21"))
    X22 = tuple(t2[:, None] * M / d2[None, :] for M in val("X22"))
    Y = tuple((su * M @ T1.T).reshape(-1) for M in val("Y"))
    Z = Ti.T @ prog.value("Z", x) @ Ti
    return X11, X21, X22, Y, 0.5 * (Z + Z.T)
