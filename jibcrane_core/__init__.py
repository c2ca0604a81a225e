"""Reference reproduction of "Adaptive Control for Jib Crane with Nonlinear Uncertainties".

One module per concept: :mod:`model` (plant, descriptor form), :mod:`friction`,
:mod:`lmi` (Theorem 1), :mod:`adaptive` (reference model, eq. (15), eq. (14), Theorem 2),
:mod:`simulate` (closed-loop integrator), :mod:`sweep` (papermill sweeps),
:mod:`plant_fit` (recovering the unpublished plant from eq. (32)), :mod:`plots`,
:mod:`results` (JSON), :mod:`validation` (one rule per notebook parameter).
"""

from .friction import FrictionParameters, coulomb_coefficient
from .model import CraneParameters, UncertaintyBox
from .validation import validate_parameters

__all__ = ["CraneParameters", "UncertaintyBox", "FrictionParameters", "coulomb_coefficient",
           "validate_parameters"]
__version__ = "0.1.0"
