"""The retarget stage's parameters: gap bridging and validity, calibration, and IK (plain dataclasses,
apart from the science so that ``--help`` lists them at once)."""

from __future__ import annotations

from dataclasses import asdict, dataclass


@dataclass(frozen=True)
class IKParams:
    """``prior_weight`` is W's diagonal in m² per rad² (or per m² for the translations)."""

    max_iterations: int = 30
    tolerance: float = 1e-5  # stop when no joint moves more than this (rad or m)
    prior_weight: float = 1e-4
    warm_start: bool = True  # False: every frame starts from its own initial guess
    restart_rms: float = 0.015  # frames left with a larger RMS residual (m) are solved again from other seeds …
    restart_factor: float = 2.0  # … if it is also this many times the take's median residual (a model's floor is no
    # sign of a bad convergence: on real clusters, with no pronation or scapula, every frame sits near 2 cm)
    chunk_frames: int = 4096
    threads: int = 2


@dataclass(frozen=True)
class CalibrationParams:
    window_s: float = 0.5
    stature: float | None = None  # m; a prior guess, else 1.75
    mass: float = 75.0
    length_prior: float = 0.03  # λ (m): a 10 % departure from body proportions costs as 3 mm of marker error
    lumbar_prior: float = 0.3  # λ for the lumbar length, which only the thorax markers' heights tell from the trunk
    move_markers: bool = True
    min_visible: float = 0.5  # a marker counts in the window if seen in this fraction of its frames
    measured_lengths: tuple[tuple[str, float], ...] = ()  # (segment, m) priors, e.g. tape-measured


@dataclass(frozen=True)
class RetargetParams:
    max_gap_s: float = 0.1
    min_seen_fraction: float = 0.5
    max_rms_m: float = 0.05
    min_valid_fraction: float = 0.8  # a subject with fewer valid frames is an error
    length_tolerance: float = 0.25  # fitted segments beyond expected × (1 ± this) are an error
    overfit_ratio: float = 10.0  # motion RMS above this × the calibration RMS (and above 1 cm) is flagged
    calibration: CalibrationParams = CalibrationParams()
    ik: IKParams = IKParams()

    def as_dict(self) -> dict:
        return asdict(self)
