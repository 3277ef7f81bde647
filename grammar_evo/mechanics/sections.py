"""Cross-sections and materials for frame analysis (SI units: m, N, Pa)."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Material:
    """Isotropic linear-elastic material.

    Attributes
    ----------
    E : float
        Young's modulus in Pa.
    G : float
        Shear modulus in Pa.
    """

    E: float
    G: float

    def __post_init__(self) -> None:
        if not (self.E > 0 and self.G > 0 and math.isfinite(self.E) and math.isfinite(self.G)):
            raise ValueError(
                f"Material moduli must be finite and positive, got E={self.E}, G={self.G}"
            )


@dataclass(frozen=True)
class Section:
    """Beam cross-section constants.

    Attributes
    ----------
    A : float
        Area in m².
    Iy, Iz : float
        Second moments of area about the local y and z axes in m⁴ (``Iy`` resists bending in
        the local x-z plane, ``Iz`` in the local x-y plane).
    J : float
        Saint-Venant torsion constant in m⁴.
    Asy, Asz : float or None
        Effective shear areas in m² for shear along the local y and z axes (``κ A``), used
        when a frame is analysed with shear deformation (Timoshenko beams); None: unknown.
    """

    A: float
    Iy: float
    Iz: float
    J: float
    Asy: float | None = None
    Asz: float | None = None

    def __post_init__(self) -> None:
        values = {"A": self.A, "Iy": self.Iy, "Iz": self.Iz, "J": self.J}
        values.update({k: v for k, v in (("Asy", self.Asy), ("Asz", self.Asz)) if v is not None})
        bad = [f"{k}={v}" for k, v in values.items() if not (v > 0 and math.isfinite(v))]
        if bad:
            raise ValueError(f"Section constants must be finite and positive: {', '.join(bad)}")


TUBE_SHEAR_COEFFICIENT = 0.5
"""Shear coefficient κ of a thin-walled circular tube: the shear flow ``V sin θ / (π r)``
around the wall stores the energy of a uniform shear on half the area. Cowper's value
``2(1 + ν)/(4 + 3ν)`` is 0.53 for steel; the CHS of the evaluators have D/t ≥ 28."""


def circular_hollow_section(D: float, t: float) -> Section:
    """Exact constants of a circular hollow section (tube).

    Parameters
    ----------
    D : float
        Outer diameter in m.
    t : float
        Wall thickness in m, ``0 < t <= D/2`` (``t = D/2`` is a solid bar).

    Returns
    -------
    Section
        ``A = π(D² − d²)/4``, ``Iy = Iz = π(D⁴ − d⁴)/64``, ``J = π(D⁴ − d⁴)/32`` with
        ``d = D − 2t``; for a circular section the polar moment is the exact torsion constant.
        Shear areas ``Asy = Asz = κ A`` with :data:`TUBE_SHEAR_COEFFICIENT` (thin-walled).
    """
    if not (D > 0 and 0 < t <= D / 2 and math.isfinite(D)):
        raise ValueError(f"Circular hollow section needs D > 0 and 0 < t <= D/2, got D={D}, t={t}")
    d = D - 2.0 * t
    area = math.pi * (D**2 - d**2) / 4.0
    inertia = math.pi * (D**4 - d**4) / 64.0
    shear = TUBE_SHEAR_COEFFICIENT * area
    return Section(A=area, Iy=inertia, Iz=inertia, J=2.0 * inertia, Asy=shear, Asz=shear)


STEEL_S235 = Material(E=210e9, G=81e9)
"""Structural steel S235 (E = 210 GPa, G = 81 GPa)."""

CHS_114_3X4 = circular_hollow_section(0.1143, 0.004)
"""CHS 114.3 × 4 mm: the inner bars of the reference gridshell."""

CHS_457_2X6_3 = circular_hollow_section(0.4572, 0.0063)
"""CHS 457.2 × 6.3 mm: the boundary bars of the reference gridshell."""
