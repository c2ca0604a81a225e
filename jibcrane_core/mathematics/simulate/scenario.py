"""What one closed-loop run is: the rope profile (:class:`HoistProfile`), a gain scheduled on
the rope length (:class:`GainSchedule`), the MRAC law's ingredients (:class:`MRACSetup`,
:func:`mrac_setup`, :func:`scheduled_mrac_setup`) and the run itself (:class:`Scenario`),
packed into the kernel's parameter vector by :meth:`Scenario.pack`.

Hoisting profile
----------------
:class:`HoistProfile`: a minimum-jerk (quintic) change of the rope length from ``l_start`` to
``l_end`` during ``[t_start, t_start + duration]``, constant outside; ``|l'| <= 1.875 |dl| / T``,
``|l''| <= 5.774 |dl| / T^2``, ``l''`` continuous. The default lowers the load from 0.1 m to
0.6 m during 0.5-4.5 s (peak ``l' = 0.234``, ``l'' = 0.180``), inside eq. (29). Profiles outside
the box are rejected.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from .. import reference
from ..checks import (GAIN_CHOICES, PLANT_CHOICES, check_choice, check_coulomb_ff_level,
                      check_dob_bandwidth, check_nonnegative,
                      check_positive, check_real, check_vector)
from ..friction import FRICTION_CODES, FrictionParameters, check_friction_model
from ..printed import PAPER_GAMMA_S, PAPER_SIGMA
from .rhs import eval_profile
from .layout import I_OBSERVER, MAX_NODES, N_PAR, N_PAR_SCHED, N_STATE, put, put_fields

__all__ = [
    "PLANTS", "GAIN_CHOICES", "check_plant", "check_gain_choice", "HoistProfile",
    "GainSchedule", "MRACSetup", "reference_model_affine_terms", "mrac_setup",
    "scheduled_mrac_setup", "Scenario",
]

PLANTS = PLANT_CHOICES


def check_plant(name, value):
    """Return ``value`` if it is ``"linear"`` or ``"nonlinear"``, else raise ``ValueError``."""
    return check_choice(name, value, PLANTS)


def check_gain_choice(name, value):
    """Return ``value`` if it is ``"synthesized"`` or ``"paper"``, else raise ``ValueError``."""
    return check_choice(name, value, GAIN_CHOICES)


@dataclass(frozen=True)
class HoistProfile:
    """Minimum-jerk rope-length change ``l_start -> l_end`` during ``[t_start, t_start+duration]``.

    ``l(t) = l_start + (l_end - l_start) p(s)``, ``p(s) = 10 s^3 - 15 s^4 + 6 s^5``,
    ``s = (t - t_start) / duration`` clipped to [0, 1]. Constant rope: ``l_start == l_end``
    (``duration`` may then be 0).
    """

    l_start: float = 0.1
    l_end: float = 0.6
    t_start: float = 0.5
    duration: float = 4.0

    def __post_init__(self):
        object.__setattr__(self, "l_start", check_positive("l_start", self.l_start))
        object.__setattr__(self, "l_end", check_positive("l_end", self.l_end))
        object.__setattr__(self, "t_start", check_nonnegative("t_start", self.t_start))
        object.__setattr__(self, "duration", check_nonnegative("duration", self.duration))
        if self.duration == 0.0 and self.l_start != self.l_end:
            raise ValueError("duration must be > 0 when l_start != l_end (a jump in l)")

    @classmethod
    def constant(cls, l):
        """A fixed rope length ``l``."""
        return cls(l, l, 0.0, 0.0)

    #: max |l'| = PEAK_RATE |dl| / T and max |l''| = PEAK_ACCELERATION |dl| / T^2 (the quintic).
    PEAK_RATE = 15.0 / 8.0
    PEAK_ACCELERATION = 10.0 / math.sqrt(3.0)

    @property
    def peak_rates(self):
        """``(max |l'|, max |l''|)`` of the profile (closed form of the quintic)."""
        if self.duration == 0.0:
            return 0.0, 0.0
        d = abs(self.l_end - self.l_start)
        return self.PEAK_RATE * d / self.duration, self.PEAK_ACCELERATION * d / self.duration**2

    @classmethod
    def shortest_duration(cls, l_start, l_end, ld_max, ldd_max):
        """Shortest ``duration`` whose peak ``|l'|``, ``|l''|`` stay within ``ld_max``, ``ldd_max``.

        Inverts :attr:`peak_rates`; a zero bound with ``l_start != l_end`` has no duration
        (``ValueError``, naming the bound).
        """
        d = abs(float(l_end) - float(l_start))
        if d == 0.0:
            return 0.0
        for name, bound in (("ld_max", ld_max), ("ldd_max", ldd_max)):
            if not bound > 0.0:
                raise ValueError(f"{name} must be > 0 to change the rope length, got {bound}")
        return max(cls.PEAK_RATE * d / ld_max, math.sqrt(cls.PEAK_ACCELERATION * d / ldd_max))

    def evaluate(self, t):
        """``(l, l', l'')`` at times ``t`` (same routine as the compiled kernel)."""
        t = np.ascontiguousarray(np.atleast_1d(np.asarray(t, dtype=float)))
        out = np.empty((3, t.size))
        eval_profile(t, self.l_start, self.l_end, self.t_start, self.duration, out)
        return out[0], out[1], out[2]

    def frozen_lengths(self, n=7):
        """``n`` rope lengths spanning the profile's range, for the frozen stability check."""
        return np.linspace(min(self.l_start, self.l_end), max(self.l_start, self.l_end), n)

    def check_in_box(self, box):
        """Raise ``ValueError`` unless ``l``, ``l'``, ``l''`` stay inside ``box`` (eq. 29)."""
        lo, hi = sorted((self.l_start, self.l_end))
        ld, ldd = self.peak_rates
        sgn = 1.0 if self.l_end >= self.l_start else -1.0
        checks = (
            ("l", (lo, hi), box.l_bounds),
            ("l'", tuple(sorted((0.0, sgn * ld))), box.ld_bounds),
            ("l''", (-ldd, ldd), box.ldd_bounds),
        )
        for name, (a, b), (blo, bhi) in checks:
            if a < blo - 1e-12 or b > bhi + 1e-12:
                raise ValueError(
                    f"rope profile leaves the box of eq. (29): {name} spans [{a:.4g}, {b:.4g}] "
                    f"but must stay in [{blo:.4g}, {bhi:.4g}] ({self})")
        return self

    def as_dict(self):
        """Plain dict for JSON results."""
        return {"l_start": self.l_start, "l_end": self.l_end, "t_start": self.t_start,
                "duration": self.duration}


@dataclass(frozen=True, eq=False)
class GainSchedule:
    """Scheduled gain ``K(l)`` tabulated on uniform rope-length nodes (``u = -K(l) x~``).

    Linear interpolation between the nodes, held at the end values outside
    ``[l_start, l_end]``; the compiled kernel and :meth:`__call__` evaluate the same
    formula. Build from a function with :meth:`from_function`.

    Parameters
    ----------
    l_start, l_end : float
        First and last node [m], ``0 < l_start < l_end``.
    K_table : array_like (n, 5)
        ``K`` at the ``n`` nodes, ``2 <= n <= 257``.
    """

    l_start: float
    l_end: float
    K_table: np.ndarray = field(repr=False)

    def __post_init__(self):
        l0 = check_positive("l_start", self.l_start)
        l1 = check_positive("l_end", self.l_end)
        if not l1 > l0:
            raise ValueError(f"l_end must be > l_start, got {l0!r}, {l1!r}")
        K = np.array(self.K_table, dtype=float)
        if K.ndim != 2 or K.shape[1] != 5 or not 2 <= K.shape[0] <= MAX_NODES:
            raise ValueError(f"K_table must have shape (n, 5) with 2 <= n <= {MAX_NODES}, "
                             f"got {K.shape}")
        if not np.all(np.isfinite(K)):
            raise ValueError("K_table has non-finite entries")
        K.setflags(write=False)
        object.__setattr__(self, "l_start", l0)
        object.__setattr__(self, "l_end", l1)
        object.__setattr__(self, "K_table", K)

    @classmethod
    def from_function(cls, K_of_l, l_bounds, n=129):
        """Sample ``K_of_l(l)`` (5,) on ``n`` uniform nodes of ``l_bounds``."""
        l0, l1 = (float(v) for v in l_bounds)
        nodes = np.linspace(l0, l1, int(n))
        return cls(l0, l1, np.stack([check_vector("K(l)", K_of_l(l), 5) for l in nodes]))

    @property
    def l_nodes(self):
        return np.linspace(self.l_start, self.l_end, self.K_table.shape[0])

    def __call__(self, l):
        """``K(l)`` (5,) by the kernel's interpolation."""
        n = self.K_table.shape[0]
        kb = min(max((float(l) - self.l_start) / ((self.l_end - self.l_start) / (n - 1)), 0.0),
                 n - 1.0)
        j0 = int(math.floor(kb))
        w = kb - j0
        if w == 0.0:
            return self.K_table[j0].copy()
        return self.K_table[j0] + w * (self.K_table[j0 + 1] - self.K_table[j0])

    def interpolation_error(self, K_of_l, n_check=1001):
        """Largest ``|K_table(l) - K_of_l(l)|`` over ``n_check`` points, relative to max|K|."""
        ls = np.linspace(self.l_start, self.l_end, n_check)
        err = max(np.abs(self(l) - K_of_l(l)).max() for l in ls)
        return float(err / np.abs(self.K_table).max())

    def as_dict(self):
        return {"l_start": self.l_start, "l_end": self.l_end, "n_nodes": len(self.K_table)}


@dataclass(frozen=True)
class MRACSetup:
    """Everything the compiled kernel needs for the MRAC law of eqs. (12)-(14).

    ``A_m(l) = A_0 + l A_l + (1/l) A_p`` (5x5 reference model with its integrator) and
    ``P B(l) = PB_0 + (1/l) PB_p`` padded to 5 entries (the 5th is 0 for the ``"paper"``
    error model), both exact affine splits of
    :func:`jibcrane_core.mathematics.reference.closed_loop_matrices`; ``P`` from eq. (15).
    """

    A_terms: np.ndarray = field(repr=False)  # (3, 5, 5): A_0, A_l, A_p
    PB_terms: np.ndarray = field(repr=False)  # (2, 5): PB_0, PB_p
    P: np.ndarray = field(repr=False)
    gamma_s: float = PAPER_GAMMA_S
    sigma: float = PAPER_SIGMA
    K: np.ndarray = field(default=None, repr=False)
    error_model: str = reference.DEFAULT_ERROR_MODEL
    #: Scheduled gain: then ``A_terms`` hold the open loop (``K = 0``) and the kernel adds
    #: ``-B(l) K(l)`` with ``B(l) = B_terms[0] + (1/l) B_terms[1]`` (see scheduled_mrac_setup).
    schedule: GainSchedule | None = field(default=None, repr=False)
    B_terms: np.ndarray | None = field(default=None, repr=False)
    #: Scheduled gain: ``P(l) B(l)`` at the schedule's nodes (interpolated like ``K(l)``).
    PB_table: np.ndarray | None = field(default=None, repr=False)

    def error_signal(self, x, x_m, l):
        """``e^T P B(l)`` of the law (14) from recorded states (the scalar that drives ``W_hat``).

        ``x``, ``x_m`` have shape ``(5, ...)`` (``x~`` and the reference model incl. ``z``),
        ``l`` broadcasts against the trailing axes; for ``"paper"`` only the 4 plant states
        enter (the 5th entry of ``P B`` is 0).
        """
        l = np.asarray(l, dtype=float)
        if self.PB_table is not None:  # scheduled: the kernel's interpolation in l
            nodes = self.schedule.l_nodes
            PB = np.stack([np.interp(np.ravel(l), nodes, c) for c in self.PB_table.T])
        else:
            PB = self.PB_terms[0][:, None] + np.multiply.outer(self.PB_terms[1],
                                                               1.0 / np.ravel(l))
        e = (np.asarray(x_m, dtype=float) - np.asarray(x, dtype=float)).reshape(5, -1)
        return np.sum(e * PB, axis=0).reshape(np.shape(x)[1:])

    def with_rates(self, gamma_s=None, sigma=None):
        """The same reference model and P with other adaptation gains."""
        return replace(self, gamma_s=self.gamma_s if gamma_s is None else check_positive(
            "gamma_s", gamma_s), sigma=self.sigma if sigma is None else check_nonnegative(
            "sigma", sigma))


def reference_model_affine_terms(params, K):
    """Exact split ``A_m(l) = A_0 + l A_l + (1/l) A_p``, ``B_ad(l) = B_0 + (1/l) B_p`` (eq. 12).

    The 5-state reference model with its integrator for the constant gain ``K`` (5,) (``K = 0``:
    the open loop), read off :func:`jibcrane_core.mathematics.reference.closed_loop_matrices`
    at the three points ``(l, p) = (1, 1), (2, 1), (1, 2)``: exact since that function is
    affine in ``(l, p = 1/l)``. Verified against ``reference.reference_model`` at
    ``l = 0.37`` (``RuntimeError`` on a mismatch).

    Returns
    -------
    A_0, A_l, A_p : (5, 5) ndarray
    B_0, B_p : (5,) ndarray
    """
    K = check_vector("K", K, 5)
    K_x, K_I = K[:4], K[4]
    A11, B11 = reference.closed_loop_matrices(params, K_x, K_I, 1.0, 1.0)
    A21, _ = reference.closed_loop_matrices(params, K_x, K_I, 2.0, 1.0)
    A12, B12 = reference.closed_loop_matrices(params, K_x, K_I, 1.0, 2.0)
    A_l, A_p = A21 - A11, A12 - A11
    B_p = (B12 - B11)[:, 0]
    A_0, B_0 = A11 - A_l - A_p, B11[:, 0] - B_p
    l_chk = 0.37
    ref = reference.reference_model(params, K_x, K_I, l_chk)
    err = np.abs(A_0 + l_chk * A_l + A_p / l_chk - ref.A_m).max()
    err_b = np.abs(B_0 + B_p / l_chk - ref.B_ad[:, 0]).max()
    if err > 1e-9 * (1 + np.abs(ref.A_m).max()) or err_b > 1e-12 * (1 + np.abs(ref.B_ad).max()):
        raise RuntimeError(f"reference model is not affine in (l, 1/l): mismatch {err}, {err_b}")
    return A_0, A_l, A_p, B_0, B_p


def _pb_terms(P, B_0, B_p, n_e):
    """``P B_ad = PB_0 + (1/l) PB_p`` padded to 5 entries (the 5th is 0 when ``n_e = 4``)."""
    PB_terms = np.zeros((2, 5))
    PB_terms[0, :n_e] = P @ B_0[:n_e]
    PB_terms[1, :n_e] = P @ B_p[:n_e]
    return PB_terms


def mrac_setup(params, K, P, gamma_s=PAPER_GAMMA_S, sigma=PAPER_SIGMA,
               error_model=reference.DEFAULT_ERROR_MODEL):
    """Build :class:`MRACSetup` from the gain ``K`` (5,) and the eq. (15) matrix ``P``.

    ``P`` is 4x4 for ``error_model="paper"`` (``e = x_m - x_s``, law (14) with ``B_s``) and
    5x5 for ``"augmented"`` (``e = [x_m - x_s; z_m - z]``, ``B_ad = [B_s; 0]``). The
    reference-model matrices are :func:`reference_model_affine_terms` of ``K``.
    """
    K = check_vector("K", K, 5)
    n_e = reference.error_dimension(error_model)
    P = np.asarray(P, dtype=float)
    if P.shape != (n_e, n_e):
        raise ValueError(f"P must be {n_e}x{n_e} for error_model={error_model!r}, got {P.shape}")
    if not np.allclose(P, P.T, rtol=1e-10, atol=1e-12 * np.abs(P).max()):
        raise ValueError("P must be symmetric")
    if np.linalg.eigvalsh(0.5 * (P + P.T))[0] <= 0:
        raise ValueError("P must be positive definite (eq. 15)")
    gamma_s = check_positive("gamma_s", gamma_s)
    sigma = check_nonnegative("sigma", sigma)
    A_0, A_l, A_p, B_0, B_p = reference_model_affine_terms(params, K)
    return MRACSetup(np.stack([A_0, A_l, A_p]), _pb_terms(P, B_0, B_p, n_e), P.copy(), gamma_s,
                     sigma, K.copy(), error_model)


def scheduled_mrac_setup(params, schedule, P, gamma_s=PAPER_GAMMA_S, sigma=PAPER_SIGMA,
                         error_model=reference.DEFAULT_ERROR_MODEL):
    """:class:`MRACSetup` for a scheduled gain: reference model ``A_m(l) = A(l) - B(l) K(l)``.

    ``A_terms`` is the exact ``(l, 1/l)`` split of the open loop
    (:func:`reference_model_affine_terms` at ``K = 0``, with the integrator row), ``B_terms``
    that of ``B_ad``; the kernel subtracts ``B(l) K(l) x_m``
    with the schedule's interpolated ``K(l)``. ``P`` of eq. (15) is a matrix common to
    ``A_m(l)`` on the rope range (e.g. :func:`jibcrane_core.mathematics.scheduled.scheduled_lyapunov_P`)
    or a function ``l -> P(l)``; the law uses ``P(l) B(l)`` tabulated on the schedule's
    nodes and interpolated like ``K(l)``.
    """
    if not isinstance(schedule, GainSchedule):
        raise ValueError("schedule must be a GainSchedule")
    n_e = reference.error_dimension(error_model)
    P_of_l = P if callable(P) else (lambda l, P=np.asarray(P, dtype=float): P)
    A_0, A_l, A_p, B_0, B_p = reference_model_affine_terms(params, np.zeros(5))
    PB_table = np.zeros((len(schedule.K_table), 5))
    for j, l in enumerate(schedule.l_nodes):
        Pl = np.asarray(P_of_l(l), dtype=float)
        if Pl.shape != (n_e, n_e):
            raise ValueError(f"P must be {n_e}x{n_e} for error_model={error_model!r}, "
                             f"got {Pl.shape}")
        if np.linalg.eigvalsh(0.5 * (Pl + Pl.T))[0] <= 0:
            raise ValueError(f"P must be positive definite (eq. 15), not at l={l:.4g}")
        PB_table[j, :n_e] = Pl @ (B_0 + B_p / l)[:n_e]
    P = np.asarray(P_of_l(0.5 * (schedule.l_start + schedule.l_end)), dtype=float)
    l_chk = 0.37
    K_chk = schedule(l_chk)
    ref = reference.reference_model(params, K_chk[:4], K_chk[4], l_chk)
    B_chk = B_0 + B_p / l_chk
    err = np.abs(A_0 + l_chk * A_l + A_p / l_chk - np.outer(B_chk, K_chk) - ref.A_m).max()
    if err > 1e-9 * (1 + np.abs(ref.A_m).max()):
        raise RuntimeError(f"scheduled reference model mismatch {err}")
    return MRACSetup(np.stack([A_0, A_l, A_p]), _pb_terms(P, B_0, B_p, n_e), P.copy(),
                     check_positive("gamma_s", gamma_s), check_nonnegative("sigma", sigma),
                     None, error_model, schedule, np.stack([B_0, B_p]), PB_table)


@dataclass(frozen=True)
class Scenario:
    """One closed-loop run: gain, reference, plant, friction, rope profile, MRAC or friction
    compensation, and the actuator (saturation, current loop) and sensors (sampling, noise,
    quantization).

    Parameters
    ----------
    K : array_like (5,)
        ``u = -K x~`` (package convention).
    r : float
        Step reference for the load position [m] (applied at t = 0).
    plant : {"linear", "nonlinear"}
    friction : {"stick-slip", "paper", "tanh", "none"}
    friction_params : FrictionParameters
    profile : HoistProfile
    mrac : MRACSetup or None
        ``None``: LQ only. The MRAC's own ``K`` must equal ``K``.
    i_max : float or None
        Motor current limit [A]: the command is saturated to ``|u| <= i_max``; ``None`` for
        none.
    current_bandwidth : float or None
        Bandwidth [rad/s] of a first-order current loop between the (saturated) command and
        the motor current, ``i' = current_bandwidth (u_cmd - i)``, ``i(0) = 0``; ``None``: the
        current is the command.
    sample_time : float or None
        Sampled-data controller with zero-order hold [s]: at ``t = k sample_time`` the
        sensors are read, the velocities estimated by backward differences and the command,
        the integrator input and the adaptive law's inputs computed and held until the next
        sample (:func:`jibcrane_core.mathematics.simulate.rhs.sample_controller`); ``None``:
        the continuous law.
    noise_std : array_like (2,)
        Standard deviations of white noise on the measured ``xi`` [m] and ``gamma`` [rad],
        one draw per sample (needs ``sample_time``).
    quantization : array_like (2,)
        Quantization steps of the measured ``xi`` [m] and ``gamma`` [rad], 0 for none
        (needs ``sample_time``).
    noise_seed : int
        Seed of the noise; a sample's noise is a function of the seed and the sample index.
    v_eps : float
        Velocity scale of the ``"tanh"`` regularisation [m/s].
    x0 : array_like (5,) or None
        Initial ``x~`` (default: at rest at the origin); the reference model starts equal
        to it and ``W_hat(0) = 0``.
    schedule : GainSchedule or None
        Scheduled gain ``u = -K(l(t)) x~`` (then ``K`` is not used by the kernel; an MRAC
        must be built for the same schedule by :func:`scheduled_mrac_setup`).
    dob_bandwidth : float or None
        Bandwidth ``omega`` [rad/s] of the momentum observer of the lumped trolley force ``d``
        (:mod:`jibcrane_core.mathematics.disturbance_observer`); the command is
        ``I = u_nom - d^ / k_t`` (before saturation). Sampled, the observer runs at the sample
        rate on the same measurements. ``None``: none.
    coulomb_ff_level : float or None
        Coulomb feed-forward ``I = u_nom + f^_c sgn(xi') / k_t`` with this level ``f^_c`` [N]
        (``sgn(0) = 0``; ``xi'`` the backward difference when sampled). ``None``: none.
    """

    K: np.ndarray
    r: float = 0.5
    plant: str = "nonlinear"
    friction: str = "stick-slip"
    friction_params: FrictionParameters = field(default_factory=FrictionParameters)
    profile: HoistProfile = field(default_factory=HoistProfile)
    mrac: MRACSetup | None = None
    i_max: float | None = None
    v_eps: float = 1e-3
    x0: np.ndarray | None = None
    schedule: GainSchedule | None = None
    current_bandwidth: float | None = None
    sample_time: float | None = None
    noise_std: tuple = (0.0, 0.0)
    quantization: tuple = (0.0, 0.0)
    noise_seed: int = 0
    dob_bandwidth: float | None = None
    coulomb_ff_level: float | None = None

    def __post_init__(self):
        K = check_vector("K", self.K, 5)
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "r", check_real("r", self.r))
        check_plant("plant", self.plant)
        check_friction_model("friction", self.friction)
        if not isinstance(self.friction_params, FrictionParameters):
            raise ValueError("friction_params must be a FrictionParameters")
        if not isinstance(self.profile, HoistProfile):
            raise ValueError("profile must be a HoistProfile")
        if self.schedule is not None and not isinstance(self.schedule, GainSchedule):
            raise ValueError("schedule must be a GainSchedule or None")
        if self.mrac is not None:
            if not isinstance(self.mrac, MRACSetup):
                raise ValueError("mrac must be an MRACSetup (see mrac_setup) or None")
            if self.mrac.schedule is not self.schedule:
                raise ValueError("mrac was built for another gain schedule than the scenario's "
                                 "(constant K: mrac_setup; K(l): scheduled_mrac_setup)")
            if self.mrac.K is not None and not np.array_equal(self.mrac.K, K):
                raise ValueError("mrac was built for another gain K than the scenario's K")
        if self.dob_bandwidth is not None:
            object.__setattr__(self, "dob_bandwidth",
                               check_dob_bandwidth("dob_bandwidth", self.dob_bandwidth))
        if self.coulomb_ff_level is not None:
            object.__setattr__(self, "coulomb_ff_level",
                               check_coulomb_ff_level("coulomb_ff_level", self.coulomb_ff_level))
        for name in ("i_max", "current_bandwidth", "sample_time"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        for name in ("noise_std", "quantization"):
            value = tuple(float(v) for v in check_vector(name, getattr(self, name), 2,
                                                         nonnegative=True))
            object.__setattr__(self, name, value)
            if any(value) and self.sample_time is None:
                raise ValueError(f"{name}={list(value)} acts on the sampled measurements: "
                                 "give sample_time too")
        seed = check_nonnegative("noise_seed", self.noise_seed)
        if seed != int(seed) or seed >= 2.0 ** 53:
            raise ValueError(f"noise_seed must be an integer in [0, 2**53), got {self.noise_seed!r}")
        object.__setattr__(self, "noise_seed", int(seed))
        object.__setattr__(self, "v_eps", check_positive("v_eps", self.v_eps))
        if self.x0 is not None:
            object.__setattr__(self, "x0", check_vector("x0", self.x0, 5))

    def pack(self, params, x_limit=100.0, gamma_limit=0.5 * math.pi):
        """Parameter vector read by the compiled kernel (fields of :mod:`.layout`)."""
        pr = self.profile
        sp = np.zeros(N_PAR)
        put_fields(sp, {
            "K": self.K.tolist(), "R": self.r, "FR": self.friction_params.as_array().tolist(),
            "FMODEL": FRICTION_CODES[self.friction], "VEPS": self.v_eps,
            "PROF": (pr.l_start, pr.l_end, pr.t_start, pr.duration),
            "UMAX": np.inf if self.i_max is None else self.i_max,
            "CURBW": 0.0 if self.current_bandwidth is None else self.current_bandwidth,
            "TS": 0.0 if self.sample_time is None else self.sample_time,
            "NOISE": self.noise_std, "QUANT": self.quantization, "SEED": float(self.noise_seed),
            "DOB": 0.0 if self.dob_bandwidth is None else self.dob_bandwidth,
            "FFC": 0.0 if self.coulomb_ff_level is None else self.coulomb_ff_level,
            "PLANT": 1.0 if self.plant == "nonlinear" else 0.0,
            "PAR": (params.m_j, params.m_p, params.k_t, params.g), "XLIM": x_limit,
            "GLIM": gamma_limit})
        if self.mrac is not None:
            put(sp, "MRAC", 1.0)
            put(sp, "GS", self.mrac.gamma_s)
            put(sp, "SIG", self.mrac.sigma)
            put(sp, "AM", self.mrac.A_terms)
            put(sp, "PB", self.mrac.PB_terms)
        if self.schedule is not None:
            tab = self.schedule.K_table
            sp = np.concatenate([sp, np.zeros(N_PAR_SCHED - N_PAR)])
            put(sp, "SCHED", 1.0)
            put(sp, "SCH_L", (self.schedule.l_start, (self.schedule.l_end
                                                      - self.schedule.l_start) / (len(tab) - 1),
                              len(tab)))
            put(sp, "KTAB", tab, prefix=True)
            if self.mrac is not None:
                put(sp, "BS", self.mrac.B_terms)
                put(sp, "PBTAB", self.mrac.PB_table, prefix=True)
        return sp

    def initial_state(self, params=None):
        """Kernel state at t = 0: ``[x~ | x_m = x~ | W_hat = 0 | i = 0 | eta]``.

        The continuous observer starts at ``d^(0) = 0``: ``eta(0) = -omega M xi'(0)``, which
        needs ``params`` (CraneParameters) when ``xi'(0) != 0``.
        """
        s = np.zeros(N_STATE)
        if self.x0 is not None:
            s[:5] = self.x0
            s[5:10] = self.x0
        if self.dob_bandwidth is not None and self.sample_time is None and s[2] != 0.0:
            if params is None:
                raise ValueError("initial_state needs params: the observer's state depends on "
                                 "the trolley mass when xi'(0) != 0")
            s[I_OBSERVER] = -self.dob_bandwidth * params.trolley_mass * s[2]
        return s

    def describe(self):
        """Plain dict for JSON results."""
        return {"K": self.K, "r": self.r, "plant": self.plant, "friction": self.friction,
                "friction_params": self.friction_params.as_dict(),
                "profile": self.profile.as_dict(), "mrac": self.mrac is not None,
                "gamma_s": None if self.mrac is None else self.mrac.gamma_s,
                "sigma": None if self.mrac is None else self.mrac.sigma,
                "error_model": None if self.mrac is None else self.mrac.error_model,
                "i_max": self.i_max, "current_bandwidth": self.current_bandwidth,
                "sample_time": self.sample_time, "noise_std": list(self.noise_std),
                "quantization": list(self.quantization), "noise_seed": self.noise_seed,
                "dob_bandwidth": self.dob_bandwidth, "coulomb_ff_level": self.coulomb_ff_level,
                "schedule": None if self.schedule is None else self.schedule.as_dict()}
