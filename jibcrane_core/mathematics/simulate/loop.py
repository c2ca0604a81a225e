"""The run loop's parts that both drivers share (numba, ``cache=True``): how a run starts,
the stick-slip and Coulomb-break tests at a step's end, the mode after an event, the sampled
controller's sample instants, the divergence test and how a run ends.

The two drivers differ only in how they step: :mod:`.kernel` takes fixed RK4 steps and
locates an event by re-integrating the step to it; :mod:`.adaptive` takes error-controlled
Dormand–Prince 5(4) steps and locates an event on the step's continuous extension. Every
decision about modes, segments, samples, failures and diagnostics is made here, once.
"""

from __future__ import annotations

import numba
import numpy as np

from ..friction import segment_break, segment_scalar
from .layout import DIAG_FIELDS, I_FMODEL, I_FR, I_GLIM, I_TS, I_XLIM, N_FR, N_STATE
from .rhs import mode_at_rest, push_and_threshold, record, sample_controller, segment_at

__all__ = ["start", "mode_change", "break_crossed", "after_event", "take_sample", "run_status",
           "finish"]


@numba.njit(cache=True, inline="always")
def start(s, sp, scratch, rec):
    """Start a run at ``t = 0`` from ``s``: the Coulomb segment holding ``xi``, the sampled
    controller's first sample, the stick-slip mode (a trolley at rest is stuck unless its
    push breaks it away) and the first record; returns ``(mode, seg)``."""
    seg = segment_at(s, sp)
    if sp[I_TS] > 0.0:
        sample_controller(0.0, s, sp, 0)
    mode = 0
    if sp[I_FMODEL] == 1.0:
        if s[2] == 0.0:
            mode = mode_at_rest(0.0, s, sp, seg, scratch)
        else:
            mode = 1 if s[2] > 0.0 else -1
    record(0.0, s, sp, mode, seg, scratch, rec, 0)
    return mode, seg


@numba.njit(cache=True, inline="always")
def mode_change(t0, s0, t1, s1, sp, mode, seg, scratch):
    """Has a stick-slip step from ``(t0, s0)`` to ``(t1, s1)`` changed its mode? Returns
    ``(kind, g(start), g(end))``: kind 0 sliding and the velocity in the sliding direction
    has become <= 0, kind 1 stuck and the net push exceeds the break-away threshold (``g``
    the margin to it), -1 neither."""
    if mode != 0:
        g_b = mode * s1[2]
        if g_b <= 0.0:
            return 0, mode * s0[2], g_b
        return -1, 0.0, g_b
    N, thr = push_and_threshold(t1, s1, sp, seg, scratch)
    if abs(N) > thr:
        N0, thr0 = push_and_threshold(t0, s0, sp, seg, scratch)
        return 1, thr0 - abs(N0), thr - abs(N)
    return -1, 0.0, 0.0


@numba.njit(cache=True, inline="always")
def break_crossed(sp, seg, x0, x1, brk):
    """The Coulomb segment of eq. (36) holding ``x1`` and, if it is not ``seg``, the first
    break crossed from ``x0``, written into ``brk = (position, direction)``, with the
    distance ahead to it at both ends; returns ``(segment, g(start), g(end))``."""
    fr = sp[I_FR:I_FR + N_FR]
    seg_to = segment_scalar(fr, x1)
    if seg_to == seg:
        return seg_to, 0.0, 0.0
    brk[0], brk[1] = segment_break(fr, seg, seg_to)
    return seg_to, brk[1] * (brk[0] - x0), brk[1] * (brk[0] - x1)


@numba.njit(cache=True, inline="always")
def after_event(kind, t, s, sp, mode, seg, brk, scratch):
    """Mode and segment after an event of ``kind`` (:func:`mode_change`, 2 the break ``brk``)
    located at ``(t, s)``; a trolley that stopped is set exactly at rest. Returns
    ``(mode, seg)``."""
    if kind == 0:
        s[2] = 0.0
        mode = mode_at_rest(t, s, sp, seg, scratch)
    elif kind == 1:
        mode = 1 if push_and_threshold(t, s, sp, seg, scratch)[0] > 0.0 else -1
    else:
        seg += 1 if brk[1] > 0.0 else -1
    return mode, seg


@numba.njit(cache=True, inline="always")
def take_sample(t, s, sp, k, mode, seg, scratch):
    """The sampled controller's ``k``-th sample at ``t``: a new command from here on (the
    value recorded at ``t`` is the new one), which may break a stuck trolley away. Returns
    ``(mode, 1 if it broke away else 0)``."""
    sample_controller(t, s, sp, k)
    if mode == 0 and sp[I_FMODEL] == 1.0:
        mode = mode_at_rest(t, s, sp, seg, scratch)
        if mode != 0:
            return mode, 1
    return mode, 0


@numba.njit(cache=True, inline="always")
def run_status(s, sp):
    """0 while the state is finite and inside the limits, 2 non-finite, 1 diverged."""
    for i in range(N_STATE):
        if not np.isfinite(s[i]):
            return 2
    if abs(s[0]) > sp[I_XLIM] or abs(s[1]) > sp[I_GLIM]:
        return 1
    return 0


@numba.njit(cache=True, inline="always")
def finish(rec, j, diag, status, t_fail, n_events, caps, n_steps, n_rejected, n_rhs):
    """End a run with ``j`` valid samples: the later ones hold the last valid sample (flagged
    by ``status``), and ``diag`` gets :data:`layout.DIAG_FIELDS`."""
    for jj in range(j, rec.shape[1]):
        for i in range(rec.shape[0]):
            rec[i, jj] = rec[i, j - 1]
    diag[0] = status
    diag[1] = t_fail
    diag[2] = n_events
    diag[3] = caps
    diag[4] = j
    diag[5] = n_steps
    diag[6] = n_rejected
    diag[7] = n_rhs


if len(DIAG_FIELDS) != 8:
    raise RuntimeError("finish writes 8 diagnostics (layout.DIAG_FIELDS)")
