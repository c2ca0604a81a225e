"""Error-controlled driver of the closed-loop simulator (the default): the embedded
Bogacki–Shampine 3(2) pair with step-size control, stick-slip transitions, the crossings of
the Coulomb breaks of eq. (36) and the hoist profile's corners as events, output on the sampling grid by cubic Hermite interpolation
(numba, ``cache=True``).

Method
------
Each step of length ``h`` takes the third-order Bogacki–Shampine solution (three new
right-hand sides; the fourth, at the step's end, is the next step's first, FSAL) and
estimates its local error by the embedded second-order solution. The step is accepted when
``max_i |e_i| / (atol + rtol max(|y_i(t)|, |y_i(t+h)|)) <= 1`` and the next step is
``h * min(5, max(0.2, 0.9 err^(-1/3)))`` (not grown after a rejection), between
:data:`H_MIN` and :data:`H_MAX`. A step that would be shorter than :data:`H_MIN` is accepted
as it is (the discontinuous ``"paper"`` law at zero velocity); more than :data:`MAX_STEPS`
steps end the run with status ``"step_limit"``.

The stable step of the explicit pair is bounded by the fastest closed-loop pole
(``h |lambda| <~ 2.5``), so a stiff design is integrated at the step its poles allow, with
no step to choose by hand.

Events
------
The hoist profile's corners ``t_start`` and ``t_start + duration`` (where ``l'''`` jumps)
are step ends, never stepped over. With stick-slip friction, an accepted step that ends past
a mode change (sliding: the velocity in the sliding direction has become <= 0; stuck: the
net applied force exceeds the break-away threshold) is cut at the crossing, located by
Illinois regula falsi on the step's Hermite interpolant (to 1e-13 of the step); the mode
logic at the crossing is the fixed-step driver's (:mod:`.kernel`). Every law with a
Coulomb term (stick-slip while sliding, eq. (24) literally, tanh) is integrated in one
segment of eq. (36) at a time: a step (or the part of it before its mode change) that ends
on the other side of a break is cut at the crossing, located the same way, and the segment
switches there. More than :data:`MAX_EVENTS_IN_A_ROW` consecutive events without an
event-free step are counted in ``event_cap_hits`` and the step is kept in its mode (a
break crossed then switches the segment at the step's end, unlocated).

Output
------
Samples at ``j dt_out`` are the step's cubic Hermite interpolant (the pair's own third-order
dense output) in the step's mode, a sample at a step's end (or at an event) the state
itself in the mode after the event. Entry points: :func:`run_batch` (one scenario per thread)
and :func:`run_serial`; both fill ``diag`` with :data:`layout.DIAG_FIELDS`.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..friction import segment_break, segment_scalar
from .layout import DIAG_FIELDS, I_FMODEL, I_FR, I_GLIM, I_PROF, I_TS, I_XLIM, N_FR, N_STATE
from .rhs import (
    SOURCE_STAMP, check_compiled_stamp, illinois_next, illinois_update, mode_at_rest,
    push_and_threshold, record, rhs, sample_controller, segment_at,
)

__all__ = ["H_MIN", "H_MAX", "H_START", "MAX_STEPS", "MAX_EVENTS_IN_A_ROW", "STATUS_STEP_LIMIT",
           "run_batch", "run_serial"]

#: Shortest step [s]; a step this short is accepted whatever its error estimate.
H_MIN = 1e-7
#: Longest step [s].
H_MAX = 0.05
#: First trial step [s].
H_START = 1e-4
#: Accepted plus rejected steps after which a run is abandoned (status ``"step_limit"``).
MAX_STEPS = 20_000_000
#: Consecutive events (stick-slip, Coulomb breaks) after which a step is kept in its mode
#: (counted).
MAX_EVENTS_IN_A_ROW = 8
#: Status code of a run abandoned after :data:`MAX_STEPS` (``run.STATUS_NAMES``).
STATUS_STEP_LIMIT = 4


@numba.njit(cache=True)
def _bs32(t, s, f0, sp, mode, seg, h, rtol, atol, y1, f1, k2, k3, tmp):
    """One Bogacki–Shampine step from ``(t, s)`` with ``f0 = rhs(t, s)``: ``y1``, ``f1`` at
    ``t + h``; returns the scaled max-norm of the local error estimate."""
    for i in range(N_STATE):
        tmp[i] = s[i] + 0.5 * h * f0[i]
    rhs(t + 0.5 * h, tmp, sp, mode, seg, k2)
    for i in range(N_STATE):
        tmp[i] = s[i] + 0.75 * h * k2[i]
    rhs(t + 0.75 * h, tmp, sp, mode, seg, k3)
    for i in range(N_STATE):
        y1[i] = s[i] + h * (2.0 / 9.0 * f0[i] + 1.0 / 3.0 * k2[i] + 4.0 / 9.0 * k3[i])
    rhs(t + h, y1, sp, mode, seg, f1)
    err = 0.0
    for i in range(N_STATE):
        e = h * (-5.0 / 72.0 * f0[i] + 1.0 / 12.0 * k2[i] + 1.0 / 9.0 * k3[i] - 0.125 * f1[i])
        r = abs(e) / (atol + rtol * max(abs(s[i]), abs(y1[i])))
        if not r <= err:  # also propagates NaN
            err = r
    return err


@numba.njit(cache=True)
def _hermite(theta, h, stuck, y0, f0, y1, f1, out):
    """Cubic Hermite interpolant of the step at ``t + theta h``; stuck, xi and xi' exact."""
    t2 = theta * theta
    t3 = t2 * theta
    h00 = 2.0 * t3 - 3.0 * t2 + 1.0
    h10 = (t3 - 2.0 * t2 + theta) * h
    h01 = -2.0 * t3 + 3.0 * t2
    h11 = (t3 - t2) * h
    for i in range(N_STATE):
        out[i] = h00 * y0[i] + h10 * f0[i] + h01 * y1[i] + h11 * f1[i]
    if stuck:
        out[0] = y0[0]
        out[2] = y0[2]


@numba.njit(cache=True)
def _event_g(kind, theta, t, h, mode, seg, brk, y0, f0, y1, f1, sp, y, scratch):
    """Event function on the interpolant: sliding (kind 0) the velocity in the sliding
    direction, stuck (kind 1) the margin to break-away, kind 2 the distance to the Coulomb
    break ``brk = (position, direction)`` ahead."""
    _hermite(theta, h, kind == 1, y0, f0, y1, f1, y)
    if kind == 0:
        return mode * y[2]
    if kind == 2:
        return brk[1] * (brk[0] - y[0])
    N, thr = push_and_threshold(t + theta * h, y, sp, seg, scratch)
    return thr - abs(N)


@numba.njit(cache=True)
def _locate(kind, t, h, mode, seg, brk, y0, f0, y1, f1, sp, g_a, b, g_b, y, scratch):
    """Illinois regula falsi for g(theta) = 0 on (0, b], g(0) >= 0 > g(b); returns the far end."""
    a = 0.0
    side = 0
    for _ in range(80):
        if b - a <= 1e-13:
            break
        c = illinois_next(a, b, g_a, g_b)
        g_c = _event_g(kind, c, t, h, mode, seg, brk, y0, f0, y1, f1, sp, y, scratch)
        a, b, g_a, g_b, side, found = illinois_update(a, b, g_a, g_b, side, c, g_c)
        if found:
            break
    return b


@numba.njit(cache=True)
def _run_one(sp, x0, t_final, dt_out, rtol, atol, rec, diag):
    """Integrate one scenario to ``t_final`` under ``rtol``/``atol``; fills diag (DIAG_FIELDS)."""
    ws = np.empty((9, N_STATE))
    brk = np.empty(2)
    f0 = ws[0]
    y1 = ws[1]
    f1 = ws[2]
    k2 = ws[3]
    k3 = ws[4]
    tmp = ws[5]
    ye = ws[6]
    scratch = ws[7]
    s = x0.copy()
    stick = sp[I_FMODEL] == 1.0
    fr = sp[I_FR:I_FR + N_FR]
    seg = segment_at(s, sp)
    breaks = sp[I_FMODEL] != 0.0  # the law uses f_c(xi): its breaks are events
    ts = sp[I_TS]  # sampled-data controller: every sample instant is a step end
    k_next = 1
    if ts > 0.0:
        sample_controller(0.0, s, sp, 0)
    mode = 0
    if stick:
        if s[2] == 0.0:
            mode = mode_at_rest(0.0, s, sp, seg, scratch)
        else:
            mode = 1 if s[2] > 0.0 else -1
    record(0.0, s, sp, mode, seg, scratch, rec, 0)
    n_rec = rec.shape[1]
    j = 1
    c0 = sp[I_PROF + 2]
    c1 = c0 + sp[I_PROF + 3]
    has_corners = sp[I_PROF + 3] > 0.0
    eps_t = 1e-12 * max(t_final, 1.0)
    eps_out = 1e-9 * dt_out
    rhs(0.0, s, sp, mode, seg, f0)
    n_rhs = 1
    t = 0.0
    h = H_START
    n_steps = 0
    n_rej = 0
    n_events = 0
    caps = 0
    in_a_row = 0
    rejected = False
    status = 0
    t_fail = np.nan
    xlim = sp[I_XLIM]
    glim = sp[I_GLIM]
    while t_final - t > eps_t:
        if n_steps + n_rej >= MAX_STEPS:
            status = STATUS_STEP_LIMIT
            t_fail = t
            break
        t_stop = t_final
        if has_corners:
            if t < c0 - eps_t and c0 < t_stop:
                t_stop = c0
            elif t < c1 - eps_t and c1 < t_stop:
                t_stop = c1
        if ts > 0.0 and k_next * ts < t_stop:
            t_stop = k_next * ts
        hit = t + h >= t_stop - eps_t
        h_try = t_stop - t if hit else h
        err = _bs32(t, s, f0, sp, mode, seg, h_try, rtol, atol, y1, f1, k2, k3, tmp)
        n_rhs += 3
        if not err <= 1.0 and h_try > H_MIN:
            n_rej += 1
            fac = 0.2
            if err < math.inf:
                fac = max(0.2, 0.9 * err ** (-1.0 / 3.0))
            h = max(H_MIN, h_try * min(1.0, fac))
            rejected = True
            continue
        n_steps += 1
        t1 = t_stop if hit else t + h_try
        kind = -1
        g_a = 0.0
        g_b = 0.0
        if stick:
            if mode != 0:
                g_b = mode * y1[2]
                if g_b <= 0.0:
                    kind = 0
                    g_a = mode * s[2]
            else:
                N, thr = push_and_threshold(t1, y1, sp, seg, scratch)
                if abs(N) > thr:
                    kind = 1
                    g_b = thr - abs(N)
                    N0, thr0 = push_and_threshold(t, s, sp, seg, scratch)
                    g_a = thr0 - abs(N0)
            if kind >= 0 and in_a_row >= MAX_EVENTS_IN_A_ROW:
                caps += 1
                in_a_row = 0
                kind = -1
        t_end = t1
        theta = 1.0
        if kind >= 0:
            theta = _locate(kind, t, h_try, mode, seg, brk, s, f0, y1, f1, sp, g_a, 1.0, g_b,
                            ye, scratch)
            _hermite(theta, h_try, stick and mode == 0, s, f0, y1, f1, ye)
            if theta < 1.0:
                t_end = t + theta * h_try
        seg_late = -1
        if breaks and not (stick and mode == 0):  # a Coulomb break crossed before the end
            x_end = ye[0] if kind >= 0 else y1[0]
            seg_to = segment_scalar(fr, x_end)
            if seg_to != seg and in_a_row >= MAX_EVENTS_IN_A_ROW:
                caps += 1  # kept, the segment switched at the step's end
                in_a_row = 0
                seg_late = seg_to
            elif seg_to != seg:
                brk[0], brk[1] = segment_break(fr, seg, seg_to)
                g_b = brk[1] * (brk[0] - x_end)
                if g_b < 0.0:  # else the step (or its event) ends on the break itself
                    theta = _locate(2, t, h_try, mode, seg, brk, s, f0, y1, f1, sp,
                                    brk[1] * (brk[0] - s[0]), theta, g_b, ye, scratch)
                _hermite(theta, h_try, False, s, f0, y1, f1, ye)
                t_end = t + theta * h_try if theta < 1.0 else t1
                kind = 2
        while j < n_rec and j * dt_out < t_end - eps_out:
            _hermite((j * dt_out - t) / h_try, h_try, stick and mode == 0, s, f0, y1, f1, tmp)
            record(j * dt_out, tmp, sp, mode, seg, scratch, rec, j)
            j += 1
        if kind >= 0:
            s[:] = ye
            t = t_end
            if kind == 0:
                s[2] = 0.0  # exactly at rest
                mode = mode_at_rest(t, s, sp, seg, scratch)
            elif kind == 1:
                mode = 1 if push_and_threshold(t, s, sp, seg, scratch)[0] > 0.0 else -1
            else:
                seg += 1 if brk[1] > 0.0 else -1
            n_events += 1
            in_a_row += 1
            rhs(t, s, sp, mode, seg, f0)
            n_rhs += 1
        else:
            s[:] = y1
            f0[:] = f1
            t = t1
            in_a_row = 0
            if seg_late >= 0:
                seg = seg_late
                rhs(t, s, sp, mode, seg, f0)
                n_rhs += 1
        bad = False
        for i in range(N_STATE):
            if not np.isfinite(s[i]):
                bad = True
        if bad:
            status = 2
        elif abs(s[0]) > xlim or abs(s[1]) > glim:
            status = 1
        if status != 0:
            t_fail = t
            break
        if ts > 0.0 and t >= k_next * ts - eps_t:
            # a new command from this sample on (the value recorded here is the new one)
            sample_controller(t, s, sp, k_next)
            k_next += 1
            if stick and mode == 0:  # the new push may break the trolley away
                mode = mode_at_rest(t, s, sp, seg, scratch)
                if mode != 0:
                    n_events += 1
            rhs(t, s, sp, mode, seg, f0)
            n_rhs += 1
        while j < n_rec and j * dt_out <= t + eps_out:
            record(j * dt_out, s, sp, mode, seg, scratch, rec, j)
            j += 1
        fac = 5.0
        if err > 0.0:
            fac = min(5.0, max(0.2, 0.9 * err ** (-1.0 / 3.0)))
        if rejected:
            fac = min(1.0, fac)
        rejected = False
        h_new = h_try * fac
        if hit and kind < 0:  # a step shortened to land on a corner or the end
            h_new = max(h_new, h)
        h = min(H_MAX, max(H_MIN, h_new))
    n_valid = j
    for jj in range(j, n_rec):  # hold the last valid sample (flagged by status)
        for i in range(rec.shape[0]):
            rec[i, jj] = rec[i, j - 1]
    diag[0] = status
    diag[1] = t_fail
    diag[2] = n_events
    diag[3] = caps
    diag[4] = n_valid
    diag[5] = n_steps
    diag[6] = n_rej
    diag[7] = n_rhs


@numba.njit(cache=True, parallel=True)
def run_batch(sp_all, x0_all, t_final, dt_out, rtol, atol, rec_all, diag_all, run_mask):
    for b in numba.prange(sp_all.shape[0]):
        if run_mask[b]:
            _run_one(sp_all[b], x0_all[b], t_final, dt_out, rtol, atol, rec_all[b], diag_all[b])


@numba.njit(cache=True)
def run_serial(sp_all, x0_all, t_final, dt_out, rtol, atol, rec_all, diag_all, run_mask):
    for b in range(sp_all.shape[0]):
        if run_mask[b]:
            _run_one(sp_all[b], x0_all[b], t_final, dt_out, rtol, atol, rec_all[b], diag_all[b])


@numba.njit(cache=True)
def _compiled_stamp():
    """:data:`rhs.SOURCE_STAMP` as compiled into this module's cached machine code."""
    return SOURCE_STAMP


check_compiled_stamp(_compiled_stamp, __file__)
if len(DIAG_FIELDS) != 8:
    raise RuntimeError("the driver writes 8 diagnostics (layout.DIAG_FIELDS)")
