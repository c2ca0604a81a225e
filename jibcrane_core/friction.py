"""Trolley friction of eqs. (24) and (36): parameters and the Coulomb profile f_c(xi)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .validation import check_nonnegative, check_vector

__all__ = ["FrictionParameters", "coulomb_coefficient"]


@dataclass(frozen=True)
class FrictionParameters:
    """Friction coefficients of eq. (36), unknown to the controller synthesis.

    Parameters
    ----------
    f_v : float
        Viscous coefficient [N s/m].
    f_s : float
        Maximum static friction [N].
    f_c_levels : tuple of float
        Coulomb levels [N] on the segments ``xi < 0.2``, ``0.2 <= xi <= 0.6``, ``0.6 < xi``
        of eq. (36). The paper defines ``f_c`` for ``xi >= 0`` only; this package extends
        the first segment to ``xi < 0`` (the trolley starts at 0 on that surface).
    f_c_breaks : tuple of float
        Segment limits of eq. (36) [m].
    """

    f_v: float = 6.2
    f_s: float = 2.3
    f_c_levels: tuple = (2.2, 4.2, 3.2)
    f_c_breaks: tuple = (0.2, 0.6)

    def __post_init__(self):
        object.__setattr__(self, "f_v", check_nonnegative("f_v", self.f_v))
        object.__setattr__(self, "f_s", check_nonnegative("f_s", self.f_s))
        levels = check_vector("f_c_levels", self.f_c_levels, 3, nonnegative=True)
        breaks = check_vector("f_c_breaks", self.f_c_breaks, 2)
        if breaks[0] > breaks[1]:
            raise ValueError(f"f_c_breaks must be increasing, got {tuple(breaks)}")
        object.__setattr__(self, "f_c_levels", tuple(levels))
        object.__setattr__(self, "f_c_breaks", tuple(breaks))

    def scaled(self, factor):
        """All coefficients multiplied by ``factor`` (>= 0), for friction-level sweeps."""
        factor = check_nonnegative("friction_scale", factor)
        return FrictionParameters(
            self.f_v * factor, self.f_s * factor,
            tuple(c * factor for c in self.f_c_levels), self.f_c_breaks,
        )

    def as_dict(self):
        """Plain dict for JSON results."""
        return {"f_v": self.f_v, "f_s": self.f_s, "f_c_levels": list(self.f_c_levels),
                "f_c_breaks": list(self.f_c_breaks)}


def coulomb_coefficient(friction, xi):
    """Position-dependent Coulomb level ``f_c(xi)`` of eq. (36) (vectorised).

    ``0.2 <= xi <= 0.6`` belongs to the middle segment, as printed; ``xi < 0`` uses the
    first level (this package's extension).
    """
    xi = np.asarray(xi, dtype=float)
    b0, b1 = friction.f_c_breaks
    c0, c1, c2 = friction.f_c_levels
    return np.where(xi < b0, c0, np.where(xi <= b1, c1, c2))
