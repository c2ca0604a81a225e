"""Error-controlled driver of the closed-loop simulator (the default): the embedded
Dormand–Prince 5(4) pair with step-size control, stick-slip transitions, the crossings of
the Coulomb breaks of eq. (36), the hoist profile's corners and the sampled controller's
sample instants as events or step ends, output on the sampling grid by the pair's
fourth-order continuous extension (numba, ``cache=True``).

Method
------
Each step of length ``h`` takes the fifth-order Dormand–Prince solution (six new
right-hand sides; the seventh stage, at the step's end, is the next step's first, FSAL) and
estimates its local error by the embedded fourth-order solution. The step is accepted when
``max_i |e_i| / (atol + rtol max(|y_i(t)|, |y_i(t+h)|)) <= 1`` and the next step is
``h * min(MAX_FACTOR, max(MIN_FACTOR, SAFETY err^(-1/5)))`` (:data:`SAFETY`,
:data:`MIN_FACTOR`, :data:`MAX_FACTOR`; not grown after a rejection), between
:data:`H_MIN` and :data:`H_MAX`. A step that would be shorter than :data:`H_MIN` is accepted
as it is (the discontinuous ``"paper"`` law at zero velocity); more than :data:`MAX_STEPS`
steps end the run with status ``"step_limit"``.

The stable step of the explicit pair is bounded by the fastest closed-loop pole
(``h |lambda| <~ 3.3`` on the real axis), so a stiff design is integrated at the step its
poles allow, with no step to choose by hand.

Events
------
The hoist profile's corners ``t_start`` and ``t_start + duration`` (where ``l'''`` jumps)
are step ends, never stepped over, and so is every sample instant of a sampled-data
controller (the held command changes there). With stick-slip friction, an accepted step that ends past
a mode change (sliding: the velocity in the sliding direction has become <= 0; stuck: the
net applied force exceeds the break-away threshold) is cut at the crossing, located by
Illinois regula falsi on the step's continuous extension (to 1e-13 of the step); the mode
logic at the crossing is the fixed-step driver's (:mod:`.kernel`). Every law with a
Coulomb term (stick-slip while sliding, eq. (24) literally, tanh) is integrated in one
segment of eq. (36) at a time: a step (or the part of it before its mode change) that ends
on the other side of a break is cut at the crossing, located the same way, and the segment
switches there. More than :data:`MAX_EVENTS_IN_A_ROW` consecutive events without an
event-free step are counted in ``event_cap_hits`` and the step is kept in its mode (a
break crossed then switches the segment at the step's end, unlocated).

Output
------
Samples at ``j dt_out`` are the step's fourth-order continuous extension (Shampine's
coefficients, as scipy's ``RK45``) in the step's mode (while stuck ``xi`` and ``xi'`` exactly the step's start), a sample
at a step's end (or at an event) the state itself in the mode after the event. Entry points: :func:`run_batch` (one scenario per thread)
and :func:`run_serial`; both fill ``diag`` with :data:`layout.DIAG_FIELDS`. How a run starts and ends, the sample
instants and the divergence test are :mod:`.loop`'s, shared with :mod:`.kernel`.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..friction import segment_break, segment_scalar
from .layout import (
    I_CURBW, I_CURRENT, I_DOB, I_FMODEL, I_FR, I_MRAC, I_PROF, I_TS, N_FR, N_LOOP, N_STATE,
)
from .loop import finish, run_status, start, take_sample
from .rhs import (
    SOURCE_STAMP, check_compiled_stamp, illinois_next, illinois_update, mode_at_rest,
    push_and_threshold, record, rhs,
)

__all__ = ["H_MIN", "H_MAX", "H_START", "MAX_STEPS", "MAX_EVENTS_IN_A_ROW", "STATUS_STEP_LIMIT",
           "run_batch", "run_serial"]

#: Shortest step [s]; a step this short is accepted whatever its error estimate.
H_MIN = 1e-7
#: Longest step [s]: the tolerances, not this cap, set the steps of chapter 5's runs (LQ +
#: MRAC, 30 s: 383 accepted steps with a cap of 0.25 s or 1 s, 633 with 0.05 s); a cap
#: remains because events are detected at step ends.
H_MAX = 0.25
#: First trial step [s].
H_START = 1e-4
#: Accepted plus rejected steps after which a run is abandoned (status ``"step_limit"``).
MAX_STEPS = 20_000_000
#: Consecutive events (stick-slip, Coulomb breaks) after which a step is kept in its mode
#: (counted).
MAX_EVENTS_IN_A_ROW = 8
#: Safety factor of the step-size update.
SAFETY = 0.9
#: Bounds of the factor by which a step is shrunk or grown.
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
#: Status code of a run abandoned after :data:`MAX_STEPS` (``run.STATUS_NAMES``).
STATUS_STEP_LIMIT = 4


# Dormand–Prince 5(4): nodes, stage weights, 5th-order weights, error weights (5th - 4th
# order, seven stages with the FSAL one) and Shampine's 4th-order continuous extension
# (rows: stages, columns: theta^1..theta^4), as in Dormand & Prince (1980), Shampine (1986).
_C = np.array([0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0])
_A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0]])
_B = np.array([35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0,
               11.0 / 84.0])
_E = np.array([-71.0 / 57600.0, 0.0, 71.0 / 16695.0, -71.0 / 1920.0, 17253.0 / 339200.0,
               -22.0 / 525.0, 1.0 / 40.0])
_P = np.array([
    [1.0, -8048581381.0 / 2820520608.0, 8663915743.0 / 2820520608.0,
     -12715105075.0 / 11282082432.0],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 131558114200.0 / 32700410799.0, -68118460800.0 / 10900136933.0,
     87487479700.0 / 32700410799.0],
    [0.0, -1754552775.0 / 470086768.0, 14199869525.0 / 1410260304.0,
     -10690763975.0 / 1880347072.0],
    [0.0, 127303824393.0 / 49829197408.0, -318862633887.0 / 49829197408.0,
     701980252875.0 / 199316789632.0],
    [0.0, -282668133.0 / 205662961.0, 2019193451.0 / 616988883.0,
     -1453857185.0 / 822651844.0],
    [0.0, 40617522.0 / 29380423.0, -110615467.0 / 29380423.0, 69997945.0 / 29380423.0]])


@numba.njit(cache=True)
def _moving_states(sp):
    """How many leading kernel states can move: the loop's without MRAC or current loop, up
    to the law's estimates with MRAC, up to the current with a current loop, all with a
    continuous disturbance observer. The others have zero derivatives, so the steps, their
    error estimates and samples skip them."""
    if sp[I_DOB] > 0.0 and sp[I_TS] == 0.0:
        return N_STATE
    if sp[I_CURBW] > 0.0:
        return I_CURRENT + 1
    return I_CURRENT if sp[I_MRAC] > 0.0 else N_LOOP


@numba.njit(cache=True)
def _dp54(t, s, K, sp, mode, seg, h, rtol, atol, y1, tmp, n):
    """One Dormand–Prince 5(4) step from ``(t, s)`` with ``K[0] = rhs(t, s)``: ``y1`` and
    ``K[6] = rhs(t + h, y1)`` (the next step's first stage); returns the scaled max-norm of
    the local error estimate (5th- minus embedded 4th-order solution). Only the first ``n``
    states move (:func:`_moving_states`); the others keep their values in ``y1`` and ``tmp``."""
    for st in range(1, 6):
        for i in range(n):
            acc = 0.0
            for q in range(st):
                acc += _A[st, q] * K[q, i]
            tmp[i] = s[i] + h * acc
        rhs(t + _C[st] * h, tmp, sp, mode, seg, K[st])
    for i in range(n):
        acc = 0.0
        for q in range(6):
            acc += _B[q] * K[q, i]
        y1[i] = s[i] + h * acc
    rhs(t + h, y1, sp, mode, seg, K[6])
    err = 0.0
    for i in range(n):
        e = 0.0
        for q in range(7):
            e += _E[q] * K[q, i]
        r = abs(h * e) / (atol + rtol * max(abs(s[i]), abs(y1[i])))
        if not r <= err:  # also propagates NaN
            err = r
    return err


@numba.njit(cache=True)
def _dense(theta, h, stuck, y0, K, out, n):
    """Fourth-order continuous extension of the DP5 step at ``t + theta h`` into ``out``
    (Shampine's coefficients: each stage's weight ``sum_k P[q, k] theta^(k+1)`` once per
    point); stuck, xi and xi' exact. The one continuous extension: the samples inside a step
    and the event functions read it."""
    t2 = theta * theta
    t3 = t2 * theta
    t4 = t3 * theta
    for i in range(n):
        out[i] = 0.0
    for q in range(7):
        b_q = _P[q, 0] * theta + _P[q, 1] * t2 + _P[q, 2] * t3 + _P[q, 3] * t4
        for i in range(n):
            out[i] += K[q, i] * b_q
    for i in range(n):
        out[i] = y0[i] + h * out[i]
    if stuck:
        out[0] = y0[0]
        out[2] = y0[2]


@numba.njit(cache=True)
def _event_g(kind, theta, t, h, mode, seg, brk, y0, K, sp, y, scratch, n):
    """Event function on the interpolant: sliding (kind 0) the velocity in the sliding
    direction, stuck (kind 1) the margin to break-away, kind 2 the distance to the Coulomb
    break ``brk = (position, direction)`` ahead."""
    _dense(theta, h, kind == 1, y0, K, y, n)
    if kind == 0:
        return mode * y[2]
    if kind == 2:
        return brk[1] * (brk[0] - y[0])
    N, thr = push_and_threshold(t + theta * h, y, sp, seg, scratch)
    return thr - abs(N)


@numba.njit(cache=True)
def _locate(kind, t, h, mode, seg, brk, y0, K, sp, g_a, b, g_b, y, scratch, n):
    """Illinois regula falsi for g(theta) = 0 on (0, b], g(0) >= 0 > g(b); returns the far end."""
    a = 0.0
    side = 0
    for _ in range(80):
        if b - a <= 1e-13:
            break
        c = illinois_next(a, b, g_a, g_b)
        g_c = _event_g(kind, c, t, h, mode, seg, brk, y0, K, sp, y, scratch, n)
        a, b, g_a, g_b, side, found = illinois_update(a, b, g_a, g_b, side, c, g_c)
        if found:
            break
    return b


@numba.njit(cache=True, inline="always")
def _step_end(t, t_final, sp, k_next, eps_t):
    """Where a step from ``t`` ends at the latest: the run's end, the hoist profile's next
    corner (where the jerk jumps) or the sampled controller's next sample ``k_next T_s``."""
    t_stop = t_final
    c0 = sp[I_PROF + 2]
    c1 = c0 + sp[I_PROF + 3]
    if sp[I_PROF + 3] > 0.0:
        if t < c0 - eps_t and c0 < t_stop:
            t_stop = c0
        elif t < c1 - eps_t and c1 < t_stop:
            t_stop = c1
    ts = sp[I_TS]
    if ts > 0.0 and k_next * ts < t_stop:
        t_stop = k_next * ts
    return t_stop


@numba.njit(cache=True, inline="always")
def _shrunk_step(err, h_try):
    """The step to retry after rejecting ``h_try`` with error ``err > 1`` (or not finite)."""
    fac = MIN_FACTOR
    if err < math.inf:
        fac = max(MIN_FACTOR, SAFETY * err ** (-1.0 / 5.0))
    return max(H_MIN, h_try * min(1.0, fac))


@numba.njit(cache=True, inline="always")
def _next_step(err, rejected, h_try, h, landed):
    """The step after accepting ``h_try`` with error ``err``: not grown after a rejection,
    and not shorter than the trial ``h`` when ``h_try`` was shortened to land on a step end
    (``landed``)."""
    fac = MAX_FACTOR
    if err > 0.0:
        fac = min(MAX_FACTOR, max(MIN_FACTOR, SAFETY * err ** (-1.0 / 5.0)))
    if rejected:
        fac = min(1.0, fac)
    h_new = h_try * fac
    if landed:
        h_new = max(h_new, h)
    return min(H_MAX, max(H_MIN, h_new))


@numba.njit(cache=True)
def _run_one(sp, x0, t_final, dt_out, rtol, atol, rec, diag):
    """Integrate one scenario to ``t_final`` under ``rtol``/``atol``; fills diag (DIAG_FIELDS).

    One function on purpose: split into numba-inlined helpers (the event search, the samples
    inside a step, the advance to the step's end) the same runs took 1.20 times as long
    (paired runs in one process, bit-identical results), so only the step-size arithmetic is
    factored out (:func:`_step_end`, :func:`_shrunk_step`, :func:`_next_step`).
    """
    K = np.empty((7, N_STATE))
    ws = np.empty((4, N_STATE))
    brk = np.empty(2)
    f0 = K[0]
    f1 = K[6]
    y1 = ws[0]
    tmp = ws[1]
    ye = ws[2]
    scratch = ws[3]
    s = x0.copy()
    stick = sp[I_FMODEL] == 1.0
    fr = sp[I_FR:I_FR + N_FR]
    breaks = sp[I_FMODEL] != 0.0  # the law uses f_c(xi): its breaks are events
    ts = sp[I_TS]  # sampled-data controller: every sample instant is a step end
    k_next = 1
    mode, seg = start(s, sp, scratch, rec)
    n = _moving_states(sp)
    for row in range(3):  # y1, tmp, ye: the states that do not move keep their values
        ws[row, :] = s
    n_rec = rec.shape[1]
    j = 1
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
    while t_final - t > eps_t:
        if n_steps + n_rej >= MAX_STEPS:
            status = STATUS_STEP_LIMIT
            t_fail = t
            break
        t_stop = _step_end(t, t_final, sp, k_next, eps_t)
        hit = t + h >= t_stop - eps_t
        h_try = t_stop - t if hit else h
        err = _dp54(t, s, K, sp, mode, seg, h_try, rtol, atol, y1, tmp, n)
        n_rhs += 6
        if not err <= 1.0 and h_try > H_MIN:
            n_rej += 1
            h = _shrunk_step(err, h_try)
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
            theta = _locate(kind, t, h_try, mode, seg, brk, s, K, sp, g_a, 1.0, g_b,
                            ye, scratch, n)
            _dense(theta, h_try, stick and mode == 0, s, K, ye, n)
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
                    theta = _locate(2, t, h_try, mode, seg, brk, s, K, sp,
                                    brk[1] * (brk[0] - s[0]), theta, g_b, ye, scratch, n)
                _dense(theta, h_try, False, s, K, ye, n)
                t_end = t + theta * h_try if theta < 1.0 else t1
                kind = 2
        while j < n_rec and j * dt_out < t_end - eps_out:  # samples inside the step
            _dense((j * dt_out - t) / h_try, h_try, stick and mode == 0, s, K, tmp, n)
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
        status = run_status(s, sp)
        if status != 0:
            t_fail = t
            break
        if ts > 0.0 and t >= k_next * ts - eps_t:
            mode, broke_away = take_sample(t, s, sp, k_next, mode, seg, scratch)
            k_next += 1
            n_events += broke_away
            rhs(t, s, sp, mode, seg, f0)
            n_rhs += 1
        while j < n_rec and j * dt_out <= t + eps_out:
            record(j * dt_out, s, sp, mode, seg, scratch, rec, j)
            j += 1
        h = _next_step(err, rejected, h_try, h, hit and kind < 0)
        rejected = False
    finish(rec, j, diag, status, t_fail, n_events, caps, n_steps, n_rej, n_rhs)


@numba.njit(cache=True, parallel=True, nogil=True)
def run_batch(sp_all, x0_all, t_final, dt_out, rtol, atol, rec_all, diag_all, run_mask):
    for b in numba.prange(sp_all.shape[0]):
        if run_mask[b]:
            _run_one(sp_all[b], x0_all[b], t_final, dt_out, rtol, atol, rec_all[b], diag_all[b])


@numba.njit(cache=True, nogil=True)
def run_serial(sp_all, x0_all, t_final, dt_out, rtol, atol, rec_all, diag_all, run_mask):
    for b in range(sp_all.shape[0]):
        if run_mask[b]:
            _run_one(sp_all[b], x0_all[b], t_final, dt_out, rtol, atol, rec_all[b], diag_all[b])


@numba.njit(cache=True)
def _compiled_stamp():
    """:data:`rhs.SOURCE_STAMP` as compiled into the error-controlled driver's cached machine code."""
    return SOURCE_STAMP


check_compiled_stamp(_compiled_stamp, __file__)
