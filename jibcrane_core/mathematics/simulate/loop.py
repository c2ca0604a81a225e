"""The run loop's parts that both drivers share (numba, ``cache=True``, inlined into the
drivers): how a run starts, the sampled controller's sample instants, the divergence test
and how a run ends.

:mod:`.kernel` takes fixed RK4 steps and locates an event by re-integrating the step to it;
:mod:`.adaptive` takes error-controlled Dormand–Prince 5(4) steps and locates an event on
the step's continuous extension.
"""

from __future__ import annotations

import numba
import numpy as np

from .layout import DIAG_FIELDS, I_FMODEL, I_GLIM, I_TS, I_XLIM, N_STATE
from .rhs import mode_at_rest, record, sample_controller, segment_at

__all__ = ["start", "take_sample", "run_status", "finish"]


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
    bad = False
    for i in range(N_STATE):  # no early exit: the loop stays branch-free
        if not np.isfinite(s[i]):
            bad = True
    if bad:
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
