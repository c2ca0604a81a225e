"""Relative error of Theorem 1's gain for a candidate plant against eq. (32).

The paper prints the robust LQ gain ``K`` of eq. (32) (Theorem 1 with the weights of
eq. (31) over the box of eq. (29)) but not the plant it was computed for. The plant fit
(:mod:`jibcrane_core.mathematics.plant_fit`) minimises the relative gain error

.. math::

    r_i(p) = w_i \\, \\frac{K_i(p) - K_i^{paper}}{|K_i^{paper}|}, \\qquad
    p = (\\log m_j, \\log m_p, \\log k_t),

where ``K(p)`` is :func:`jibcrane_core.mathematics.theorem1.robust_lq_gain` (8 vertices) for the
plant ``p``; :class:`GainFitObjective` evaluates it. Every evaluation is a full certified
synthesis; a solve that cannot be certified (``LMICertificationError``) is charged a finite
penalty, never propagated, and counted.

Conventions
-----------
* ``K`` in the package convention ``u = -K x~``, ``x~ = [xi, gamma, xi', gamma', z]``,
  ``z' = r - y``; the paper's eq. (32) is read in the same convention
  (:data:`jibcrane_core.mathematics.printed.PAPER_K`).
* ``m_j > m_p`` (``m_j`` is trolley + load) is enforced: a sample that breaks it is
  rejected without a solve and charged the penalty.
* A :class:`GainConvention` tests readings of the paper's numbers other than SI units
  (angles in degrees, ``gamma`` of opposite sign, eq. (31) listing ``Q^{1/2}``): the paper
  state is ``x_p = S x`` with ``S`` diagonal, so the design in SI uses
  ``Q_SI = S Q S`` and the gain in the paper's units is ``K_p = K_SI S^-1``. The LMI
  constraints transform exactly; the trace objective of (7) is evaluated in SI
  coordinates (``robust_lq_gain`` has no objective weighting), so for the robust problem
  this is an approximation of a design done in the other units.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .certify import LMICertificationError
from .lq import validate_weights
from .config import TIEBREAK_REFINE_REL
from .theorem1 import robust_lq_gain
from .printed import PAPER_K, PAPER_Q_DIAG
from .model import CraneParameters, UncertaintyBox
from .checks import check_count, check_nonnegative, check_positive, check_vector

__all__ = [
    "GAIN_NAMES",
    "PARAM_NAMES",
    "FAILURE_RESIDUAL",
    "FIT_REFINE_REL",
    "GainConvention",
    "CONVENTIONS",
    "relative_gain_error",
    "EvaluationBudgetExhausted",
    "GainFitObjective",
    "synthesis_key",
]

GAIN_NAMES = ("K_xi", "K_gamma", "K_xi_dot", "K_gamma_dot", "K_I")
PARAM_NAMES = ("m_j", "m_p", "k_t")
#: Relative error charged to every gain when no certified K exists (1000 %).
FAILURE_RESIDUAL = 10.0
#: Tie-break slack passed to ``robust_lq_gain`` during the fit (``robust_lq_gain`` itself
#: has the tie-break off). Theorem 1's optimum is flat in ``K``; the tie-break point moves
#: by ~0.2 % across the plants (measured at the default plant), which keeps the fit's
#: finite differences smooth. A solve whose tie-break step fails is retried by the solve
#: policy (``retry_unrefined``) and only then accepted unrefined (``refined: False``).
FIT_REFINE_REL = TIEBREAK_REFINE_REL


# --------------------------------------------------------------------------------------
# Conventions under which the paper's numbers might be expressed
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class GainConvention:
    """A reading of eqs. (31)-(32): units/sign of the paper's states and the meaning of Q.

    The paper's state is ``x_p = S x_SI`` with ``S = diag(p, a, p, a, p, p, a)`` over
    ``[xi, gamma, xi', gamma', z, xi'', gamma'']`` (``p`` = ``position_scale``, ``a`` =
    ``angle_scale``; ``a = -1`` flips the sign of ``gamma``). If ``q_is_sqrt`` the
    numbers of eq. (31) are the diagonal of ``Q^{1/2}``.
    """

    name: str = "SI"
    position_scale: float = 1.0
    angle_scale: float = 1.0
    q_is_sqrt: bool = False

    def __post_init__(self):
        for attr in ("position_scale", "angle_scale"):
            v = float(getattr(self, attr))
            if not math.isfinite(v) or v == 0.0:
                raise ValueError(f"{attr} must be finite and non-zero, got {v!r}")

    @property
    def state_scale(self):
        """Diagonal of ``S`` over the 7 descriptor states."""
        p, a = float(self.position_scale), float(self.angle_scale)
        return np.array([p, a, p, a, p, p, a])

    def design_q_diag(self, Q_diag):
        """``Q`` in SI coordinates for the paper's ``Q_diag``: ``S Q S`` (``Q = Q_diag^2``
        if ``q_is_sqrt``)."""
        q = check_vector("Q_diag", Q_diag, 7, nonnegative=True)
        q = q**2 if self.q_is_sqrt else q
        return q * self.state_scale**2

    def to_paper_units(self, K_si):
        """Gain in the paper's units: ``K_p = K_SI S^-1`` (first 5 states)."""
        return np.asarray(K_si, dtype=float) / self.state_scale[:5]

    def as_dict(self):
        return {"name": self.name, "position_scale": float(self.position_scale),
                "angle_scale": float(self.angle_scale), "q_is_sqrt": bool(self.q_is_sqrt)}



#: The readings tested in notebook 07 (a few well-motivated ones, not a search).
CONVENTIONS = {
    "SI": GainConvention("SI"),
    "Q_is_sqrt": GainConvention("Q_is_sqrt", q_is_sqrt=True),
    "gamma_in_degrees": GainConvention("gamma_in_degrees", angle_scale=180.0 / math.pi),
    "gamma_sign_flipped": GainConvention("gamma_sign_flipped", angle_scale=-1.0),
}


def _convention(convention):
    if isinstance(convention, GainConvention):
        return convention
    if isinstance(convention, str) and convention in CONVENTIONS:
        return CONVENTIONS[convention]
    raise ValueError(f"convention must be a GainConvention or one of {sorted(CONVENTIONS)}, "
                     f"got {convention!r}")


def relative_gain_error(K, K_target=PAPER_K):
    """Per-gain relative error ``(K_i - K*_i) / |K*_i|`` (eq. (32) as ``K*`` by default)."""
    K = check_vector("K", K, 5)
    K_target = check_vector("K_target", K_target, 5)
    if np.any(K_target == 0):
        raise ValueError("K_target must have no zero entry (relative errors are used)")
    return (K - K_target) / np.abs(K_target)


# --------------------------------------------------------------------------------------
# The objective
# --------------------------------------------------------------------------------------
def synthesis_key(params, Q_design, R, box, refine_rel, require_refined=False):
    """Key of one synthesis in a ``shared_cache`` of :class:`GainFitObjective`.

    ``params`` is ``(m_j, m_p, k_t)``, ``Q_design`` the SI weights, ``box`` the
    :class:`UncertaintyBox`; with ``refine_rel`` and ``require_refined`` these fix the
    solve, so a cache filled from a recorded search (chapter 7's replay) finds its solves.
    """
    return (tuple(float(v) for v in params), tuple(float(q) for q in Q_design), float(R), box,
            float(refine_rel), bool(require_refined))


class EvaluationBudgetExhausted(Exception):
    """Raised by :meth:`GainFitObjective.gains` when ``max_evaluations`` syntheses are used up."""


class GainFitObjective:
    """Relative gain residuals of Theorem 1's ``K`` for a plant, robust to solver failures.

    Call :meth:`residuals` with search coordinates ``z`` (natural logs of the free
    parameters among ``(m_j, m_p, k_t)``; ``m_j`` is left out when ``fixed_m_j`` is set).
    Every distinct plant is synthesised once (memoised); the history of all attempts, the
    number of syntheses, failures and rejected samples are kept.

    Parameters
    ----------
    K_target : 5 floats
        Gain to match (default eq. (32)), in the convention's units.
    box : UncertaintyBox
    Q_diag, R :
        Weights as printed (eq. (31)); the convention maps them to SI.
    convention : GainConvention or str
    fixed_m_j : float, optional
        Hold ``m_j`` at this value (legitimate because of the joint-scaling invariance).
    gain_weights : 5 floats >= 0, optional
        Weight of each relative residual (0 drops a gain from the fit).
    failure_residual : float
        Residual charged to each gain for a failed solve or a rejected sample.
    max_evaluations : int, optional
        Hard budget of syntheses; exceeding it stops the search (not an error).
    refine_rel : float
        Passed to ``robust_lq_gain`` (see :data:`FIT_REFINE_REL`).
    require_refined : bool
        Treat a certified solve whose tie-break step failed as a failure (for finite
        differences, where the step-1/tie-break jump of a few per cent would dominate).
    shared_cache : dict, optional
        Syntheses shared between objectives (keyed by plant, SI weights, box and
        settings), so that fits under readings with the same ``Q`` reuse each other's
        solves; a reused synthesis is not counted again.
    """

    def __init__(self, K_target=PAPER_K, box=None, Q_diag=PAPER_Q_DIAG, R=1.0, *,
                 convention="SI", fixed_m_j=None, gain_weights=None,
                 failure_residual=FAILURE_RESIDUAL,
                 max_evaluations=None, refine_rel=FIT_REFINE_REL, shared_cache=None,
                 require_refined=False):
        self.require_refined = bool(require_refined)
        self.K_target = check_vector("K_target", K_target, 5)
        if np.any(self.K_target == 0):
            raise ValueError("K_target must have no zero entry (relative errors are used)")
        self.box = UncertaintyBox() if box is None else box
        if not isinstance(self.box, UncertaintyBox):
            raise ValueError(f"box must be an UncertaintyBox, got {type(box).__name__}")
        q, self.R = validate_weights(Q_diag, R)
        self.Q_diag = tuple(float(v) for v in q)
        self.convention = _convention(convention)
        self.Q_design = tuple(float(v) for v in self.convention.design_q_diag(self.Q_diag))
        validate_weights(self.Q_design, self.R)
        self.fixed_m_j = None if fixed_m_j is None else check_positive("fixed_m_j", fixed_m_j)
        self.gain_weights = np.ones(5) if gain_weights is None else \
            check_vector("gain_weights", gain_weights, 5, nonnegative=True)
        if not np.any(self.gain_weights > 0):
            raise ValueError("gain_weights must have at least one positive entry")
        self.failure_residual = check_positive("failure_residual", failure_residual)
        self.refine_rel = check_nonnegative("refine_rel", refine_rel)
        self.max_evaluations = None if max_evaluations is None else \
            check_count("max_evaluations", max_evaluations)
        self.history = []
        self._memo = {}
        if shared_cache is not None and not isinstance(shared_cache, dict):
            raise ValueError("shared_cache must be a dict (or None)")
        self._shared = shared_cache
        self.n_syntheses = 0
        self.n_failures = 0
        self.n_rejected = 0
        self.n_unrefined = 0
        self.synthesis_time_s = 0.0

    @property
    def free_names(self):
        """Names of the searched parameters, in the order of ``z``."""
        return PARAM_NAMES[1:] if self.fixed_m_j is not None else PARAM_NAMES

    def plant_values(self, z):
        """``(m_j, m_p, k_t)`` for search coordinates ``z`` (natural logs)."""
        z = np.asarray(z, dtype=float).reshape(-1)
        if z.shape != (len(self.free_names),):
            raise ValueError(f"z must have {len(self.free_names)} entries "
                             f"({', '.join(self.free_names)}), got shape {z.shape}")
        v = np.exp(z)
        return (self.fixed_m_j, v[0], v[1]) if self.fixed_m_j is not None else tuple(v)

    def gains(self, m_j, m_p, k_t):
        """Theorem 1's ``K`` (paper units) for one plant, or ``None`` with the reason.

        Returns
        -------
        K : (5,) ndarray or None
        record : dict
            ``params``, ``K``, ``status`` (``"ok"``, ``"rejected"`` or the last
            certification status), ``solve_step`` (the accepted step of the solve policy),
            ``time_s``, ``worst_margin`` (positive = satisfied).
        """
        key = (float(m_j), float(m_p), float(k_t))
        if key in self._memo:
            return self._memo[key]
        rec = {"params": list(key), "K": None, "status": None, "solve_step": None,
               "time_s": 0.0, "worst_margin": None}
        try:
            params = CraneParameters(m_j=key[0], m_p=key[1], k_t=key[2])
        except ValueError as exc:  # m_j <= m_p: outside the physical set, no solve
            rec["status"] = "rejected"
            rec["message"] = str(exc)
            self.n_rejected += 1
            out = (None, rec)
            self._memo[key] = out
            self.history.append(rec)
            return out
        skey = synthesis_key(key, self.Q_design, self.R, self.box, self.refine_rel,
                             self.require_refined)
        if self._shared is not None and skey in self._shared:
            K_si, rec_si = self._shared[skey]
            rec = dict(rec_si, reused=True, time_s=0.0)
            K = None if K_si is None else self.convention.to_paper_units(K_si)
            rec["K"] = None if K is None else K.tolist()
            out = (K, rec)
            self._memo[key] = out
            self.history.append(rec)
            return out
        if self.max_evaluations is not None and self.n_syntheses >= self.max_evaluations:
            raise EvaluationBudgetExhausted
        t0 = time.perf_counter()
        K = None
        self.n_syntheses += 1
        try:
            res = robust_lq_gain(params, self.box, self.Q_design, self.R,
                                 refine_rel=self.refine_rel, retry_unrefined=self.refine_rel > 0)
        except LMICertificationError as exc:
            rec["status"], res = exc.status, None
        if res is not None:
            refined = bool(res.info.refined)
            K = self.convention.to_paper_units(res.K)
            rec.update(K=K.tolist(), status="ok", solve_step=res.info.step, refined=refined,
                       worst_margin=float(res.info.worst_margin), cost_bound=float(res.cost_bound))
            if self.refine_rel > 0 and not refined:
                self.n_unrefined += 1
                if self.require_refined:
                    K = None
                    rec.update(K=None, status="unrefined")
        rec["time_s"] = time.perf_counter() - t0
        self.synthesis_time_s += rec["time_s"]
        if K is None:
            self.n_failures += 1
        if self._shared is not None:
            self._shared[skey] = (None if K is None else np.asarray(res.K).copy(), dict(rec))
        out = (K, rec)
        self._memo[key] = out
        self.history.append(rec)
        return out

    def residuals(self, z):
        """Weighted relative gain errors for search coordinates ``z``; always finite."""
        K, _ = self.gains(*self.plant_values(z))
        if K is None:
            return np.full(5, self.failure_residual) * (self.gain_weights > 0)
        return self.gain_weights * (K - self.K_target) / np.abs(self.K_target)

    def cost(self, z):
        """``sum r_i^2`` (the least-squares objective)."""
        r = self.residuals(z)
        return float(r @ r)

