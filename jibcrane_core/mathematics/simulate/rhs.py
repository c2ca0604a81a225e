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
mode logic), :func:`segment_at` (the Coulomb segment of eq. (36) a run starts in),
:func:`sample_controller` (the sampled-data controller with its sensors,
:func:`measure`, :func:`standard_normal`), the control law's pieces shared by the
continuous and the sampled law (:func:`feedback`, :func:`error_times_pb`), and the
single-point evaluators :func:`eval_profile`, :func:`eval_rhs`,
:func:`eval_acc` used by the Python API and the tests. :data:`SOURCE_STAMP` fingerprints
the sources compiled into the drivers' caches (see :func:`check_compiled_stamp`).
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numba
import numpy as np

from .. import disturbance_observer, friction, model, reference
from ..friction import (
    kinetic_scalar, paper_scalar, segment_scalar, tanh_scalar, threshold_scalar,
)
from . import layout
from .layout import (
    CH_D_HAT, CH_FRICTION, CH_L, CH_L_D, CH_L_DD, CH_MODE, CH_U, CH_U_AD, I_AM, I_BS,
    I_CURBW, I_CURRENT, I_DOB, I_DOBHOLD, I_FFC, I_FMODEL, I_FR, I_GS, I_HOLD, I_K, I_KTAB,
    I_MRAC, I_NOISE, I_OBSERVER, I_PAR, I_PB, I_PBTAB, I_PLANT, I_PROF, I_QUANT, I_R, I_SCH_L,
    I_SCHED, I_SEED, I_SIG, I_TS, I_UMAX, I_VEPS, N_FR, N_PAR, N_STATE, STAMP,
)

__all__ = ["signals", "profile", "gain_node", "gain_weights", "table_entry", "feedback",
           "error_times_pb", "saturate", "acc_affine", "rhs", "standard_normal", "measure", "sample_controller",
           "eval_normal", "eval_measure", "push_and_threshold", "segment_at", "mode_at_rest",
           "illinois_next", "illinois_update",
           "record", "eval_profile", "eval_rhs", "eval_acc", "SOURCE_STAMP",
           "check_compiled_stamp"]


def _source_stamp():
    """Layout stamp and a hash of every source inlined into the compiled drivers.

    numba caches a function against its own file only; the drivers compile this module,
    the friction laws, the plant, the law (14), the disturbance observer and the run loop's
    shared parts (:mod:`.loop`) into their machine code, so a change in
    any of them must invalidate their caches.
    """
    digest = hashlib.sha256(repr(STAMP).encode())
    for mod in (layout, friction, model, reference, disturbance_observer):
        digest.update(Path(mod.__file__).read_bytes())
    digest.update(Path(__file__).read_bytes())
    digest.update(Path(__file__).with_name("loop.py").read_bytes())  # imports this module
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
_observer_rate = numba.njit(cache=True, inline="always")(disturbance_observer.observer_rate)
_observer_estimate = numba.njit(cache=True, inline="always")(
    disturbance_observer.observer_estimate)
_observer_update = numba.njit(cache=True, inline="always")(
    disturbance_observer.sampled_observer_update)
_feedforward = numba.njit(cache=True, inline="always")(disturbance_observer.coulomb_feedforward)


@numba.njit(cache=True, inline="always")
def acc_affine(nonlinear, m_j, m_p, g, gam, gd, l, ld, ldd):
    """Accelerations as ``q'' = a + b f`` (f = net horizontal force on the trolley).

    Compiles ``model.accelerations_affine_in_force``: nonlinear = the Lagrange equations,
    linear = eq. (25) (sin -> gamma, cos -> 1, no gamma'^2 term).
    """
    if nonlinear:
        return _accelerations(m_j, m_p, g, math.sin(gam), math.cos(gam), gd, l, ld, ldd, True)
    return _accelerations(m_j, m_p, g, gam, 1.0, gd, l, ld, ldd, False)


@numba.njit(cache=True, inline="always")
def gain_weights(l, sp):
    """``(scheduled, w, j0)``: whether ``K(l)`` is tabulated, and its node and weight at ``l``."""
    if sp.size > N_PAR and sp[I_SCHED] > 0.0:
        kb = gain_node(l, sp)
        w = kb - math.floor(kb)
        return True, w, int(kb - w)
    return False, 0.0, 0


@numba.njit(cache=True, inline="always")
def table_entry(sp, at, w, j0, i):
    """Entry ``i`` of a node-major table at offset ``at``, interpolated between nodes."""
    v0 = sp[at + 5 * j0 + i]
    return v0 if w == 0.0 else v0 + w * (sp[at + 5 * (j0 + 1) + i] - v0)


@numba.njit(cache=True, inline="always")
def feedback(sp, sched, w, j0, x0, x1, x2, x3, x4):
    """``-K x~`` (eq. 11) with the constant gain or ``K(l)`` from the table."""
    if sched:
        u = 0.0
        u -= table_entry(sp, I_KTAB, w, j0, 0) * x0
        u -= table_entry(sp, I_KTAB, w, j0, 1) * x1
        u -= table_entry(sp, I_KTAB, w, j0, 2) * x2
        u -= table_entry(sp, I_KTAB, w, j0, 3) * x3
        u -= table_entry(sp, I_KTAB, w, j0, 4) * x4
        return u
    return -(sp[I_K] * x0 + sp[I_K + 1] * x1 + sp[I_K + 2] * x2 + sp[I_K + 3] * x3
             + sp[I_K + 4] * x4)


@numba.njit(cache=True, inline="always")
def error_times_pb(sp, sched, w, j0, p, s, x0, x1, x2, x3, x4):
    """``e^T P B(l)`` of the law (14), ``e = x_m - x~`` (the 5th entry of ``P B`` is 0 for
    the paper's error model)."""
    acc = 0.0
    for i in range(5):
        xi_ = x0 if i == 0 else x1 if i == 1 else x2 if i == 2 else x3 if i == 3 else x4
        if sched:  # P(l) B(l) tabulated on the gain's nodes
            pbi = table_entry(sp, I_PBTAB, w, j0, i)
        else:
            pbi = sp[I_PB + i] + p * sp[I_PB + 5 + i]
        acc += (s[5 + i] - xi_) * pbi
    return acc


@numba.njit(cache=True, inline="always")
def saturate(u, umax):
    if u > umax:
        return umax
    if u < -umax:
        return -umax
    return u


@numba.njit(cache=True, inline="always")
def held_current(t, u, sp):
    """Current of the first-order loop at ``t`` under the command ``u`` held since the last
    sample: ``i = u + (i_k - u) exp(-w (t - t_k))`` (its exact solution)."""
    i_k = sp[I_HOLD + 8]
    return u + (i_k - u) * math.exp(-sp[I_CURBW] * (t - sp[I_HOLD + 9]))


@numba.njit(cache=True)
def rhs(t, s, sp, mode, seg, ds):
    """Closed-loop right-hand side into ``ds``; returns ``(u, u_ad, F_n, l, l', l'', d^)``
    (see :func:`_closed_loop`)."""
    return _closed_loop(t, s, sp, mode, seg, ds, True)


@numba.njit(cache=True)
def signals(t, s, sp, mode, seg, ds):
    """``(u, u_ad, F_n, l, l', l'', d^)`` of :func:`rhs` without the derivatives (``ds`` is
    scratch; the plant's accelerations are computed only while stuck, where ``F_n`` is the
    net push): what the recording and the break-away test need, from the same code."""
    return _closed_loop(t, s, sp, mode, seg, ds, False)


@numba.njit(cache=True, inline="always")
def _closed_loop(t, s, sp, mode, seg, ds, derivatives):
    """Closed-loop right-hand side; returns ``(u, u_ad, F_n, l, l', l'', d^)``.

    ``mode`` matters for stick-slip only: 0 stuck (xi, xi' frozen, F_n = net push), +-1 sliding.
    ``seg`` is the segment of eq. (36) whose Coulomb level the friction uses
    (``friction.segment_scalar``), held by the drivers between located break crossings.
    ``u`` is the motor current that makes the force (the current loop's state when there is
    one). Sampled (``sp[I_TS] > 0``): the command, the integrator input and the law's
    ``e^T P B`` and regressor are the values held at the last sample (:func:`sample_controller`).
    Continuous, the disturbance observer (``sp[I_DOB] > 0``) compensates ``-d^ / k_t`` from its
    state ``s[I_OBSERVER]`` and the Coulomb feed-forward (``sp[I_FFC] > 0``) adds
    ``f^_c sgn(xi') / k_t``, the sign the stick-slip mode's (0 stuck) with that law.

    One function on purpose: split into four numba helpers (inlined or not) both drivers
    took 1.4 to 1.9 times as long (paired runs in one process, bit-identical results).
    """
    l, ld, ldd = profile(t, sp[I_PROF], sp[I_PROF + 1], sp[I_PROF + 2], sp[I_PROF + 3])
    xi = s[0]
    gam = s[1]
    xid = s[2]
    gd = s[3]
    sampled = sp[I_TS] > 0.0
    sched, w, j0 = gain_weights(l, sp)
    mrac = sp[I_MRAC] > 0.0
    omega = sp[I_DOB]
    fm = sp[I_FMODEL]
    m_j = sp[I_PAR]
    m_p = sp[I_PAR + 1]
    k_t = sp[I_PAR + 2]
    g = sp[I_PAR + 3]
    if sampled:
        u = sp[I_HOLD]
        u_ad = sp[I_HOLD + 1]
        d_hat = sp[I_DOBHOLD]
    else:
        u = feedback(sp, sched, w, j0, xi, gam, xid, gd, s[4])
        u_ad = 0.0
        if mrac:
            # eq. (13) with phi = [xi, 0, xi', 0] (eq. 34)
            u_ad = s[10] * xi + s[12] * xid
            u -= u_ad
        d_hat = 0.0
        if omega > 0.0:  # I = u_nom - d^ / k_t
            d_hat = _observer_estimate(s[I_OBSERVER], omega, m_j - m_p, xid)
            u -= d_hat / k_t
        if sp[I_FFC] > 0.0:  # I = u_nom + f^_c sgn(xi') / k_t
            u += _feedforward(sp[I_FFC], float(mode) if fm == 1.0 else xid, k_t)
        u = saturate(u, sp[I_UMAX])
    command = u
    bandwidth = sp[I_CURBW]
    ds[I_CURRENT] = 0.0
    if bandwidth > 0.0:  # first-order current loop: the command is its reference
        if sampled:  # held command: i(t) in closed form from the last sample
            u = held_current(t, u, sp)
        else:
            ds[I_CURRENT] = bandwidth * (u - s[I_CURRENT])
            u = s[I_CURRENT]
        u = saturate(u, sp[I_UMAX])  # the drive limits the current itself
    force = k_t * u
    fr = sp[I_FR:I_FR + N_FR]
    fc = fr[2 + seg]  # the held segment's Coulomb level
    stuck = fm == 1.0 and mode == 0
    if not (derivatives or stuck):  # the signals need no acceleration
        a_xi = a_g = b_xi = b_g = 0.0
    else:
        a_xi, a_g, b_xi, b_g = acc_affine(sp[I_PLANT] > 0.0, m_j, m_p, g, gam, gd, l, ld, ldd)
    f_net = 0.0
    if stuck:
        f_net = -a_xi / b_xi  # the net force that keeps xi'' = 0
        Fn = force - f_net
    elif fm == 1.0:
        Fn = kinetic_scalar(fr, fc, xid, float(mode))
    elif fm == 2.0:
        Fn = paper_scalar(fr, fc, xid, u)
    elif fm == 3.0:
        Fn = tanh_scalar(fr, fc, xid, sp[I_VEPS])
    else:
        Fn = 0.0
    if not derivatives:  # signals only: ds is not written beyond the current loop's entry
        return u, u_ad, Fn, l, ld, ldd, d_hat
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
    ds[4] = sp[I_HOLD + 2] if sampled else sp[I_R] - (xi - l * gam)
    ds[I_OBSERVER] = 0.0
    if omega > 0.0 and not sampled:  # the momentum observer, fed the command
        ds[I_OBSERVER] = _observer_rate(s[I_OBSERVER], omega, m_j - m_p, k_t, m_p, g, ldd, gam,
                                        xid, command)
    if mrac:
        p = 1.0 / l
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
                kx += table_entry(sp, I_KTAB, w, j0, i) * s[5 + i]
            for i in range(5):
                ds[5 + i] -= (sp[I_BS + i] + p * sp[I_BS + 5 + i]) * kx
        if sampled:
            eTPB = sp[I_HOLD + 3]
            phi_xi = sp[I_HOLD + 4]
            phi_xid = sp[I_HOLD + 5]
        else:
            eTPB = error_times_pb(sp, sched, w, j0, p, s, xi, gam, xid, gd, s[4])
            phi_xi = xi
            phi_xid = xid
        # eq. (14): W' = -gamma_s phi e^T P B - sigma W, phi = [xi, 0, xi', 0]
        gs = sp[I_GS]
        sig = sp[I_SIG]
        ds[10] = _sigma_law(s[10], phi_xi, eTPB, gs, sig)
        ds[11] = _sigma_law(s[11], 0.0, eTPB, gs, sig)
        ds[12] = _sigma_law(s[12], phi_xid, eTPB, gs, sig)
        ds[13] = _sigma_law(s[13], 0.0, eTPB, gs, sig)
    else:
        for i in range(5, 14):
            ds[i] = 0.0
    return u, u_ad, Fn, l, ld, ldd, d_hat


@numba.njit(cache=True, inline="always")
def _splitmix64(x):
    """SplitMix64 finaliser of a 64-bit word (the counter-based noise generator)."""
    z = x + np.uint64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@numba.njit(cache=True)
def standard_normal(seed, k, channel):
    """Standard normal number of sample ``k`` and sensor ``channel`` (0 xi, 1 gamma).

    A function of ``(seed, k, channel)`` only (SplitMix64 of the counter, Box–Muller), so a
    run's noise does not depend on the thread, chunk or machine it runs on.
    """
    a = _splitmix64(np.uint64(seed) ^ _splitmix64(np.uint64(2 * k + channel)))
    b = _splitmix64(a)
    u1 = (float(a >> np.uint64(11)) + 0.5) * 2.0 ** -53
    u2 = float(b >> np.uint64(11)) * 2.0 ** -53
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@numba.njit(cache=True, inline="always")
def measure(value, std, step, seed, k, channel):
    """Sensor reading: the value plus white noise, then quantized to ``step`` (0: none)."""
    if std > 0.0:
        value += std * standard_normal(seed, k, channel)
    if step > 0.0:
        value = step * math.floor(value / step + 0.5)
    return value


@numba.njit(cache=True)
def sample_controller(t, s, sp, k):
    """The sampled-data controller at its ``k``-th sample ``t = k T_s`` (zero-order hold).

    Measures ``xi`` and ``gamma`` (:func:`measure`), estimates the velocities by backward
    differences (0 at ``k = 0``), computes the command of eqs. (11)-(13) from the measured
    ``x~`` (the integrator state ``z`` is the controller's own) and writes it, with the
    integrator input ``r - y_meas`` and the law's ``e^T P B`` and regressor, into the held
    values ``sp[I_HOLD:]`` that :func:`rhs` uses until the next sample. With the disturbance
    observer (``sp[I_DOB] > 0``) it updates ``d^_k`` from the same measurements
    (``disturbance_observer.sampled_observer_update``, from ``k = 2``) and subtracts
    ``d^_k / k_t``; with the Coulomb feed-forward it adds ``f^_c sgn(xi'_est) / k_t``.
    """
    l = profile(t, sp[I_PROF], sp[I_PROF + 1], sp[I_PROF + 2], sp[I_PROF + 3])[0]
    if sp[I_CURBW] > 0.0:  # the current loop's state at this sample, under the old command
        s[I_CURRENT] = s[I_CURRENT] if k == 0 else held_current(t, sp[I_HOLD], sp)
        sp[I_HOLD + 8] = s[I_CURRENT]
        sp[I_HOLD + 9] = t
    seed = int(sp[I_SEED])
    xi = measure(s[0], sp[I_NOISE], sp[I_QUANT], seed, k, 0)
    gam = measure(s[1], sp[I_NOISE + 1], sp[I_QUANT + 1], seed, k, 1)
    ts = sp[I_TS]
    xid = 0.0 if k == 0 else (xi - sp[I_HOLD + 6]) / ts
    gd = 0.0 if k == 0 else (gam - sp[I_HOLD + 7]) / ts
    sched, w, j0 = gain_weights(l, sp)
    u = feedback(sp, sched, w, j0, xi, gam, xid, gd, s[4])
    u_ad = 0.0
    eTPB = 0.0
    if sp[I_MRAC] > 0.0:
        u_ad = s[10] * xi + s[12] * xid
        u -= u_ad
        eTPB = error_times_pb(sp, sched, w, j0, 1.0 / l, s, xi, gam, xid, gd, s[4])
    omega = sp[I_DOB]
    if omega > 0.0:
        d_hat = 0.0
        if k >= 2:
            m_p = sp[I_PAR + 1]
            ldd_1 = profile(t - ts, sp[I_PROF], sp[I_PROF + 1], sp[I_PROF + 2],
                            sp[I_PROF + 3])[2]
            d_hat = _observer_update(sp[I_DOBHOLD], math.exp(-omega * ts), sp[I_PAR] - m_p,
                                     sp[I_PAR + 2], m_p, sp[I_PAR + 3], ts, xi, sp[I_HOLD + 6],
                                     sp[I_DOBHOLD + 1], sp[I_DOBHOLD + 2], sp[I_DOBHOLD + 3],
                                     ldd_1, sp[I_HOLD + 7])
        sp[I_DOBHOLD] = d_hat
        u -= d_hat / sp[I_PAR + 2]
    if sp[I_FFC] > 0.0:
        u += _feedforward(sp[I_FFC], xid, sp[I_PAR + 2])
    u = saturate(u, sp[I_UMAX])
    if omega > 0.0:  # the observer's memory: xi_{k-1} and the commands, shifted
        sp[I_DOBHOLD + 1] = sp[I_HOLD + 6]
        sp[I_DOBHOLD + 3] = sp[I_DOBHOLD + 2]
        sp[I_DOBHOLD + 2] = u
    sp[I_HOLD] = u
    sp[I_HOLD + 1] = u_ad
    sp[I_HOLD + 2] = sp[I_R] - (xi - l * gam)
    sp[I_HOLD + 3] = eTPB
    sp[I_HOLD + 4] = xi
    sp[I_HOLD + 5] = xid
    sp[I_HOLD + 6] = xi
    sp[I_HOLD + 7] = gam


@numba.njit(cache=True)
def push_and_threshold(t, s, sp, seg, scratch):
    """Net applied force the stuck friction must cancel, and the break-away threshold of
    segment ``seg``."""
    Fn = signals(t, s, sp, 0, seg, scratch)[2]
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
    u, u_ad, Fn, l, ld, ldd, d_hat = _closed_loop(t, s, sp, mode, seg, scratch, False)  # signals()
    for i in range(N_STATE):
        rec[i, j] = s[i]
    rec[CH_U, j] = u
    rec[CH_U_AD, j] = u_ad
    rec[CH_FRICTION, j] = Fn
    rec[CH_L, j] = l
    rec[CH_L_D, j] = ld
    rec[CH_L_DD, j] = ldd
    rec[CH_D_HAT, j] = d_hat
    rec[CH_MODE, j] = mode


@numba.njit(cache=True)
def eval_profile(t, l0, l1, t0, T, out):
    for i in range(t.size):
        out[0, i], out[1, i], out[2, i] = profile(t[i], l0, l1, t0, T)


@numba.njit(cache=True)
def eval_measure(values, std, step, seed, channel, out):
    for i in range(values.size):
        out[i] = measure(values[i], std, step, seed, i, channel)


@numba.njit(cache=True)
def eval_normal(seed, k, channel, out):
    for i in range(k.size):
        out[i] = standard_normal(seed, k[i], channel)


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
