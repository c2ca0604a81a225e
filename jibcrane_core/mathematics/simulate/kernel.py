"""Fixed-step driver of the closed-loop simulator: classical RK4 with the location of the
stick-slip events and of the crossings of the Coulomb breaks of eq. (36), and the run loops
(numba, ``cache=True``).

A step is integrated in one stick-slip mode and one Coulomb segment (``friction.segment_scalar``);
a step that ends past a mode change or on the other side of a break is cut at the crossing,
located by Illinois regula falsi on the RK4 step length, and continued from there in the new
mode or segment. A step that crosses neither is the plain RK4 step.

The right-hand side is :func:`jibcrane_core.mathematics.simulate.rhs.rhs`; the
error-controlled driver (the default) is :mod:`jibcrane_core.mathematics.simulate.adaptive`.
Entry points (all others are private): :func:`run_batch` (one scenario per thread) and
:func:`run_serial`; both fill ``diag`` with :data:`layout.DIAG_FIELDS` (:func:`loop.finish`).
"""

from __future__ import annotations

import numba
import numpy as np

from ..friction import segment_break, segment_scalar
from .layout import I_FMODEL, I_FR, I_TS, N_FR, N_STATE
from .loop import finish, run_status, start, take_sample
from .rhs import (
    SOURCE_STAMP, check_compiled_stamp, illinois_next, illinois_update, push_and_threshold, record,
    mode_at_rest, rhs,
)

__all__ = ["MAX_EVENTS_PER_STEP", "run_batch", "run_serial"]

#: Events (stick-slip, Coulomb breaks) located within one step; beyond, the step ends in the
#: current mode and segment.
MAX_EVENTS_PER_STEP = 8


@numba.njit(cache=True)
def _rk4(t, s, sp, mode, seg, h, out, k1, k2, k3, k4, tmp):
    rhs(t, s, sp, mode, seg, k1)
    for i in range(N_STATE):
        tmp[i] = s[i] + 0.5 * h * k1[i]
    rhs(t + 0.5 * h, tmp, sp, mode, seg, k2)
    for i in range(N_STATE):
        tmp[i] = s[i] + 0.5 * h * k2[i]
    rhs(t + 0.5 * h, tmp, sp, mode, seg, k3)
    for i in range(N_STATE):
        tmp[i] = s[i] + h * k3[i]
    rhs(t + h, tmp, sp, mode, seg, k4)
    for i in range(N_STATE):
        out[i] = s[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@numba.njit(cache=True)
def _event_g(kind, t, s, sp, mode, seg, brk, tau, out, k1, k2, k3, k4, tmp):
    """Event function after an RK4 step of length tau: kind 0 (sliding) the velocity in the
    sliding direction, 1 (stuck) the margin to break-away, 2 the distance to the Coulomb break
    ``brk = (position, direction)`` ahead."""
    _rk4(t, s, sp, mode, seg, tau, out, k1, k2, k3, k4, tmp)
    if kind == 0:  # sliding: velocity in the sliding direction
        return mode * out[2]
    if kind == 2:  # Coulomb break at brk[0] ahead in direction brk[1]: distance to it
        return brk[1] * (brk[0] - out[0])
    N, thr = push_and_threshold(t + tau, out, sp, seg, k1)
    return thr - abs(N)  # stuck: margin to break-away


@numba.njit(cache=True)
def _locate(kind, t, s, sp, mode, seg, brk, g_a, b, g_b, out, k1, k2, k3, k4, tmp):
    """Illinois regula falsi for g(tau) = 0 on (0, b], g(0) >= 0 > g(b); returns the far end."""
    a = 0.0
    side = 0
    for _ in range(80):
        if b - a <= 1e-13 * (b + 1e-300):
            break
        c = illinois_next(a, b, g_a, g_b)
        g_c = _event_g(kind, t, s, sp, mode, seg, brk, c, out, k1, k2, k3, k4, tmp)
        a, b, g_a, g_b, side, found = illinois_update(a, b, g_a, g_b, side, c, g_c)
        if found:
            break
    return b


@numba.njit(cache=True)
def _step(t, s, sp, mode, seg, h, ws):
    """One step of length h with stick-slip and Coulomb-break events; updates s, returns
    (mode, seg, events, capped)."""
    out, k1, k2, k3, k4, tmp, brk = ws[0], ws[1], ws[2], ws[3], ws[4], ws[5], ws[6]
    fm = sp[I_FMODEL]
    if fm == 0.0:
        _rk4(t, s, sp, mode, seg, h, out, k1, k2, k3, k4, tmp)
        s[:] = out
        return mode, seg, 0, 0
    fr = sp[I_FR:I_FR + N_FR]
    rem = h
    tl = t
    events = 0
    while True:
        _rk4(tl, s, sp, mode, seg, rem, out, k1, k2, k3, k4, tmp)
        if events >= MAX_EVENTS_PER_STEP:
            s[:] = out
            if fm != 1.0 or mode != 0:  # the segment the step ended in, unlocated
                seg = segment_scalar(fr, s[0])
            return mode, seg, events, 1
        kind = -1
        tau = rem
        if fm == 1.0 and mode != 0:
            g_end = mode * out[2]
            if g_end <= 0.0:
                g0 = mode * s[2]
                tau = _locate(0, tl, s, sp, mode, seg, brk, g0, rem, g_end,
                              out, k1, k2, k3, k4, tmp)
                _rk4(tl, s, sp, mode, seg, tau, out, k1, k2, k3, k4, tmp)
                kind = 0
        elif fm == 1.0:
            N, thr = push_and_threshold(tl + rem, out, sp, seg, k1)
            if abs(N) > thr:
                N0, thr0 = push_and_threshold(tl, s, sp, seg, k1)
                tau = _locate(1, tl, s, sp, 0, seg, brk, thr0 - abs(N0), rem, thr - abs(N),
                              out, k1, k2, k3, k4, tmp)
                _rk4(tl, s, sp, 0, seg, tau, out, k1, k2, k3, k4, tmp)
                kind = 1
        seg_to = segment_scalar(fr, out[0])
        if seg_to != seg and (fm != 1.0 or mode != 0):  # a break crossed (the first one)
            brk[0], brk[1] = segment_break(fr, seg, seg_to)
            g_end = brk[1] * (brk[0] - out[0])
            if g_end < 0.0:  # else the (sub)step ends on the break itself
                tau = _locate(2, tl, s, sp, mode, seg, brk, brk[1] * (brk[0] - s[0]), tau,
                              g_end, out, k1, k2, k3, k4, tmp)
                _rk4(tl, s, sp, mode, seg, tau, out, k1, k2, k3, k4, tmp)
            kind = 2
        if kind < 0:
            s[:] = out
            return mode, seg, events, 0
        s[:] = out
        tl += tau
        rem -= tau
        if kind == 0:
            s[2] = 0.0  # exactly at rest
            mode = mode_at_rest(tl, s, sp, seg, k1)
        elif kind == 1:
            N1 = push_and_threshold(tl, s, sp, seg, k1)[0]
            mode = 1 if N1 > 0.0 else -1
        else:
            seg += 1 if brk[1] > 0.0 else -1
        events += 1
        if rem <= 1e-15 * h:
            return mode, seg, events, 0


@numba.njit(cache=True)
def _run_one(sp, x0, h, n_steps, rec_every, rec, diag):
    """Integrate one scenario with ``n_steps`` RK4 steps of ``h``; fills diag (DIAG_FIELDS)."""
    ws = np.empty((7, N_STATE))
    s = x0.copy()
    mode, seg = start(s, sp, ws[1], rec)
    # sampled-data controller: a sample every `every` steps (sample_time = every * h)
    every = int(round(sp[I_TS] / h)) if sp[I_TS] > 0.0 else 0
    j = 1
    n_events = 0
    caps = 0
    status = 0
    t_fail = np.nan
    for n in range(n_steps):
        mode, seg, ev, cap = _step(n * h, s, sp, mode, seg, h, ws)
        n_events += ev
        caps += cap
        t = (n + 1) * h
        status = run_status(s, sp)
        if status != 0:
            t_fail = t
            break
        if every > 0 and (n + 1) % every == 0:
            mode, broke_away = take_sample(t, s, sp, (n + 1) // every, mode, seg, ws[1])
            n_events += broke_away
        if (n + 1) % rec_every == 0 and j < rec.shape[1]:
            record(t, s, sp, mode, seg, ws[1], rec, j)
            j += 1
    steps = n_steps if status == 0 else int(round(t_fail / h))
    finish(rec, j, diag, status, t_fail, n_events, caps, steps, 0, 4 * steps)


@numba.njit(cache=True, parallel=True, nogil=True)
def run_batch(sp_all, x0_all, h, n_steps, rec_every, rec_all, diag_all, run_mask):
    for b in numba.prange(sp_all.shape[0]):
        if run_mask[b]:
            _run_one(sp_all[b], x0_all[b], h, n_steps, rec_every, rec_all[b], diag_all[b])


@numba.njit(cache=True, nogil=True)
def run_serial(sp_all, x0_all, h, n_steps, rec_every, rec_all, diag_all, run_mask):
    for b in range(sp_all.shape[0]):
        if run_mask[b]:
            _run_one(sp_all[b], x0_all[b], h, n_steps, rec_every, rec_all[b], diag_all[b])


@numba.njit(cache=True)
def _compiled_stamp():
    """:data:`rhs.SOURCE_STAMP` as compiled into the fixed-step driver's cached machine code."""
    return SOURCE_STAMP


check_compiled_stamp(_compiled_stamp, __file__)
