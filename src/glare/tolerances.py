"""Every tolerance glare uses, in one place.

ISO 2768-1 general tolerances for linear dimensions give the permissible deviation
(plus and minus, mm) by nominal length and tolerance class. The paper uses them both to
make relation extraction tolerant to imprecise CAD and to augment training data.
The characteristic length of a part is its bounding-box diagonal (paper, section 4.2).

Examples
--------
>>> tolerance(50.0, "m")
0.3
>>> tolerance(2.0, "c")
0.2
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, replace

import numpy as np

from .errors import InputError

__all__ = ["ToleranceClass", "ISO2768_LENGTHS", "ISO2768_TABLE", "tolerance", "Tolerances", "TOLERANCES"]


class ToleranceClass(enum.StrEnum):
    FINE = "f"
    MEDIUM = "m"
    COARSE = "c"
    VERY_COARSE = "v"


#: Upper bounds (mm) of the nominal-length ranges of ISO 2768-1 table 1; the first range starts at 0.5.
ISO2768_LENGTHS = (3.0, 6.0, 30.0, 120.0, 400.0, 1000.0, 2000.0, 4000.0)

#: Permissible deviations (± mm). ``None`` marks the cells the standard leaves empty.
ISO2768_TABLE: dict[str, tuple[float | None, ...]] = {
    "f": (0.05, 0.05, 0.1, 0.15, 0.2, 0.3, 0.5, None),
    "m": (0.1, 0.1, 0.2, 0.3, 0.5, 0.8, 1.2, 2.0),
    "c": (0.2, 0.3, 0.5, 0.8, 1.2, 2.0, 3.0, 4.0),
    "v": (None, 0.5, 1.0, 1.5, 2.5, 4.0, 6.0, 8.0),
}


def _as_class(cls: str | ToleranceClass) -> ToleranceClass:
    try:
        return ToleranceClass(str(cls).lower())
    except ValueError:
        raise InputError(f"unknown ISO 2768 tolerance class {cls!r}; use one of f, m, c, v") from None


def tolerance(length: float, cls: str | ToleranceClass = "m") -> float:
    """Permissible deviation (± mm) of ISO 2768-1 for a nominal `length` (mm).

    Lengths below 0.5 mm use the first range; lengths above 4000 mm use the last.
    Where the standard has no value (class f above 2000 mm, class v below 3 mm), the
    nearest defined cell of the same class is used, so the function is total.

    Raises
    ------
    InputError
        For an unknown class or a negative or NaN length.
    """
    cls = _as_class(cls)
    if not np.isfinite(length) or length < 0:
        raise InputError(f"nominal length must be a finite non-negative number, got {length}")
    row = ISO2768_TABLE[cls.value]
    index = min(int(np.searchsorted(ISO2768_LENGTHS, length, side="left")), len(row) - 1)
    value = row[index]
    if value is None:
        defined = [i for i, v in enumerate(row) if v is not None]
        value = row[min(defined, key=lambda i: abs(i - index))]
    return float(value)


@dataclass(frozen=True, slots=True)
class Tolerances:
    """Frozen set of every tolerance a stage needs. Pass it down; never mutate a global.

    Lengths are in assembly units (mm for STEP).
    """

    #: ISO 2768 class used for relation extraction.
    iso_class: ToleranceClass = ToleranceClass.MEDIUM
    #: Two planes or axes count as parallel within this angle; CAD exports wobble by ~0.1°.
    angle_deg: float = 2.0
    #: Extra radial gap accepted between a hole and a shaft (clearance fits, modelled threads).
    fit_clearance: float = 0.5
    #: A resting contact closer than this is touching, not colliding; coal reports touch as collision.
    contact: float = 1e-3
    #: Numerical zero for geometric predicates on unit vectors and LP slacks.
    zero: float = 1e-9
    #: Slack ε on the half-space constraint d·n ≥ −ε of congruent contacts; admits sliding.
    halfspace_eps: float = 1e-6

    def __post_init__(self) -> None:
        object.__setattr__(self, "iso_class", _as_class(self.iso_class))
        for name in ("angle_deg", "fit_clearance", "contact", "zero", "halfspace_eps"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0:
                raise InputError(f"tolerance {name} must be finite and >= 0, got {value}")

    def linear(self, length: float) -> float:
        """ISO 2768 deviation of this class for a part of characteristic `length`."""
        return tolerance(length, self.iso_class)

    def with_class(self, cls: str | ToleranceClass) -> "Tolerances":
        return replace(self, iso_class=_as_class(cls))


TOLERANCES = Tolerances()
