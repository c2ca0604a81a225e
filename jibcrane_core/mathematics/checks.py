"""Argument checks shared by every module of the package (and the notebooks' parameter rules).

Each check raises ``ValueError`` whose message starts with the parameter's name and
states the rule it broke, so that a bad argument is reported before any LMI is built or
any simulation is started. The rule of each notebook parameter is in
:mod:`jibcrane_core.book.parameters`.
"""

from __future__ import annotations

import ast
import math
import re
from numbers import Real

import numpy as np

__all__ = [
    "check_real",
    "check_positive",
    "check_nonnegative",
    "check_bounds",
    "check_vector",
    "check_square_matrices",
    "check_count",
    "check_reference_step",
    "check_flag",
    "check_choice",
    "GAIN_CHOICES",
    "ERROR_MODEL_CHOICES",
    "check_gain",
    "PLANT_CHOICES",
    "FRICTION_CHOICES",
    "SCHEDULE_CHOICES",
    "check_dob_bandwidth",
    "check_coulomb_ff_level",
    "list_from_text",
]


def check_real(name, value):
    """Return ``value`` as a finite float or raise ``ValueError`` naming ``name``."""
    if type(value) is float or type(value) is np.float64:  # the common case, checked first
        if not math.isfinite(value):
            raise ValueError(f"{name} must be finite, got {float(value)!r}")
        return float(value)
    if isinstance(value, bool) or not isinstance(value, (Real, np.floating, np.integer)):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return value


def check_positive(name, value):
    """Return ``value`` as a float after checking it is finite and > 0."""
    value = check_real(name, value)
    if value <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return value


def check_reference_step(name, value):
    """Return the step of the load position ``value``: finite and non-zero.

    A number is returned as a float; an array (one step per run of a batch) as a float
    array of its shape, every entry under the same rule.
    """
    if isinstance(value, np.ndarray):
        steps = value.astype(float)
        if not np.isfinite(steps).all():
            raise ValueError(f"{name} must be finite, got {value!r}")
        if not steps.all():
            raise ValueError(f"{name} must be non-zero (a step of the load position)")
        return steps
    value = check_real(name, value)
    if value == 0:
        raise ValueError(f"{name} must be non-zero (a step of the load position)")
    return value


def check_nonnegative(name, value):
    """Return ``value`` as a float after checking it is finite and >= 0."""
    value = check_real(name, value)
    if value < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return value


def check_bounds(name, pair, *, allow_degenerate=True, lower_min=None, strict_lower=False):
    """Return a ``(lower, upper)`` float pair after checking its rules.

    Parameters
    ----------
    name : str
        Parameter name used in the error message.
    pair : sequence of two reals
        ``(lower, upper)``.
    allow_degenerate : bool
        Whether ``lower == upper`` (a frozen parameter) is allowed.
    lower_min : float, optional
        The lower bound must be ``>= lower_min`` (``> lower_min`` if ``strict_lower``).
    """
    try:
        items = list(pair)
    except TypeError:
        raise ValueError(f"{name} must be a pair (lower, upper), got {pair!r}") from None
    if len(items) != 2:
        raise ValueError(f"{name} must be a pair (lower, upper), got {len(items)} values")
    lower = check_real(f"{name}[0]", items[0])
    upper = check_real(f"{name}[1]", items[1])
    if lower > upper:
        raise ValueError(f"{name} is reversed: lower {lower!r} > upper {upper!r}")
    if not allow_degenerate and lower == upper:
        raise ValueError(f"{name} must have lower < upper, got ({lower!r}, {upper!r})")
    if lower_min is not None:
        if strict_lower and lower <= lower_min:
            raise ValueError(f"{name} lower bound must be > {lower_min}, got {lower!r}")
        if not strict_lower and lower < lower_min:
            raise ValueError(f"{name} lower bound must be >= {lower_min}, got {lower!r}")
    return (lower, upper)


def check_flag(name, value):
    """Return ``value`` if it is a bool (papermill passes ``-p flag False`` as a bool)."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ValueError(f"{name} must be True or False, got {value!r}")


def check_count(name, value, minimum=0):
    """Return ``value`` as an int ``>= minimum`` (rejects bools and non-integral floats).

    One message for every way of breaking the rule: ``"n must be an integer >= 1, got -3"``
    (``"a non-negative integer"`` when ``minimum`` is 0).
    """
    rule = "a non-negative integer" if minimum == 0 else f"an integer >= {minimum}"
    if (isinstance(value, bool) or not isinstance(value, (Real, np.floating, np.integer))
            or not math.isfinite(value) or value != int(value) or value < minimum):
        raise ValueError(f"{name} must be {rule}, got {value!r}")
    return int(value)


def check_vector(name, values, length, *, nonnegative=False):
    """Return ``values`` as a float array of ``length`` finite entries."""
    if (type(values) is np.ndarray and values.dtype == np.float64 and values.shape == (length,)
            and np.isfinite(values).all() and (not nonnegative or (values >= 0.0).all())):
        return values.copy()  # what the entry-by-entry checks below return for it
    if isinstance(values, (str, bytes)):
        raise ValueError(f"{name} must be {length} numbers, got a string {values!r}")
    try:
        items = list(values)
    except TypeError:
        raise ValueError(f"{name} must be {length} numbers, got {values!r}") from None
    if len(items) != length:
        raise ValueError(f"{name} must have exactly {length} values, got {len(items)}")
    checker = check_nonnegative if nonnegative else check_real
    return np.array([checker(f"{name}[{i}]", v) for i, v in enumerate(items)], dtype=float)


def check_square_matrices(name, value):
    """One square matrix or a sequence of them, of one size and finite, as a ``(N, n, n)`` array."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be one or more square matrices of one size") from None
    arr = arr[None] if arr.ndim == 2 else arr
    if arr.ndim != 3 or arr.shape[0] == 0 or arr.shape[1] != arr.shape[2] or arr.shape[1] == 0:
        raise ValueError(f"{name} must be one or more square matrices of one size, got shape "
                         f"{np.shape(value)}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite")
    return arr


def check_choice(name, value, choices):
    """Return ``value`` if it is one of ``choices`` (strings), else raise ``ValueError``."""
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name} must be one of {tuple(choices)}, got {value!r}")
    return value


# Choices of the string parameters shared by several notebooks.
GAIN_CHOICES = ("synthesized", "paper")  # Theorem 1 solve, or eq. (32) as printed
# Tracking error of the adaptive law: eqs. (12)-(16) as printed (4 plant states, 4x4 P), or
# the exact error of the loop with integrator [x_m - x_s; z_m - z] (5 states, 5x5 P).
ERROR_MODEL_CHOICES = ("paper", "augmented")
PLANT_CHOICES = ("linear", "nonlinear")  # eq. (25), or the Lagrange equations
FRICTION_CHOICES = ("stick-slip", "paper", "tanh", "none")  # see jibcrane_core.mathematics.friction
#: The gain-scheduled designs of :mod:`jibcrane_core.mathematics.scheduled` (its ``SCHEDULES``).
SCHEDULE_CHOICES = ("common", "pdlf")


def check_gain(name, value):
    """Return a gain choice of :data:`GAIN_CHOICES` or an explicit ``K`` as 5 floats.

    An explicit gain is ``K = [K_x (4) | K_I]`` of ``u = -K x~``; it may arrive as a list or
    as its text (papermill's ``-p gain "[0.1, -0.2, 0.2, 0.2, -0.03]"``). Whether it
    stabilises a plant is checked where the plant is known
    (:func:`jibcrane_core.mathematics.reference.select_gain`).
    """
    if isinstance(value, str):
        if not value.strip().startswith("["):
            return check_choice(name, value, GAIN_CHOICES)
        value = list_from_text(name, value)
    if isinstance(value, (list, tuple, np.ndarray)):
        return check_vector(name, value, 5)
    raise ValueError(f"{name} must be one of {GAIN_CHOICES} or 5 numbers [K_1, ..., K_5], "
                     f"got {value!r}")


# A name in a list typed without quotes ("[common, pdlf]"): a word, "-" allowed (stick-slip).
_BARE_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_\-]*")


def _bare_names(text):
    """``"[common, pdlf]"`` (or ``"common, pdlf"``, ``"common"``) as names, else None."""
    inner = text[1:-1] if text.startswith("[") and text.endswith("]") else text
    items = [item.strip() for item in inner.split(",")] if inner.strip() else []
    if items and items[-1] == "":  # a trailing comma
        items.pop()
    names = []
    for item in items:
        if len(item) >= 2 and item[0] == item[-1] and item[0] in "'\"":
            item = item[1:-1]
        if not _BARE_NAME.fullmatch(item):
            return None
        names.append(item)
    return names


def list_from_text(name, value, *, of="numbers"):
    """Parse a list typed as text, as papermill's ``-p`` passes it; other values unchanged.

    Parameters
    ----------
    name : str
        Parameter name used in the error message.
    value : object
        A string is parsed; anything else is returned as it is (its rule checks it).
    of : {"numbers", "names"}
        ``"numbers"``: a Python list or tuple literal of real numbers (``"[0.2, 0.9]"``).
        ``"names"``: a list of names, quoted or bare (``"['common']"``, ``"[common, pdlf]"``,
        or one name ``"common"``).

    Raises
    ------
    ValueError
        The text is not such a list; the message names the parameter and shows an example.
    """
    if of not in ("numbers", "names"):
        raise ValueError(f"of must be 'numbers' or 'names', got {of!r}")
    if not isinstance(value, str):
        return value
    text = value.strip()
    try:
        parsed = ast.literal_eval(text)
    except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
        parsed = None
    if of == "names":
        if isinstance(parsed, str):
            parsed = [parsed]
        elif not (isinstance(parsed, (list, tuple)) and all(isinstance(v, str) for v in parsed)):
            parsed = _bare_names(text)
        if parsed is None:
            raise ValueError(f"{name} must be a list of names, e.g. \"[common, pdlf]\", got the "
                             f"text {value!r}")
        return list(parsed)
    if not isinstance(parsed, (list, tuple)) or not all(
            isinstance(v, Real) and not isinstance(v, bool) for v in parsed):
        raise ValueError(f"{name} must be a list of numbers, e.g. \"[0.2, 0.9]\", got the "
                         f"text {value!r}")
    return list(parsed)


def check_dob_bandwidth(name, value):
    """Return ``value`` as a float: a disturbance-observer bandwidth [rad/s], finite and > 0
    (:mod:`jibcrane_core.mathematics.disturbance_observer`)."""
    return check_positive(name, value)


def check_coulomb_ff_level(name, value):
    """Return ``value`` as a float: a Coulomb feed-forward level [N], finite and >= 0."""
    return check_nonnegative(name, value)
