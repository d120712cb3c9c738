"""Wing planforms and their blade-element integrals (Section 3.2, Eqs 23-25 and 27).

A planform is a chord distribution c(r) over the span, both divided by the span R_W, with the
stroke axis at r = 0 and the pitch axis along the leading edge.  Integrating the quasi-steady
strip forces (Eqs 16-20 with u_r = r phi', Eq 21) over it gives the constants that the paper prints
for its wing: 0.0442 (Eqs 23-24), 0.0595 (Eq 25, C_rot = pi included) and z_CoP = 0.0673 R_W (Eq 27).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .. import cache
from ..params import PlanformTable, Wing

# The paper's wing (Fig 5) is not tabulated.  This beta-shaped chord reproduces all three of its
# printed constants (to 1e-8, fitted once; see docs/reproduction.md): nearly rectangular,
# c ~ 0.30 R_W, rounded at root and tip.
MAHJOUBI2012_SHAPE = (0.3417908, 0.06647057, 0.13106407)


@dataclass(frozen=True)
class Planform:
    """A chord distribution c(r) / R_W for 0 <= r / R_W <= 1."""

    chord: Callable[[float], float]
    table: tuple[tuple[float, ...], tuple[float, ...]] | None = None  # (r, c) of a piecewise-linear chord
    name: str = "custom"
    key: tuple | None = None  # what fixes ``chord``, when known: its integrals are then kept in the on-disk cache

    @classmethod
    def from_function(cls, chord: Callable[[float], float], name: str = "custom") -> Planform:
        return cls(chord=chord, name=name)

    @classmethod
    def from_table(cls, r, c, name: str = "table") -> Planform:
        """Piecewise-linear chord through the points (r_i, c_i), zero outside them."""
        r = np.asarray(r, dtype=float)
        c = np.asarray(c, dtype=float)
        return cls(chord=lambda x: float(np.interp(x, r, c, left=0.0, right=0.0)),
                   table=(tuple(r), tuple(c)), name=name)

    @classmethod
    def rectangle(cls, chord_ratio: float) -> Planform:
        return cls(chord=lambda x: chord_ratio, name=f"rectangle c/R={chord_ratio:g}", key=("rectangle", chord_ratio))

    @classmethod
    def mahjoubi2012(cls) -> Planform:
        a, p, q = MAHJOUBI2012_SHAPE
        return cls(chord=lambda x: a * x**p * (1.0 - x) ** q, name="mahjoubi2012", key=("mahjoubi2012", a, p, q))

    @classmethod
    def from_wing(cls, wing: Wing) -> Planform:
        if isinstance(wing.planform, PlanformTable):
            return cls.from_table(wing.planform.r, wing.planform.c)
        if wing.planform == "rectangle":
            return cls.rectangle(wing.rectangle_chord_ratio)
        return cls.mahjoubi2012()

    def moment(self, chord_power: int, radius_power: int) -> float:
        """Integral of c^chord_power r^radius_power over the span (both normalised by R_W)."""
        if self.table is not None:
            # Piecewise polynomial: Gauss-Legendre on each segment is exact.
            r, c = (np.asarray(a) for a in self.table)
            x, w = np.polynomial.legendre.leggauss(4)
            mid, half = (r[1:] + r[:-1]) / 2, (r[1:] - r[:-1]) / 2
            nodes = mid[:, None] + half[:, None] * x
            chord = np.interp(nodes, r, c)
            return float(np.sum(half[:, None] * w * chord**chord_power * nodes**radius_power))
        # Adaptive quadrature; its result is cached (cache.key covers the source too), so that a process need
        # not import scipy.integrate (0.3 s)
        name = None if self.key is None else cache.key("planform-moment", self.key, chord_power, radius_power)
        stored = None if name is None else cache.load("planform", name)
        if isinstance(stored, float):
            return stored
        from scipy.integrate import quad

        value, _ = quad(lambda x: self.chord(x) ** chord_power * x**radius_power, 0.0, 1.0,
                        limit=200, epsabs=1e-13, epsrel=1e-11)
        if name is not None:
            cache.store("planform", name, value)
        return value


@dataclass(frozen=True)
class BladeElementConstants:
    """Dimensionless constants of Eqs 23-25 and 27 for one planform."""

    translational: float  # F_N,trs = translational * rho C_N phi'^2 R_W^4   (Eq 23; 0.0442 in the paper)
    rotational: float     # F_N,rot = rotational * rho alpha' phi' R_W^4     (Eq 25; 0.0595, C_rot included)
    z_cop: float          # z_CoP / R_W                                       (Eq 27; 0.0673)


def blade_element_constants(planform: Planform, C_rot: float, cop_chord_fraction: float) -> BladeElementConstants:
    """Integrate the strip forces over the planform.

    Eq 16 with u_r = r phi' gives dF = rho/2 C_N phi'^2 c r^2 dr, so the constant of Eq 23 is
    (1/2) int c r^2.  Eq 20 gives dF_rot = rho/2 C_rot c^2 r phi' alpha' dr: (C_rot / 2) int c^2 r.
    Each strip's normal force acts at ``cop_chord_fraction`` of its chord behind the pitch axis
    (the quarter chord of thin-airfoil theory by default), so the translational force acts at
    z_CoP = fraction * int c^2 r^2 / int c r^2 (Eq 27).
    """
    m_12 = planform.moment(1, 2)
    if m_12 <= 0:
        raise ValueError("planform has no area: int c r^2 dr must be > 0")
    return BladeElementConstants(
        translational=0.5 * m_12,
        rotational=0.5 * C_rot * planform.moment(2, 1),
        z_cop=cop_chord_fraction * planform.moment(2, 2) / m_12,
    )
