"""Segment lengths and masses of a person: the per-subject parameters of the 15-DoF model.

Lengths are fractions of stature H from Drillis & Contini (1966) as tabulated by Winter,
*Biomechanics and Motor Control of Human Movement* (4th ed., Fig. 4.1); segment masses are
fractions of body mass M from the same table. The defaults describe a 50th-percentile adult
(H = 1.75 m, M = 75 kg).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace

import numpy as np

#: length / H for each segment (Winter Fig. 4.1: hip 0.530 H, shoulder 0.818 H, eye 0.936 H,
#: upper arm 0.186 H, forearm 0.146 H, hand 0.108 H, shoulder width 0.259 H).
LENGTH_FRACTIONS = {
    "lumbar": 0.050,  # hip-centre midpoint (pelvis origin) to the lumbosacral joint
    "trunk": 0.238,  # lumbosacral joint to the neck base (shoulder line)
    "neck": 0.118,  # neck base to the head centre (eye level)
    "shoulder_width": 0.230,  # between the two glenohumeral joint centres
    "upper_arm": 0.186,  # shoulder to elbow joint centre
    "forearm": 0.146,  # elbow to wrist joint centre
    "hand": 0.060,  # wrist joint centre to the grasp point in the palm
}

#: segment mass / M (Winter Table 4.1).
MASS_FRACTIONS = {"upper_arm": 0.028, "forearm_hand": 0.022}

#: centre of mass of a segment as a fraction of its length from the proximal joint (Winter Table 4.1).
COM_FRACTIONS = {"upper_arm": 0.436, "forearm_hand": 0.682}


@dataclass(frozen=True)
class Body:
    """A person's segment lengths (m) and mass (kg)."""

    lumbar: float
    trunk: float
    neck: float
    shoulder_width: float
    upper_arm: float
    forearm: float
    hand: float
    mass: float = 75.0

    @classmethod
    def from_stature(cls, stature: float = 1.75, mass: float = 75.0, **overrides: float) -> Body:
        """Scale every segment by stature H; any segment may be set directly by keyword."""
        if not 0.5 < stature < 2.6:
            raise ValueError(f"stature {stature} m is not a human height (metres expected)")
        lengths = {name: frac * stature for name, frac in LENGTH_FRACTIONS.items()}
        unknown = set(overrides) - set(lengths)
        if unknown:
            raise ValueError(f"unknown segment(s) {sorted(unknown)}; known: {sorted(lengths)}")
        lengths.update(overrides)
        return cls(**lengths, mass=mass)

    @property
    def stature(self) -> float:
        """Stature implied by the trunk, neck and lumbar lengths (m)."""
        return (self.lumbar + self.trunk + self.neck) / (
            LENGTH_FRACTIONS["lumbar"] + LENGTH_FRACTIONS["trunk"] + LENGTH_FRACTIONS["neck"]
        )

    def with_lengths(self, **lengths: float) -> Body:
        return replace(self, **lengths)

    def as_dict(self) -> dict[str, float]:
        return asdict(self)

    def as_array(self) -> np.ndarray:
        """The seven segment lengths in field order (mass excluded)."""
        return np.array([getattr(self, f.name) for f in fields(self) if f.name != "mass"])

    def segment_masses(self) -> dict[str, float]:
        return {name: frac * self.mass for name, frac in MASS_FRACTIONS.items()}


DEFAULT_BODY = Body.from_stature()


#: the default departure a fitted segment may take from its expected length before the fit is rejected
#: (Drillis-Contini fractions describe a population mean; individual segment ratios vary by roughly ±10-15 %).
LENGTH_TOLERANCE = 0.25


def segment_bounds(
    stature: float, measured: dict[str, float] | None = None, tolerance: float = LENGTH_TOLERANCE
) -> dict[str, tuple[float, float, float, str]]:
    """Per segment: (lowest, highest, expected length, where the expectation comes from).

    The expectation is a measured length where one is given (e.g. tape-measured), else the stature fraction
    f_k H of ``LENGTH_FRACTIONS``; the bounds are the expectation × (1 ∓ ``tolerance``).
    """
    measured = measured or {}
    unknown = set(measured) - set(LENGTH_FRACTIONS)
    if unknown:
        raise ValueError(f"unknown segment(s) {sorted(unknown)}; known: {sorted(LENGTH_FRACTIONS)}")
    out = {}
    for name, frac in LENGTH_FRACTIONS.items():
        if name in measured:
            expected, source = float(measured[name]), "measured"
        else:
            expected, source = frac * stature, f"{frac:.3f} x stature {stature:.2f} m (Drillis-Contini)"
        out[name] = ((1 - tolerance) * expected, (1 + tolerance) * expected, expected, source)
    return out


def implausible_segments(
    body: Body, bounds: dict[str, tuple[float, float, float, str]], segments: tuple[str, ...] | None = None
) -> list[str]:
    """One line per segment of ``body`` (those in ``segments``, default all) outside its bounds."""
    lines = []
    for name in segments or tuple(bounds):
        lo, hi, expected, source = bounds[name]
        length = getattr(body, name)
        if not lo <= length <= hi:
            lines.append(
                f"{name} {length:.3f} m against {expected:.3f} m expected ({source}; allowed {lo:.3f}-{hi:.3f} m)"
            )
    return lines
