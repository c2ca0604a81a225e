"""Compiled right-hand side of the closed loop (numba, ``cache=True``), shared by the
fixed-step driver (:mod:`.kernel`) and the error-controlled driver (:mod:`.adaptive`).

What is integrated is described in :mod:`jibcrane_core.mathematics.simulate`; the parameter
vector ``sp`` that every function reads is laid out by
:mod:`jibcrane_core.mathematics.simulate.layout` (offsets ``I_*`` as compile-time constants).
The plant (``model.accelerations_affine_in_force``, eq. (25) / Lagrange) and the law (14)
(``reference.sigma_modification_rate``) are compiled from their numpy homes, so neither
formula exists twice.

Public: :func:`rhs` (the right-hand side in one friction mode), :func:`profile` (the hoist
profile ``l(t)``), :func:`push_and_threshold` and :func:`mode_at_rest` (the stick-slip
mode logic), :func:`segment_at` (the Coulomb segment of eq. (36) a run starts in), and the single-point evaluators :func:`eval_profile`, :func:`eval_rhs`,
:func:`eval_acc` used by the Python API and the tests. :data:`SOURCE_STAMP` fingerprints
the sources compiled into the drivers' caches (see :func:`check_compiled_stamp`).
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numba
import numpy as np

from .. import friction, model, reference
from ..friction import (
    kinetic_scalar, paper_scalar, segment_scalar, tanh_scalar, threshold_scalar,
)
from . import layout
from .layout import (
    CH_FRICTION, CH_L, CH_L_D, CH_L_DD, CH_MODE, CH_U, CH_U_AD, I_AM, I_BS, I_FMODEL, I_FR,
    I_GS, I_K, I_KTAB, I_MRAC, I_PAR, I_PB, I_PBTAB, I_PLANT, I_PROF, I_R, I_SCH_L, I_SCHED,
    I_SIG, I_UMAX, I_VEPS, N_FR, N_PAR, N_STATE, STAMP,
)

__all__ = ["profile", "gain_node", "acc_affine", "rhs", "push_and_threshold", "segment_at",
           "mode_at_rest",
           "illinois_next", "illinois_update",
           "record", "eval_profile", "eval_rhs", "eval_acc", "SOURCE_STAMP",
           "check_compiled_stamp"]


def _source_stamp():
    """Layout stamp and a hash of every source inlined into the compiled drivers.

    numba caches a function against its own file only; the drivers compile this module,
    the friction laws, the plant and the law (14) into their machine code, so a change in
    any of them must invalidate their caches.
    """
    digest = hashlib.sha256(repr(STAMP).encode())
    for mod in (layout, friction, model, reference):
        digest.update(Path(mod.__file__).read_bytes())
    digest.update(Path(__file__).read_bytes())
    return int(digest.hexdigest()[:15], 16)


#: Fingerprint of the layout and of the sources compiled into the drivers.
SOURCE_STAMP = _source_stamp()


def check_compiled_stamp(stamp_function, path):
    """Drop a numba cache of the driver at ``path`` compiled from other sources.

    ``stamp_function`` is the driver's compiled function returning :data:`SOURCE_STAMP`; if
    its cached value differs, every cache file of the driver is deleted (numba then compiles
    afresh on first call) and the stamp function recompiled.
    """
    if stamp_function() == SOURCE_STAMP:
        return
    path = Path(path)
    for pattern in (f"{path.stem}.*.nbi", f"{path.stem}.*.nbc"):
        for stale in (path.parent / "__pycache__").glob(pattern):
            stale.unlink(missing_ok=True)
    stamp_function.recompile()
    if stamp_function() != SOURCE_STAMP:
        raise ImportError(f"the numba cache of {path} could not be refreshed; delete "
                          f"{path.parent / '__pycache__'}")


@numba.njit(cache=True, inline="always")
def profile(t, l0, l1, t0, T):
    """Quintic (minimum-jerk) rope length ``(l, l', l'')`` of :class:`HoistProfile`."""
    if T <= 0.0:
        return l0, 0.0, 0.0
    s = (t - t0) / T
    if s <= 0.0:
        return l0, 0.0, 0.0
    if s >= 1.0:
        return l1, 0.0, 0.0
    d = l1 - l0
    l = l0 + d * s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
    ld = d / T * 30.0 * s * s * (1.0 - s) * (1.0 - s)
    ldd = d / (T * T) * 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s)
    return l, ld, ldd


@numba.njit(cache=True, inline="always")
def gain_node(l, sp):
    """Fractional node index of ``l`` in the gain table, clamped to its range."""
    n = sp[I_SCH_L + 2]
    kb = (l - sp[I_SCH_L]) / sp[I_SCH_L + 1]
    if kb <= 0.0:
        return 0.0
    if kb >= n - 1.0:
        return n - 1.0
    return kb


_accelerations = numba.njit(cache=True, inline="always")(model.accelerations_affine_in_force)
_sigma_law = numba.njit(cache=True, inline="always")(reference.sigma_modification_rate)


@numba.njit(cache=True, inline="always")
def acc_affine(nonlinear, m_j, m_p, g, gam, gd, l, ld, ldd):
    """Accelerations as ``q'' = a + b f`` (f = net horizontal force on the trolley).

    Compiles ``model.accelerations_affine_in_force``: nonlinear = the Lagrange equations,
    linear = eq. (25) (sin -> gamma, cos -> 1, no gamma'^2 term).
    """
    if nonlinear:
        return _accelerations(m_j, m_p, g, math.sin(gam), math.cos(gam), gd, l, ld, ldd, True)
    return _accelerations(m_j, m_p, g, gam, 1.0, gd, l, ld, ldd, False)


@numba.njit(cache=True)
def rhs(t, s, sp, mode, seg, ds):
    """Closed-loop right-hand side; returns ``(u, u_ad, F_n, l, l', l'')``.

    ``mode`` matters for stick-slip only: 0 stuck (xi, xi' frozen, F_n = net push), +-1 sliding.
    ``seg`` is the segment of eq. (36) whose Coulomb level the friction uses
    (``friction.segment_scalar``), held by the drivers between located break crossings.
    """
    l, ld, ldd = profile(t, sp[I_PROF], sp[I_PROF + 1], sp[I_PROF + 2], sp[I_PROF + 3])
    xi = s[0]
    gam = s[1]
    xid = s[2]
    gd = s[3]
    z = s[4]
    sched = sp.size > N_PAR and sp[I_SCHED] > 0.0
    w = 0.0
    j0 = 0
    if sched:
        kb = gain_node(l, sp)
        w = kb - math.floor(kb)
        j0 = int(kb - w)
        u = 0.0
        for i in range(5):
            k0 = sp[I_KTAB + 5 * j0 + i]
            ki = k0 if w == 0.0 else k0 + w * (sp[I_KTAB + 5 * (j0 + 1) + i] - k0)
            u -= ki * s[i]
    else:
        u = -(sp[I_K] * xi + sp[I_K + 1] * gam + sp[I_K + 2] * xid + sp[I_K + 3] * gd
              + sp[I_K + 4] * z)
    mrac = sp[I_MRAC] > 0.0
    u_ad = 0.0
    if mrac:
        # eq. (13) with phi = [xi, 0, xi', 0] (eq. 34)
        u_ad = s[10] * xi + s[12] * xid
        u -= u_ad
    umax = sp[I_UMAX]
    if u > umax:
        u = umax
    elif u < -umax:
        u = -umax
    m_j = sp[I_PAR]
    m_p = sp[I_PAR + 1]
    k_t = sp[I_PAR + 2]
    g = sp[I_PAR + 3]
    force = k_t * u
    a_xi, a_g, b_xi, b_g = acc_affine(sp[I_PLANT] > 0.0, m_j, m_p, g, gam, gd, l, ld, ldd)
    fm = sp[I_FMODEL]
    fr = sp[I_FR:I_FR + N_FR]
    fc = fr[2 + seg]  # the held segment's Coulomb level
    stuck = False
    if fm == 1.0:
        if mode == 0:
            stuck = True
            f_net = -a_xi / b_xi  # the net force that keeps xi'' = 0
            Fn = force - f_net
        else:
            Fn = kinetic_scalar(fr, fc, xid, float(mode))
    elif fm == 2.0:
        Fn = paper_scalar(fr, fc, xid, u)
    elif fm == 3.0:
        Fn = tanh_scalar(fr, fc, xid, sp[I_VEPS])
    else:
        Fn = 0.0
    if stuck:
        ds[0] = 0.0
        ds[2] = 0.0
        ds[3] = a_g + b_g * f_net
    else:
        f = force - Fn
        ds[0] = xid
        ds[2] = a_xi + b_xi * f
        ds[3] = a_g + b_g * f
    ds[1] = gd
    ds[4] = sp[I_R] - (xi - l * gam)
    if mrac:
        p = 1.0 / l
        eTPB = 0.0
        for i in range(5):
            acc = 0.0
            for j in range(5):
                k = 5 * i + j
                acc += (sp[I_AM + k] + l * sp[I_AM + 25 + k] + p * sp[I_AM + 50 + k]) * s[5 + j]
            if i == 4:
                acc += sp[I_R]  # B_r r
            ds[5 + i] = acc
        if sched:
            # scheduled reference model: A_m(l) = A_open(l) - B(l) K(l) (A_terms hold A_open)
            kx = 0.0
            for i in range(5):
                k0 = sp[I_KTAB + 5 * j0 + i]
                ki = k0 if w == 0.0 else k0 + w * (sp[I_KTAB + 5 * (j0 + 1) + i] - k0)
                kx += ki * s[5 + i]
            for i in range(5):
                ds[5 + i] -= (sp[I_BS + i] + p * sp[I_BS + 5 + i]) * kx
        for i in range(5):
            if sched:  # P(l) B(l) tabulated on the gain's nodes
                b0 = sp[I_PBTAB + 5 * j0 + i]
                pbi = b0 if w == 0.0 else b0 + w * (sp[I_PBTAB + 5 * (j0 + 1) + i] - b0)
                eTPB += (s[5 + i] - s[i]) * pbi
            else:
                eTPB += (s[5 + i] - s[i]) * (sp[I_PB + i] + p * sp[I_PB + 5 + i])
        # eq. (14): W' = -gamma_s phi e^T P B - sigma W, phi = [xi, 0, xi', 0]
        gs = sp[I_GS]
        sig = sp[I_SIG]
        ds[10] = _sigma_law(s[10], xi, eTPB, gs, sig)
        ds[11] = _sigma_law(s[11], 0.0, eTPB, gs, sig)
        ds[12] = _sigma_law(s[12], xid, eTPB, gs, sig)
        ds[13] = _sigma_law(s[13], 0.0, eTPB, gs, sig)
    else:
        for i in range(5, N_STATE):
            ds[i] = 0.0
    return u, u_ad, Fn, l, ld, ldd


@numba.njit(cache=True)
def push_and_threshold(t, s, sp, seg, scratch):
    """Net applied force the stuck friction must cancel, and the break-away threshold of
    segment ``seg``."""
    Fn = rhs(t, s, sp, 0, seg, scratch)[2]
    return Fn, threshold_scalar(sp[I_FR:I_FR + N_FR], sp[I_FR + 2 + seg])


@numba.njit(cache=True)
def segment_at(s, sp):
    """Segment of eq. (36) holding the trolley position ``s[0]`` (printed boundaries)."""
    return segment_scalar(sp[I_FR:I_FR + N_FR], s[0])


@numba.njit(cache=True)
def mode_at_rest(t, s, sp, seg, scratch):
    """Stick-slip mode of a trolley at rest: 0 if the push is within the threshold, else the
    direction it breaks away in."""
    N, thr = push_and_threshold(t, s, sp, seg, scratch)
    if abs(N) <= thr:
        return 0
    return 1 if N > 0.0 else -1


@numba.njit(cache=True, inline="always")
def illinois_next(a, b, g_a, g_b):
    """Next trial point of the Illinois regula falsi on ``[a, b]`` (bisection if degenerate).

    The stick-slip and Coulomb-break events of both drivers are located with it:
    ``g(a) > 0 > g(b)``.
    """
    if g_a == 0.0 or g_b == g_a:
        return 0.5 * (a + b)
    c = b - g_b * (b - a) / (g_b - g_a)
    if not (a < c < b):
        c = 0.5 * (a + b)
    return c


@numba.njit(cache=True, inline="always")
def illinois_update(a, b, g_a, g_b, side, c, g_c):
    """The bracket after evaluating ``g(c) = g_c``: ``(a, b, g_a, g_b, side, found)``.

    The end kept twice in a row has its value halved (the Illinois modification), so the
    bracket shrinks from both sides; ``found`` when ``g_c == 0`` (then ``b = c``).
    """
    if g_c > 0.0:
        if side == -1:
            g_b *= 0.5
        return c, b, g_c, g_b, -1, False
    if g_c < 0.0:
        if side == 1:
            g_a *= 0.5
        return a, c, g_a, g_c, 1, False
    return a, c, g_a, g_c, side, True


@numba.njit(cache=True)
def record(t, s, sp, mode, seg, scratch, rec, j):
    """Write the state and the signals of the right-hand side at ``t`` into ``rec[:, j]``."""
    u, u_ad, Fn, l, ld, ldd = rhs(t, s, sp, mode, seg, scratch)
    for i in range(N_STATE):
        rec[i, j] = s[i]
    rec[CH_U, j] = u
    rec[CH_U_AD, j] = u_ad
    rec[CH_FRICTION, j] = Fn
    rec[CH_L, j] = l
    rec[CH_L_D, j] = ld
    rec[CH_L_DD, j] = ldd
    rec[CH_MODE, j] = mode


@numba.njit(cache=True)
def eval_profile(t, l0, l1, t0, T, out):
    for i in range(t.size):
        out[0, i], out[1, i], out[2, i] = profile(t[i], l0, l1, t0, T)


@numba.njit(cache=True)
def eval_rhs(t, s, sp, mode, ds):
    """:func:`rhs` at one point, the Coulomb segment taken from the position."""
    return rhs(t, s, sp, mode, segment_at(s, sp), ds)


@numba.njit(cache=True)
def eval_acc(nonlinear, m_j, m_p, g, gam, gd, l, ld, ldd, f, out):
    for i in range(gam.size):
        a_xi, a_g, b_xi, b_g = acc_affine(nonlinear, m_j, m_p, g, gam[i], gd[i], l[i], ld[i],
                                           ldd[i])
        out[0, i] = a_xi + b_xi * f[i]
        out[1, i] = a_g + b_g * f[i]
