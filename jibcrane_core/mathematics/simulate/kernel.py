"""Fixed-step driver of the closed-loop simulator: classical RK4 with stick-slip event
location and the run loops (numba, ``cache=True``).

The right-hand side is :func:`jibcrane_core.mathematics.simulate.rhs.rhs`; the
error-controlled driver (the default) is :mod:`jibcrane_core.mathematics.simulate.adaptive`.
Entry points (all others are private): :func:`run_batch` (one scenario per thread) and
:func:`run_serial`; both fill ``diag`` with :data:`DIAG_FIELDS`.
"""

from __future__ import annotations

import numba
import numpy as np

from .layout import DIAG_FIELDS, I_FMODEL, I_GLIM, I_TS, I_XLIM, N_STATE
from .rhs import (
    SOURCE_STAMP, check_compiled_stamp, illinois_next, illinois_update, mode_at_rest,
    push_and_threshold, record, rhs, sample_controller,
)

__all__ = ["MAX_EVENTS_PER_STEP", "run_batch", "run_serial"]

#: Stick-slip events located within one step; beyond, the step ends in the current mode.
MAX_EVENTS_PER_STEP = 8


@numba.njit(cache=True)
def _rk4(t, s, sp, mode, h, out, k1, k2, k3, k4, tmp):
    rhs(t, s, sp, mode, k1)
    for i in range(N_STATE):
        tmp[i] = s[i] + 0.5 * h * k1[i]
    rhs(t + 0.5 * h, tmp, sp, mode, k2)
    for i in range(N_STATE):
        tmp[i] = s[i] + 0.5 * h * k2[i]
    rhs(t + 0.5 * h, tmp, sp, mode, k3)
    for i in range(N_STATE):
        tmp[i] = s[i] + h * k3[i]
    rhs(t + h, tmp, sp, mode, k4)
    for i in range(N_STATE):
        out[i] = s[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@numba.njit(cache=True)
def _event_g(kind, t, s, sp, mode, tau, out, k1, k2, k3, k4, tmp):
    _rk4(t, s, sp, mode, tau, out, k1, k2, k3, k4, tmp)
    if kind == 0:  # sliding: velocity in the sliding direction
        return mode * out[2]
    N, thr = push_and_threshold(t + tau, out, sp, k1)
    return thr - abs(N)  # stuck: margin to break-away


@numba.njit(cache=True)
def _locate(kind, t, s, sp, mode, g_a, b, g_b, out, k1, k2, k3, k4, tmp):
    """Illinois regula falsi for g(tau) = 0 on (0, b], g(0) >= 0 > g(b); returns the far end."""
    a = 0.0
    side = 0
    for _ in range(80):
        if b - a <= 1e-13 * (b + 1e-300):
            break
        c = illinois_next(a, b, g_a, g_b)
        g_c = _event_g(kind, t, s, sp, mode, c, out, k1, k2, k3, k4, tmp)
        a, b, g_a, g_b, side, found = illinois_update(a, b, g_a, g_b, side, c, g_c)
        if found:
            break
    return b


@numba.njit(cache=True)
def _step(t, s, sp, mode, h, ws):
    """One step of length h with stick-slip events; updates s, returns (mode, events, capped)."""
    out = ws[0]
    k1 = ws[1]
    k2 = ws[2]
    k3 = ws[3]
    k4 = ws[4]
    tmp = ws[5]
    if sp[I_FMODEL] != 1.0:
        _rk4(t, s, sp, mode, h, out, k1, k2, k3, k4, tmp)
        s[:] = out
        return mode, 0, 0
    rem = h
    tl = t
    events = 0
    while True:
        _rk4(tl, s, sp, mode, rem, out, k1, k2, k3, k4, tmp)
        if events >= MAX_EVENTS_PER_STEP:
            s[:] = out
            return mode, events, 1
        if mode != 0:
            g_end = mode * out[2]
            if g_end > 0.0:
                s[:] = out
                return mode, events, 0
            g0 = mode * s[2]
            tau = _locate(0, tl, s, sp, mode, g0, rem, g_end, out, k1, k2, k3, k4, tmp)
            _rk4(tl, s, sp, mode, tau, out, k1, k2, k3, k4, tmp)
            s[:] = out
            s[2] = 0.0  # exactly at rest
            tl += tau
            rem -= tau
            mode = mode_at_rest(tl, s, sp, k1)
        else:
            N, thr = push_and_threshold(tl + rem, out, sp, k1)
            if abs(N) <= thr:
                s[:] = out
                return mode, events, 0
            N0, thr0 = push_and_threshold(tl, s, sp, k1)
            tau = _locate(1, tl, s, sp, 0, thr0 - abs(N0), rem, thr - abs(N),
                          out, k1, k2, k3, k4, tmp)
            _rk4(tl, s, sp, 0, tau, out, k1, k2, k3, k4, tmp)
            s[:] = out
            tl += tau
            rem -= tau
            N1 = push_and_threshold(tl, s, sp, k1)[0]
            mode = 1 if N1 > 0.0 else -1
        events += 1
        if rem <= 1e-15 * h:
            return mode, events, 0


@numba.njit(cache=True)
def _run_one(sp, x0, h, n_steps, rec_every, rec, diag):
    """Integrate one scenario with ``n_steps`` RK4 steps of ``h``; fills diag (DIAG_FIELDS)."""
    ws = np.empty((6, N_STATE))
    s = x0.copy()
    # sampled-data controller: a sample every `every` steps (sample_time = every * h)
    every = int(round(sp[I_TS] / h)) if sp[I_TS] > 0.0 else 0
    if every > 0:
        sample_controller(0.0, s, sp, 0)
    mode = 0
    if sp[I_FMODEL] == 1.0:
        if s[2] == 0.0:
            mode = mode_at_rest(0.0, s, sp, ws[1])
        else:
            mode = 1 if s[2] > 0.0 else -1
    record(0.0, s, sp, mode, ws[1], rec, 0)
    n_rec = rec.shape[1]
    j = 1
    n_events = 0
    caps = 0
    status = 0
    t_fail = np.nan
    xlim = sp[I_XLIM]
    glim = sp[I_GLIM]
    for n in range(n_steps):
        t = n * h
        mode, ev, cap = _step(t, s, sp, mode, h, ws)
        n_events += ev
        caps += cap
        bad = False
        for i in range(N_STATE):
            if not np.isfinite(s[i]):
                bad = True
        if bad:
            status = 2
        elif abs(s[0]) > xlim or abs(s[1]) > glim:
            status = 1
        if status != 0:
            t_fail = (n + 1) * h
            break
        if every > 0 and (n + 1) % every == 0:
            # a new command from this sample on (the value recorded here is the new one)
            sample_controller((n + 1) * h, s, sp, (n + 1) // every)
            if mode == 0 and sp[I_FMODEL] == 1.0:  # the new push may break the trolley away
                mode = mode_at_rest((n + 1) * h, s, sp, ws[1])
                if mode != 0:
                    n_events += 1
        if (n + 1) % rec_every == 0 and j < n_rec:
            record((n + 1) * h, s, sp, mode, ws[1], rec, j)
            j += 1
    n_valid = j
    for jj in range(j, n_rec):  # hold the last valid sample (flagged by status)
        for i in range(rec.shape[0]):
            rec[i, jj] = rec[i, j - 1]
    diag[0] = status
    diag[1] = t_fail
    diag[2] = n_events
    diag[3] = caps
    diag[4] = n_valid
    diag[5] = n_steps if status == 0 else int(round(t_fail / h))
    diag[6] = 0
    diag[7] = 4 * diag[5]


@numba.njit(cache=True, parallel=True)
def run_batch(sp_all, x0_all, h, n_steps, rec_every, rec_all, diag_all, run_mask):
    for b in numba.prange(sp_all.shape[0]):
        if run_mask[b]:
            _run_one(sp_all[b], x0_all[b], h, n_steps, rec_every, rec_all[b], diag_all[b])


@numba.njit(cache=True)
def run_serial(sp_all, x0_all, h, n_steps, rec_every, rec_all, diag_all, run_mask):
    for b in range(sp_all.shape[0]):
        if run_mask[b]:
            _run_one(sp_all[b], x0_all[b], h, n_steps, rec_every, rec_all[b], diag_all[b])


@numba.njit(cache=True)
def _compiled_stamp():
    """:data:`rhs.SOURCE_STAMP` as compiled into this module's cached machine code."""
    return SOURCE_STAMP


check_compiled_stamp(_compiled_stamp, __file__)
if len(DIAG_FIELDS) != 8:
    raise RuntimeError("the driver writes 8 diagnostics (layout.DIAG_FIELDS)")
