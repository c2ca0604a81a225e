"""Reference reproduction of "Adaptive Control for Jib Crane with Nonlinear Uncertainties".

One module per concept: :mod:`model` (plant, descriptor form), :mod:`friction`,
:mod:`lmi` (Theorem 1), :mod:`adaptive` (reference model, eq. (15), eq. (14), Theorem 2),
:mod:`simulate` (closed-loop integrator), :mod:`sweep` (papermill sweeps),
:mod:`plant_fit` (recovering the unpublished plant from eq. (32)), :mod:`plots`,
:mod:`results` (JSON), :mod:`validation` (one rule per notebook parameter).
"""

from .model import CraneParameters, UncertaintyBox
from .validation import validate_parameters

#: Names re-exported from submodules that import numba; loaded on first use, so that
#: ``import jibcrane_core`` (validation, the model, the sweep spec) does not pay for numba.
_LAZY = {"FrictionParameters": "friction", "coulomb_coefficient": "friction"}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = ["CraneParameters", "UncertaintyBox", "FrictionParameters", "coulomb_coefficient",
           "validate_parameters"]
__version__ = "0.1.0"
