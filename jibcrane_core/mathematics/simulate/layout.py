"""Memory layout shared by the compiled kernel and the Python side: the state vector, the
recorded channels and the per-scenario parameter vector.

The parameter vector is described by ordered tables of ``(name, size)`` fields
(:data:`FIELDS`, then :data:`SCHEDULE_FIELDS` appended for a scheduled gain); every offset
is computed from them by :func:`field_offsets`, so none is typed by hand. The kernel reads
the offsets as module-level integers (``I_K``, ``I_R``, ...), which numba freezes as
compile-time constants. Scenario packing writes a field through :func:`put`, which checks
the size of what is written against the table.

numba caches each compiled driver against its own file only; :data:`STAMP` (the offsets and
sizes) enters :data:`rhs.SOURCE_STAMP`, which is compiled into the drivers and compared at
import, so a driver compiled for another layout is refused rather than read with shifted
offsets.
"""

from __future__ import annotations

import numpy as np

from ..friction import FrictionParameters

__all__ = [
    "N_STATE", "CHANNELS", "CHANNEL_INDEX", "MAX_NODES", "FIELDS", "SCHEDULE_FIELDS",
    "field_offsets", "OFFSETS", "SIZES", "N_PAR", "N_PAR_SCHED", "STAMP", "put", "put_fields", "DIAG_FIELDS",
    "I_CURRENT", "I_OBSERVER", "N_LOOP", "HOLD_FIELDS", "OBSERVER_HOLD_FIELDS",
    "OBSERVER_CHANNELS",
]

#: Kernel state ``[xi, gamma, xi', gamma', z | x_m (5) | W_hat (4) | i_loop | eta]``; ``i_loop``
#: is the motor current of the first-order current loop (0 and constant without one), ``eta``
#: the continuous disturbance observer's state (:mod:`..disturbance_observer`; 0 and constant
#: without one, and with a sampled controller, whose observer lives in ``DOBHOLD``).
N_STATE = 16
#: Index of the current-loop state in the kernel state.
I_CURRENT = 14
#: Index of the continuous disturbance observer's state ``eta`` in the kernel state.
I_OBSERVER = 15
#: States of the loop itself (plant and integrator), the first of the kernel state; the
#: reference model's and the law's follow, up to :data:`I_CURRENT`.
N_LOOP = 5
#: Recorded channels, in order, of ``SimulationResult.data`` / ``BatchResult.data``: the
#: state, then the signals returned by the right-hand side, then the friction mode.
CHANNELS = ("xi", "gamma", "xi_d", "gamma_d", "z",
            "xm_xi", "xm_gamma", "xm_xi_d", "xm_gamma_d", "xm_z",
            "W1", "W2", "W3", "W4", "i_loop", "dob_state",
            "u", "u_ad", "friction", "l", "l_d", "l_dd", "d_hat", "mode")
#: Channels of the disturbance observer: its state and its estimate ``d^`` [N] (0 without one).
OBSERVER_CHANNELS = ("dob_state", "d_hat")
CHANNEL_INDEX = {name: i for i, name in enumerate(CHANNELS)}
#: Per-run diagnostics the compiled drivers write, in order (``diag[b, i]``): the status
#: code (``run.STATUS_NAMES``), the failure time, the stick-slip events located, the steps
#: whose events hit the cap, the valid samples, the accepted steps, the rejected steps and
#: the right-hand-side evaluations of the steps (event location and recording not counted).
DIAG_FIELDS = ("status", "t_fail", "n_events", "event_cap_hits", "n_valid", "n_steps",
               "n_rejected", "n_rhs")
#: Largest number of nodes of a tabulated gain schedule ``K(l)``.
MAX_NODES = 257

#: Fields of every scenario's parameter vector, in order: ``(name, size)``.
FIELDS = (
    ("K", 5),  # u = -K x~
    ("R", 1),  # step reference r
    ("FR", FrictionParameters().as_array().size),  # [f_v, f_s, c0, c1, c2, b0, b1]
    ("FMODEL", 1),  # friction.FRICTION_CODES
    ("VEPS", 1),  # velocity scale of the tanh law
    ("PROF", 4),  # l_start, l_end, t_start, duration
    ("UMAX", 1),  # saturation |u| <= i_max (inf: none)
    ("MRAC", 1),  # 1.0: MRAC on
    ("GS", 1),  # gamma_s
    ("SIG", 1),  # sigma
    ("PLANT", 1),  # 0 linear, 1 nonlinear
    ("PAR", 4),  # m_j, m_p, k_t, g
    ("XLIM", 1),  # |xi| bound of the admissible region
    ("GLIM", 1),  # |gamma| bound of the admissible region
    ("AM", 75),  # 3 x 25: A_m = A_0 + l A_l + (1/l) A_p
    ("PB", 10),  # 2 x 5: P B_ad = PB_0 + (1/l) PB_p
    ("CURBW", 1),  # bandwidth of the first-order current loop [rad/s] (0: none)
    ("TS", 1),  # sample time of the sampled-data controller [s] (0: continuous law)
    ("NOISE", 2),  # standard deviations of the noise on the measured xi [m], gamma [rad]
    ("QUANT", 2),  # quantization steps of the measured xi [m], gamma [rad] (0: none)
    ("SEED", 1),  # seed of the measurement noise
    # Controller memory, written by the drivers at each sample instant (HOLD_FIELDS).
    ("HOLD", 10),
    ("DOB", 1),  # bandwidth of the disturbance observer [rad/s] (0: none)
    ("FFC", 1),  # level of the Coulomb feed-forward [N] (0: none)
    # The sampled observer's memory, written at each sample instant (OBSERVER_HOLD_FIELDS).
    ("DOBHOLD", 4),
)
#: Entries of the sampled controller's memory ``HOLD``: the held command current, its
#: adaptive part, the held integrator input ``r - y_meas``, the held ``e^T P B`` and regressor
#: entries ``phi = [xi_meas, xi'_est]`` of the law (14), the last measured ``xi``, ``gamma``,
#: and the current-loop current at the last sample and that sample's time (between samples
#: the current loop under the held command is solved in closed form).
HOLD_FIELDS = ("u", "u_ad", "integrator_input", "eTPB", "phi_xi", "phi_xi_d", "xi_prev",
               "gamma_prev", "current_at_sample", "t_sample")
#: Entries of the sampled disturbance observer's memory ``DOBHOLD``: its estimate ``d^_k``, the
#: measured ``xi`` two samples back and the commands held over the last two intervals.
OBSERVER_HOLD_FIELDS = ("d_hat", "xi_prev2", "u_prev", "u_prev2")
#: Fields appended for a scheduled gain ``K(l)`` (absent for a constant gain).
SCHEDULE_FIELDS = (
    ("SCHED", 1),  # 1.0: u = -K(l) x~ from KTAB
    ("SCH_L", 3),  # l of the first node, node spacing, number of nodes
    ("BS", 10),  # 2 x 5: B(l) = B_0 + (1/l) B_p of the reference model
    ("KTAB", 5 * MAX_NODES),  # K at the nodes, node-major
    ("PBTAB", 5 * MAX_NODES),  # P(l) B(l) at the nodes (scheduled MRAC)
)


def field_offsets(fields, start=0):
    """Offsets of consecutive ``(name, size)`` fields from ``start``; returns ``(offsets, end)``."""
    offsets = {}
    at = start
    for name, size in fields:
        if name in offsets or size < 1:
            raise ValueError(f"layout field {name!r} repeated or of size {size}")
        offsets[name] = at
        at += size
    return offsets, at


_BASE, N_PAR = field_offsets(FIELDS)
_SCHED, N_PAR_SCHED = field_offsets(SCHEDULE_FIELDS, N_PAR)
#: Offset of every field in the parameter vector.
OFFSETS = {**_BASE, **_SCHED}
#: Size of every field.
SIZES = dict(FIELDS + SCHEDULE_FIELDS)

I_K = OFFSETS["K"]
I_R = OFFSETS["R"]
I_FR = OFFSETS["FR"]
N_FR = SIZES["FR"]
I_FMODEL = OFFSETS["FMODEL"]
I_VEPS = OFFSETS["VEPS"]
I_PROF = OFFSETS["PROF"]
I_UMAX = OFFSETS["UMAX"]
I_MRAC = OFFSETS["MRAC"]
I_GS = OFFSETS["GS"]
I_SIG = OFFSETS["SIG"]
I_PLANT = OFFSETS["PLANT"]
I_PAR = OFFSETS["PAR"]
I_XLIM = OFFSETS["XLIM"]
I_GLIM = OFFSETS["GLIM"]
I_AM = OFFSETS["AM"]
I_PB = OFFSETS["PB"]
I_CURBW = OFFSETS["CURBW"]
I_TS = OFFSETS["TS"]
I_NOISE = OFFSETS["NOISE"]
I_QUANT = OFFSETS["QUANT"]
I_SEED = OFFSETS["SEED"]
I_HOLD = OFFSETS["HOLD"]
I_DOB = OFFSETS["DOB"]
I_FFC = OFFSETS["FFC"]
I_DOBHOLD = OFFSETS["DOBHOLD"]
I_SCHED = OFFSETS["SCHED"]
I_SCH_L = OFFSETS["SCH_L"]
I_BS = OFFSETS["BS"]
I_KTAB = OFFSETS["KTAB"]
I_PBTAB = OFFSETS["PBTAB"]

#: Recorded-channel rows written by the kernel after the state.
CH_U = CHANNEL_INDEX["u"]
CH_U_AD = CHANNEL_INDEX["u_ad"]
CH_FRICTION = CHANNEL_INDEX["friction"]
CH_L = CHANNEL_INDEX["l"]
CH_L_D = CHANNEL_INDEX["l_d"]
CH_L_DD = CHANNEL_INDEX["l_dd"]
CH_D_HAT = CHANNEL_INDEX["d_hat"]
CH_MODE = CHANNEL_INDEX["mode"]
N_CHANNELS = len(CHANNELS)

#: Checksum of the layout compiled into the kernel (see the module docstring).
STAMP = (N_STATE, N_CHANNELS, N_PAR, N_PAR_SCHED,
         sum((i + 1) * OFFSETS[name] for i, (name, _) in enumerate(FIELDS + SCHEDULE_FIELDS)))

if min(CH_U, CH_U_AD, CH_FRICTION, CH_L, CH_L_D, CH_L_DD, CH_D_HAT, CH_MODE) != N_STATE \
        or N_CHANNELS != N_STATE + 8 or CHANNEL_INDEX["i_loop"] != I_CURRENT \
        or CHANNEL_INDEX["dob_state"] != I_OBSERVER or I_OBSERVER != N_STATE - 1 \
        or I_CURRENT != I_OBSERVER - 1:
    raise RuntimeError("recorded channels must be the N_STATE states, then 8 signals")
if len(HOLD_FIELDS) != SIZES["HOLD"] or len(OBSERVER_HOLD_FIELDS) != SIZES["DOBHOLD"]:
    raise RuntimeError("HOLD_FIELDS and OBSERVER_HOLD_FIELDS must name every entry of their "
                       "fields")


def _check_size(name, n, prefix=False):
    size = SIZES[name]
    if not (n <= size if prefix else n == size):
        raise ValueError(f"layout field {name!r} has size {size}, got {n}")


def put(sp, name, values, prefix=False):
    """Write field ``name`` of the parameter vector ``sp`` in place and return ``sp``.

    The size of ``values`` must be the field's, or at most it with ``prefix=True`` (a gain
    table of fewer than :data:`MAX_NODES` nodes).
    """
    values = np.ravel(np.asarray(values, dtype=float))
    _check_size(name, values.size, prefix)
    at = OFFSETS[name]
    sp[at:at + values.size] = values
    return sp


#: Entries of the parameter vector of each tuple of field names :func:`put_fields` wrote.
_FIELD_ENTRIES = {}


def put_fields(sp, fields):
    """:func:`put` of every field of the dict ``fields`` (name -> a float or a list or tuple
    of floats) in one assignment, each field's size checked as there; returns ``sp``."""
    names = tuple(fields)
    at = _FIELD_ENTRIES.get(names)
    if at is None:
        at = _FIELD_ENTRIES[names] = np.concatenate(
            [np.arange(OFFSETS[n], OFFSETS[n] + SIZES[n]) for n in names])
    flat = []
    for name, value in fields.items():
        if isinstance(value, (list, tuple)):
            _check_size(name, len(value))
            flat.extend(value)
        else:
            _check_size(name, 1)
            flat.append(value)
    sp[at] = flat
    return sp
