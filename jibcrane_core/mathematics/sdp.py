"""LMI programs: one numpy builder, one Clarabel call, one solve policy, numpy certification.

Every LMI problem of the package (Theorem 1, the scheduled designs, eq. (15), Theorem 2, the
plant fit's syntheses) is solved by :func:`solve_certified`: it builds the program, solves it
with Clarabel, re-evaluates every LMI at the returned point with numpy
(:func:`jibcrane_core.mathematics.certify.certify_lmis`) and retries by the steps of
:data:`SOLVE_POLICY`. A point is handed on only when numpy certifies it; "infeasible" is
said only by a problem that checks a dual certificate with numpy (Theorem 1's
stabilisation test).

Front-end
---------
The programs are assembled as numpy arrays (:class:`Program`: an affine matrix expression is
an array ``(p, q, 1 + n)`` of its constant and the coefficient of each scalar variable) and
handed to Clarabel directly. Measured on this machine (2 shared cores, what one papermill
point pays; ``python tests/benchmarks/bench_lmi.py --frontend``): importing the builder +
Clarabel costs 0.04 s in a fresh process, importing cvxpy 2.5 s (numpy and scipy already
loaded; medians of 3). Theorem 1 at the default plant (8 vertices, one solve in the balanced
coordinates): builder 0.002 s assembly + 0.10 s solve; cvxpy (the literal 15x15 program)
0.25 s canonicalisation + 0.32 s solve. Theorem 2 (default plant, 8 vertices, 9x9): builder
0.001 s + 0.13 s, cvxpy 0.13 s + 0.10 s (medians of 5). A chapter point that solves both
pays ~0.27 s with the builder and ~3.3 s with cvxpy, dominated by cvxpy's import; and the
builder hands the certification the solver's own expressions without a second modelling
layer. So the builder is the one front-end; cvxpy stays in the tests as the oracle of the
literal formulation (``tests/literal_theorem1.py``).

The solve policy
----------------
:data:`SOLVE_POLICY` is one table of named steps, three rounds of three: each round starts
in the problem's first coordinates and re-coordinates twice from its last point; the
rounds differ by Clarabel's tolerances (:data:`TOLERANCE_STEPS`: the problem's own, then
the feasibility tolerance a decade tighter, then the gap tolerance a decade looser). The
first ``optimal`` point numpy certifies is accepted. A point whose solver status is
``optimal_inaccurate`` is kept as a candidate while the policy continues, looking for an
``optimal`` one; when none comes, the first candidate numpy certifies is returned, recorded
in :attr:`SolveInfo.inaccurate_certified` (a valid certified answer: the certificate, not
the solver's status, decides). A certified ``optimal`` point the problem calls incomplete
(a failed tie-break step) ends its round and is preferred to the candidates. Only a policy without any certified point raises
:class:`jibcrane_core.mathematics.certify.LMISolverError`.

Example: a generic LMI program (eq. (15): ``A_i^T P + P A_i <= -Q`` for every ``A_i``,
``min trace P``)::

    prog = Program()
    prog.add_var("P", (n, n), symmetric=True)
    P = prog.expr("P")
    for i, A in enumerate(A_list):
        prog.psd(f"eq15[{i}]", prog.const(-Q) - he(mul(A.T, P)))
    values, info = solve_program(prog, prog.trace("P"), settings={"tol_feas": 3e-7})
    P_value = values["P"]          # certified: every block > 0 re-checked with numpy

``prog.psd(name, E, shift)`` imposes ``E(x) >= shift I``; equalities are ``prog.eq``, linear
inequalities ``prog.nonneg``. By default every ``psd`` block is re-checked at the returned
point as posed (:func:`constraint_margins`); ``certify=fn(values) -> margins`` (built on
:func:`jibcrane_core.mathematics.certify.certify_lmis`) certifies the strict LMIs the
program stands for instead (eq. (15), Theorem 2). ``info`` (:class:`SolveInfo`, the one
record of every solve) says what was tried. Settings and margins: :mod:`.config`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import clarabel
import numpy as np
import scipy.sparse as sp

from .certify import LMICertificationError, LMISolverError
from .config import CLARABEL_SETTINGS, PAPER_REL_TOL, TOLERANCE_STEPS

__all__ = ["CLARABEL_SETTINGS", "TOLERANCE_STEPS", "SolveStep", "SOLVE_POLICY", "PAPER_REL_TOL",
           "Program", "mul", "he", "svec_index", "clarabel_solve", "step_settings",
           "constraint_margins", "LMIProblem",
           "Certified", "SolveInfo", "solve_certified", "solve_program"]



@dataclass(frozen=True)
class SolveStep:
    """One step of :data:`SOLVE_POLICY`.

    ``coordinates``: ``"initial"`` (the problem's first coordinates; starts a round) or
    ``"previous point"`` (re-coordinated from the last point of the round; skipped by a
    problem that has no coordinates). ``accept_pilot``: accept a certified point found in
    coordinates the problem calls a pilot (not yet balanced by a solution of its own).
    """

    name: str
    tolerances: str
    coordinates: str
    accept_pilot: bool = False


#: The one retry policy of every LMI solve of the package (see the module notes).
SOLVE_POLICY = tuple(
    SolveStep(f"{tol}: {what}", tol, coords, accept)
    for tol in ("default", "tight feasibility", "looser")
    for what, coords, accept in (("first", "initial", False),
                                 ("re-coordinated", "previous point", False),
                                 ("re-coordinated again", "previous point", True)))


# --------------------------------------------------------------------------------------
# The builder
# --------------------------------------------------------------------------------------
class Program:
    """Variables, PSD/linear/equality constraints of one cone program for Clarabel.

    An expression is an array ``(p, q, 1 + n)``: constant, then the coefficient of each of
    the ``n`` scalar variables (declare every variable before building expressions).
    """

    def __init__(self):
        self.n, self.vars, self.rows = 0, {}, []

    def add_var(self, name, shape, symmetric=False):
        """Declare a ``(p, q)`` matrix variable (its lower triangle when ``symmetric``)."""
        p, q = shape
        idx = [(i, j) for j in range(q) for i in range(j + 1 if symmetric else p)]
        self.vars[name] = (shape, symmetric, self.n, idx)
        self.n += len(idx)

    def expr(self, name):
        """The variable as an expression (after every ``add_var``)."""
        (p, q), sym, off, idx = self.vars[name]
        E = np.zeros((p, q, 1 + self.n))
        for k, (i, j) in enumerate(idx):
            E[i, j, 1 + off + k] = 1.0
            if sym:
                E[j, i, 1 + off + k] = 1.0
        return E

    def const(self, M):
        """A constant matrix as an expression."""
        M = np.atleast_2d(np.asarray(M, dtype=float))
        E = np.zeros(M.shape + (1 + self.n,))
        E[..., 0] = M
        return E

    def trace(self, name, W=None):
        """``trace(W V)`` of the square variable ``V`` as an objective row ``(1 + n,)``."""
        E = self.expr(name)
        W = np.eye(E.shape[0]) if W is None else np.asarray(W, dtype=float)
        return np.einsum("ij,jin->n", W, E)

    def psd(self, name, E, shift=0.0):
        """``E(x) - shift I >= 0`` (``E`` symmetric)."""
        self.rows.append(("psd", name, E, shift))

    def nonneg(self, name, e):
        """``e(x) >= 0`` for a vector expression ``e`` of shape ``(k, 1 + n)``."""
        self.rows.append(("nn", name, np.atleast_2d(e), 0.0))

    def eq(self, name, e):
        """``e(x) = 0`` for a vector expression ``e`` of shape ``(k, 1 + n)``."""
        self.rows.append(("zero", name, np.atleast_2d(e), 0.0))

    def psd_blocks(self):
        """``{name: (expression, shift)}`` of every PSD constraint."""
        return {name: (E, shift) for kind, name, E, shift in self.rows if kind == "psd"}

    def data(self, objective):
        """Clarabel ``(A, b, c, cones)`` for ``min objective . [1, x]``."""
        A_parts, b_parts, cones = [], [], []
        for kind, _, E, shift in self.rows:
            if kind == "psd":
                m = E.shape[0]
                iu, ju = svec_index(m)
                w = np.where(iu == ju, 1.0, np.sqrt(2.0))
                V = E[iu, ju, :] * w[:, None]
                V[:, 0] -= shift * (iu == ju)
                cones.append(clarabel.PSDTriangleConeT(m))
            elif kind == "zero":
                V = E
                cones.append(clarabel.ZeroConeT(V.shape[0]))
            else:
                V = E
                cones.append(clarabel.NonnegativeConeT(V.shape[0]))
            b_parts.append(V[:, 0])
            A_parts.append(-V[:, 1:])
        return np.vstack(A_parts), np.concatenate(b_parts), np.asarray(objective[1:]), cones

    def value(self, name, x):
        """The variable ``name`` at the solver's point ``x``."""
        (p, q), sym, off, idx = self.vars[name]
        M = np.zeros((p, q))
        for k, (i, j) in enumerate(idx):
            M[i, j] = x[off + k]
            if sym:
                M[j, i] = x[off + k]
        return M

    def values(self, x):
        """Every variable at ``x``, ``{name: matrix}``."""
        return {name: self.value(name, x) for name in self.vars}

    def evaluate(self, E, x):
        """An expression at ``x``."""
        return E[..., 0] + E[..., 1:] @ x


def svec_index(m):
    """Row/column of each entry of Clarabel's svec: upper triangle, column by column."""
    ju, iu = np.tril_indices(m)
    return iu, ju


def mul(M, E):
    """``M E`` for a constant matrix ``M`` and an expression ``E``."""
    return np.einsum("ij,jkn->ikn", M, E)


def he(E):
    """``He[E] = E + E^T`` of an expression."""
    return E + E.transpose(1, 0, 2)


_STATUS = {"Solved": "optimal", "AlmostSolved": "optimal_inaccurate",
           "PrimalInfeasible": "infeasible", "AlmostPrimalInfeasible": "infeasible_inaccurate",
           "DualInfeasible": "unbounded", "AlmostDualInfeasible": "unbounded_inaccurate",
           "MaxIterations": "user_limit", "MaxTime": "user_limit"}


def clarabel_solve(prog, objective, settings):
    """One Clarabel call, no certification; returns ``(status, x, z, iterations, seconds)``.

    The building block of :func:`solve_certified` (and of a dual-certificate test, whose
    multipliers ``z`` it returns); ``x`` is ``None`` after a solver exception.
    """
    A, b, c, cones = prog.data(objective)
    opts = clarabel.DefaultSettings()
    opts.verbose = False
    for key, value in settings.items():
        try:
            setattr(opts, key, value)
        except (AttributeError, TypeError) as exc:
            raise ValueError(f"unknown or ill-typed Clarabel setting {key!r}") from exc
    t0 = time.perf_counter()
    try:
        solver = clarabel.DefaultSolver(sp.csc_matrix((prog.n, prog.n)), c,
                                        sp.csc_matrix(A), b, cones, opts)
        sol = solver.solve()
    except Exception as exc:  # noqa: BLE001 - any solver exception means "no point"
        return f"solver_error ({exc})", None, None, None, time.perf_counter() - t0
    status = _STATUS.get(str(sol.status), "solver_error")
    return (status, np.asarray(sol.x, float), np.asarray(sol.z, float), int(sol.iterations),
            time.perf_counter() - t0)


def step_settings(settings, step):
    """The problem's Clarabel ``settings`` with the tolerance factors of ``step``."""
    gap, feas = TOLERANCE_STEPS[step.tolerances] if isinstance(step, SolveStep) else \
        TOLERANCE_STEPS[step]
    out = dict(settings)
    for key, f in (("tol_gap_abs", gap), ("tol_gap_rel", gap), ("tol_feas", feas)):
        out[key] = out[key] * f
    return out


# --------------------------------------------------------------------------------------
# The solve policy
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Certified:
    """What a problem's ``certify`` returns: the point, its margins and whether it is final.

    ``complete=False``: certified, but something the caller asked for is missing (e.g. a
    tie-break step that failed); the point is kept as a fallback and the round ends.
    ``extra`` goes to :attr:`SolveInfo.extra`, ``record`` into the attempt's record.
    """

    point: object
    margins: dict
    complete: bool = True
    extra: dict = field(default_factory=dict)
    record: dict = field(default_factory=dict)


class LMIProblem:
    """What :func:`solve_certified` needs from an LMI problem (subclass and override).

    ``settings`` are the Clarabel settings of the first step (the tolerance factors of each
    step apply to them); ``tight_first`` makes the very first step ``"tight"``.
    """

    settings = CLARABEL_SETTINGS
    tight_first = False
    context = "LMI"
    has_coordinates = False

    def initial(self):
        """First coordinates (opaque to the policy)."""
        return None

    def build(self, coordinates):
        """``(program, objective, aux)`` in ``coordinates``."""
        raise NotImplementedError

    def record(self, aux):
        """Entries added to the record of each attempt (e.g. the problem's grid)."""
        return {}

    def second_stage(self, program, x, aux, coordinates):
        """Objective of an optional second (tie-break) solve on ``program``, or ``None``.

        May add constraints to ``program`` (e.g. a cap on the first objective).
        """
        return None

    def certify(self, program, x, status, settings, aux, refined):
        """Check the point with numpy: return :class:`Certified` or raise
        :class:`LMICertificationError`."""
        raise NotImplementedError

    def is_pilot(self, coordinates):
        """Whether a certified point in ``coordinates`` only serves to re-coordinate."""
        return False

    def recoordinate(self, program, x, coordinates, certified, settings):
        """``(new coordinates or None, record)`` from the last point of a round.

        ``x`` is the solver's last point (``None`` if it returned none), ``certified`` its
        :class:`Certified` (or ``None``), ``settings`` those of the coming step.
        """
        return None, {}


class _FixedProgram(LMIProblem):
    """A built program with one objective: every PSD block certified at the point."""

    def __init__(self, program, objective, settings, certify, context):
        self.program, self.objective, self.certify_fn = program, objective, certify
        self.settings = {**CLARABEL_SETTINGS, **(settings or {})}
        self.context = context

    def build(self, coordinates):
        return self.program, self.objective, None

    def certify(self, program, x, status, settings, aux, refined):
        values = program.values(x)
        if self.certify_fn is None:
            return Certified(values, constraint_margins(program, x, settings, status,
                                                        self.context))
        out = self.certify_fn(values)
        return out if isinstance(out, Certified) else Certified(values, dict(out))


def constraint_margins(program, x, settings, status="optimal", context="LMI"):
    """Check every PSD constraint ``E(x) >= shift I`` of ``program`` at ``x`` with numpy.

    A block passes when ``lambda_min(E(x) - shift I) >= -10 tol_feas (1 + ||E(x)||)``: the
    constraints as posed, to ten times the solver's feasibility tolerance. (A strict LMI
    whose posed form is tight at the optimum, e.g. ``A^T P + P A <= -Q`` for ``< 0``, is
    certified by the caller's ``certify`` on the strict form.)

    Returns
    -------
    dict[str, float]
        ``lambda_min(E(x) - shift I)`` per block.

    Raises
    ------
    LMICertificationError
    """
    margins, failed = {}, []
    for name, (E, shift) in program.psd_blocks().items():
        M = program.evaluate(E, x)
        M = 0.5 * (M + M.T)
        eig = np.linalg.eigvalsh(M)
        margins[name] = float(eig[0] - shift)
        need = -10.0 * settings["tol_feas"] * (1.0 + float(np.abs(eig).max()))
        if not margins[name] >= need:
            failed.append(f"{name}: {margins[name]:.3e} < {need:.1e}")
    if failed:
        raise LMICertificationError(status, margins, f"{context}: constraint check failed: "
                                    + "; ".join(failed))
    return margins


@dataclass(frozen=True)
class SolveInfo:
    """How an LMI solve obtained its point and how well numpy certifies it.

    The one info record of every synthesis of the package (Theorem 1, the scheduled
    designs, eq. (15), Theorem 2), built by :func:`solve_certified`. ``attempts``: one
    record per step tried (step name, coordinates, settings, status, iterations, times,
    certification outcome). ``status``, ``step``, ``settings``, ``iterations`` and the
    times ``setup_time_s``, ``solve_time_s``, ``certify_time_s`` are those of the accepted
    step, ``time_s`` the whole policy's; ``margins`` the certified margins (positive =
    satisfied) and ``worst_margin`` their minimum; ``inaccurate_certified`` when the
    accepted status was ``"optimal_inaccurate"`` but numpy certified the point; ``note``
    says why a fallback was accepted (empty otherwise).

    ``extra`` holds what a problem adds (Theorem 1: ``scaled_margins``, ``worst_block``,
    ...; eq. (15): ``normalisation``, ...; Theorem 2: ``relative_margin``, ...); its entries
    read like the fields, as attributes or keys: ``info.normalisation``,
    ``info["normalisation"]``, ``info["status"]``. :meth:`update` adds entries.
    """

    solver: str
    settings: dict
    status: str
    step: str
    iterations: int | None
    margins: dict
    attempts: list
    time_s: float
    setup_time_s: float = 0.0
    solve_time_s: float = 0.0
    certify_time_s: float = 0.0
    worst_margin: float = float("nan")
    inaccurate_certified: bool = False
    complete: bool = True
    note: str = ""
    extra: dict = field(default_factory=dict)

    def __getattr__(self, name):
        # only called when ``name`` is not a field: the entries a problem added
        extra = self.__dict__.get("extra", {})
        if name in extra:
            return extra[name]
        raise AttributeError(f"{type(self).__name__} has no field or entry {name!r}")

    def __getitem__(self, key):
        return getattr(self, key) if key in self.__dataclass_fields__ else self.extra[key]

    def __contains__(self, key):
        return key in self.__dataclass_fields__ or key in self.extra

    def get(self, key, default=None):
        """``self[key]``, or ``default`` when there is no such field or entry."""
        return self[key] if key in self else default

    def update(self, **entries):
        """Add (or replace) entries of :attr:`extra`."""
        self.extra.update(entries)


def _attempt(problem, step, coords, settings_k):
    """One step of the policy: build, solve, tie-break; ``(record, program, x, aux, refined)``."""
    t0 = time.perf_counter()
    prog, obj, aux = problem.build(coords)
    t_setup = time.perf_counter() - t0
    status, x, _, iters, t_solve = clarabel_solve(prog, obj, settings_k)
    rec = {"step": step.name, "coordinates": getattr(coords, "source", coords),
           "settings": dict(settings_k), "status": status, "iterations": iters,
           "time_s": t_setup + t_solve, "setup_time_s": t_setup, "solve_time_s": t_solve,
           **problem.record(aux)}
    refined = False
    if status == "optimal":
        obj2 = problem.second_stage(prog, x, aux, coords)
        if obj2 is not None:
            s2, x2, _, it2, t2 = clarabel_solve(prog, obj2, settings_k)
            rec.update(refine_status=s2, time_s=rec["time_s"] + t2)
            if s2 == "optimal":
                x, refined, rec["iterations"] = x2, True, iters + it2
    return rec, prog, x, aux, refined


def _certified(problem, rec, prog, x, settings_k, aux, refined):
    """``problem.certify`` at ``x``, recorded in ``rec``; ``None`` when numpy refuses it."""
    t1 = time.perf_counter()
    try:
        cert = problem.certify(prog, x, rec["status"], settings_k, aux, refined)
    except LMICertificationError as exc:
        rec.update(status=f"{rec['status']} but not certified: {exc}", margins=exc.margins)
        return None
    rec.update(certify_s=time.perf_counter() - t1,
               margins_min=float(min(cert.margins.values())), refined=refined, **cert.record)
    return cert


def _not_solved(context, attempts):
    """The :class:`LMISolverError` of a policy without a certified point."""
    last = attempts[-1] if attempts else {"status": "no attempt"}
    tried = "; ".join(f"{a['step']} [{a['coordinates']}]: {str(a['status'])[:120]}"
                      + (f" (stabilisation test: {a['stabilisation_test']})"
                         if "stabilisation_test" in a else "") for a in attempts)
    return LMISolverError(
        str(last["status"]).split(" ")[0], last.get("margins", {}),
        f"{context} not solved: {len(attempts)} attempt(s), last status "
        f"{str(last['status'])[:200]!r}; no point is handed on and no infeasibility "
        f"is claimed. Attempts: {tried}", attempts)


def _run_policy(problem, policy, attempts):
    """The steps of ``policy`` (module notes); ``(accepted, fallback, candidates)``.

    ``accepted``/``fallback``: ``(step, settings, record, Certified)`` of the first complete
    certified ``optimal`` point and of the first incomplete one; ``candidates``: the
    ``optimal_inaccurate`` points, ``(step, settings, record, program, x, aux)``.
    """
    fallback, candidates = None, []
    coords, last, round_open, first = None, None, False, True
    for step in policy:
        settings_k = step_settings(problem.settings, "tight" if first and problem.tight_first
                                   else step.tolerances)
        if step.coordinates == "initial":
            coords, round_open = problem.initial(), True
        elif not (problem.has_coordinates and round_open):
            continue
        else:
            prog_l, x_l, cert_l = last
            coords, rec_c = problem.recoordinate(prog_l, x_l, coords, cert_l, settings_k)
            attempts[-1].update(rec_c)
            if coords is None:
                round_open = False
                continue
        first = False
        rec, prog, x, aux, refined = _attempt(problem, step, coords, settings_k)
        attempts.append(rec)
        last = (prog, None if rec["status"] not in ("optimal", "optimal_inaccurate") else x,
                None)
        counts = not (problem.is_pilot(coords) and not step.accept_pilot)
        if rec["status"] == "optimal_inaccurate" and counts:
            # a candidate, certified only when no step ends "optimal"
            candidates.append((step, settings_k, rec, prog, x, aux))
            rec["kept_as_candidate"] = True
        if rec["status"] != "optimal":
            continue
        cert = _certified(problem, rec, prog, x, settings_k, aux, refined)
        if cert is None:
            continue
        last = (prog, x, cert)
        if not counts:
            continue
        if cert.complete:
            return (step, settings_k, rec, cert), fallback, candidates
        rec["kept_as_fallback"] = True
        fallback = fallback or (step, settings_k, rec, cert)
        round_open = False  # a certified point: re-coordinating from it repeats it
    return None, fallback, candidates


def solve_program(program, objective, *, settings=None, certify=None, context="LMI",
                  policy=SOLVE_POLICY):
    """:func:`solve_certified` of a built :class:`Program` and its objective row ``(1 + n,)``.

    ``settings``: Clarabel settings over :data:`CLARABEL_SETTINGS`; ``certify(values)``
    returns the margins or a :class:`Certified` (raise :class:`LMICertificationError` to
    refuse; default: every PSD block as posed, :func:`constraint_margins`). Returns
    ``({name: value}, SolveInfo)``.
    """
    return solve_certified(_FixedProgram(program, np.asarray(objective, float), settings,
                                         certify, context), policy)


def solve_certified(problem, policy=SOLVE_POLICY):
    """Build, solve with Clarabel, certify with numpy and retry by ``policy``.

    Parameters
    ----------
    problem : LMIProblem
        Its program, coordinates and certification (a built :class:`Program`:
        :func:`solve_program`).
    policy : tuple of SolveStep
        Default :data:`SOLVE_POLICY`.

    Returns
    -------
    point
        The certified point.
    SolveInfo

    Raises
    ------
    LMISolverError
        No step gave a certified point (every attempt is in ``attempts``); nothing is
        claimed about feasibility.
    LMIInfeasibleError
        Raised by a problem's own numpy-checked dual certificate.
    """
    t_start, attempts = time.perf_counter(), []
    accepted, fallback, candidates = _run_policy(problem, policy, attempts)
    note = ""
    if accepted is None and fallback is not None:
        accepted = fallback
        note = (f"accepted the point of step {fallback[0].name!r}: numpy certifies it; the "
                "requested second stage failed")
    for step, settings_k, rec, prog, x, aux in candidates if accepted is None else ():
        cert = _certified(problem, rec, prog, x, settings_k, aux, False)
        if cert is not None:
            accepted = (step, settings_k, rec, cert)
            note = (f"accepted the 'optimal_inaccurate' point of step {step.name!r}: numpy "
                    "certifies it (no step ended 'optimal')")
            break
    if accepted is None:
        raise _not_solved(problem.context, attempts)
    step, settings_k, rec, cert = accepted
    status = rec["status"]
    return cert.point, SolveInfo(
        solver="CLARABEL", settings=dict(settings_k), status=status, step=step.name,
        iterations=rec["iterations"], margins=cert.margins, attempts=attempts,
        time_s=time.perf_counter() - t_start, setup_time_s=rec["setup_time_s"],
        solve_time_s=rec["solve_time_s"], certify_time_s=rec["certify_s"],
        worst_margin=float(min(cert.margins.values())),
        inaccurate_certified=status == "optimal_inaccurate", complete=cert.complete,
        note=note, extra=dict(cert.extra, refined=rec["refined"]))
