"""What each stage's parameters may be: one frozen dataclass per stage section, checked where they are read.

A field's metadata gives its kind and range (:func:`spec`). :func:`check_value` checks and normalises one
value as it arrives from ``params.yaml`` or ``--set`` (so the error names where it came from and the key);
:func:`check_section` builds the stage's dataclass from the whole section, which also checks the rules that
tie fields together. Sections without a dataclass here (``learn``: see ``check_matching_params``) pass as
they are.

Bounds are about what a run can hold, not about taste: ``sample.k`` at most 10 000 perturbations (one demo's
samples then take ~120 MB), a chunk of demos at most 2·10⁶ sampled trajectories.
"""

from __future__ import annotations

import math
from dataclasses import MISSING, dataclass, field, fields
from typing import Any

from pipeline.errors import InputError
from pipeline.parallel import EXECUTORS


def spec(
    default: Any,
    kind: type,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    choices: tuple | None = None,
    nullable: bool = False,
):
    """A dataclass field holding a ``kind`` (int, float, str, bool) in [lo, hi] (``lo_open``: (lo, hi]), one of
    ``choices``, or None if ``nullable``."""
    return field(
        default=default,
        metadata={"kind": kind, "lo": lo, "hi": hi, "lo_open": lo_open, "choices": choices, "nullable": nullable},
    )


def _number(value: Any) -> float | None:
    """``value`` as a number if it is one or a string spelling one (``1e8`` is a string to YAML 1.1)."""
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        return value
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return None
    return None


def _describe(meta: dict) -> str:
    kind = {int: "a whole number", float: "a number", str: "a string", bool: "true or false"}[meta["kind"]]
    if meta["choices"]:
        kind = "one of " + ", ".join(map(repr, meta["choices"]))
    lo, hi = meta["lo"], meta["hi"]
    if lo is not None and hi is not None:
        kind += f" in {'(' if meta['lo_open'] else '['}{lo:g}, {hi:g}]"
    elif lo is not None:
        kind += f" {'>' if meta['lo_open'] else '>='} {lo:g}"
    elif hi is not None:
        kind += f" <= {hi:g}"
    return kind + (" or null" if meta["nullable"] else "")


def _checked(meta: dict, value: Any) -> Any:
    """``value`` normalised to the field's kind, or raise ValueError."""
    kind = meta["kind"]
    if value is None:
        if meta["nullable"]:
            return None
        raise ValueError
    if kind is bool:
        if not isinstance(value, bool):
            raise ValueError
        return value
    if kind is str:
        if not isinstance(value, str) or (meta["choices"] and value not in meta["choices"]):
            raise ValueError
        return value
    number = _number(value)
    if number is None or not math.isfinite(number):
        raise ValueError
    if kind is int:
        if number != int(number):
            raise ValueError
        number = int(number)
    else:
        number = float(number)
    lo, hi = meta["lo"], meta["hi"]
    if lo is not None and (number <= lo if meta["lo_open"] else number < lo):
        raise ValueError
    if hi is not None and number > hi:
        raise ValueError
    return number


class _Section:
    """Checks every field on construction; subclasses are frozen dataclasses of one stage's section."""

    section = ""

    def __post_init__(self) -> None:
        for f in fields(self):
            object.__setattr__(self, f.name, check_value(self.section, f.name, getattr(self, f.name)))
        self.check()

    def check(self) -> None:
        """Rules between fields; raise InputError naming them."""


def _executor():
    """The ``executor`` field of every parallel stage's section and of ``parallel`` (pipeline.parallel)."""
    return spec("local", str, choices=EXECUTORS)


def _scheduler():
    """The ``scheduler`` field: a Dask scheduler's address, or "" for a LocalCluster started for the run."""
    return spec("", str)


@dataclass(frozen=True)
class ParallelParams(_Section):
    """``parallel``: where the parallel stages (retarget, sample, learn, evaluate) run their tasks
    (pipeline.parallel); each stage takes these before its own section, which may override them."""

    section = "parallel"
    executor: str = _executor()
    scheduler: str = _scheduler()


def check_parallel(section: str, params: dict[str, Any]) -> None:
    """``executor`` and ``scheduler`` of ``section`` (one without a dataclass here), checked as the
    ``parallel`` section's; the error names ``section``."""
    for f in fields(ParallelParams):
        try:
            _checked(dict(f.metadata), params.get(f.name, f.default))
        except ValueError:
            raise InputError(
                f"{section}.{f.name}: expected {_describe(dict(f.metadata))}, got {params.get(f.name)!r}"
            ) from None


@dataclass(frozen=True)
class IngestParams(_Section):
    """``ingest``: no parameters yet (an unknown key is refused by name)."""

    section = "ingest"


@dataclass(frozen=True)
class RetargetParamsSpec(_Section):
    """``retarget`` (see pipeline.retarget.settings: RetargetParams, CalibrationParams, IKParams)."""

    section = "retarget"
    max_gap_s: float = spec(0.1, float, lo=0, hi=60)
    min_seen_fraction: float = spec(0.5, float, lo=0, hi=1)
    max_rms_m: float = spec(0.05, float, lo=0, lo_open=True, hi=1)
    min_valid_fraction: float = spec(0.8, float, lo=0, hi=1)
    length_tolerance: float = spec(0.25, float, lo=0, lo_open=True, hi=1)
    overfit_ratio: float = spec(10.0, float, lo=1)
    window_s: float = spec(0.5, float, lo=0, lo_open=True, hi=600)
    length_prior: float = spec(0.03, float, lo=0)
    lumbar_prior: float = spec(0.3, float, lo=0)
    move_markers: bool = spec(True, bool)
    prior_weight: float = spec(1e-4, float, lo=0)
    restart_rms: float = spec(0.015, float, lo=0, lo_open=True)
    restart_factor: float = spec(2.0, float, lo=1)
    threads: int = spec(2, int, lo=1, hi=256)
    workers: int = spec(1, int, lo=1, hi=256)
    executor: str = _executor()
    scheduler: str = _scheduler()


@dataclass(frozen=True)
class SegmentParams(_Section):
    """``segment`` (see pipeline.segment.settings: DetectionSettings, SegmentSettings)."""

    section = "segment"
    speed_on: float = spec(0.2, float, lo=0, lo_open=True, hi=10)
    speed_off: float = spec(0.05, float, lo=0, lo_open=True, hi=10)
    speed_rest: float = spec(0.02, float, lo=0, hi=10)
    dwell_s: float = spec(0.2, float, lo=0, hi=60)
    min_duration_s: float = spec(0.25, float, lo=0, hi=60)
    near_m: float = spec(0.2, float, lo=0, lo_open=True, hi=5)
    still_m: float = spec(0.002, float, lo=0, hi=1)
    cutoff_hz: float = spec(7.0, float, lo=0, lo_open=True, hi=1000)
    step: int = spec(10, int, lo=1)
    min_remaining: int = spec(80, int, lo=1)
    n_waypoints: int = spec(100, int, lo=4, hi=10_000)
    speed_point: str = spec("wrist_r", str)
    grasp_point: str = spec("hand_r", str)
    relative_threshold: float = spec(0.0, float, lo=0, hi=1)
    speed_marker: str = spec("", str)

    def check(self) -> None:
        # imported here, not at the top: it compiles numba code (3 s)
        from pipeline.human.kinematics import POINT_NAMES

        for key in ("speed_point", "grasp_point"):
            if getattr(self, key) not in POINT_NAMES:
                raise InputError(f"segment.{key}: expected one of {', '.join(POINT_NAMES)}, got {getattr(self, key)!r}")
        if not self.speed_off < self.speed_on:
            raise InputError(f"segment.speed_off: must be below segment.speed_on ({self.speed_off} >= {self.speed_on})")
        if not self.speed_rest <= self.speed_off:
            raise InputError(
                f"segment.speed_rest: must not exceed segment.speed_off ({self.speed_rest} > {self.speed_off})"
            )


#: most sampled trajectories one task (a chunk of demos) may hold
MAX_CHUNK_SAMPLES = 2_000_000


@dataclass(frozen=True)
class SampleParams(_Section):
    """``sample`` (see pipeline.stages.sample and pipeline.ioc.sampling)."""

    section = "sample"
    k: int = spec(300, int, lo=1, hi=10_000)
    sigma: float = spec(1e-5, float, lo=0, lo_open=True, hi=1)
    n_modes: int | None = spec(10, int, lo=1, nullable=True)
    held: int = spec(2, int, lo=1)
    joints: str = spec("body", str, choices=("body", "all"))
    seed: int = spec(0, int, lo=0)
    workers: int = spec(2, int, lo=1, hi=256)
    executor: str = _executor()
    scheduler: str = _scheduler()
    chunk: int = spec(32, int, lo=1, hi=10_000)
    partitioned: bool = spec(False, bool)
    view_demos: int = spec(3, int, lo=0)
    view_samples: int = spec(30, int, lo=0, hi=10_000)

    def check(self) -> None:
        if self.k * self.chunk > MAX_CHUNK_SAMPLES:
            raise InputError(
                f"sample.chunk: {self.chunk} demos × k = {self.k} samples make one task hold "
                f"{self.k * self.chunk} trajectories, more than {MAX_CHUNK_SAMPLES}; lower chunk"
            )


@dataclass(frozen=True)
class EvaluateParams(_Section):
    """``evaluate`` (see pipeline.planning.reach.PLANNER_DEFAULTS)."""

    section = "evaluate"
    seed: int = spec(0, int, lo=0)
    stomp_iterations: int = spec(100, int, lo=0, hi=100_000)
    stomp_rollouts: int = spec(15, int, lo=1, hi=10_000)
    stomp_sigma: float = spec(0.05, float, lo=0, lo_open=True, hi=10)
    control_weight: float = spec(1e-6, float, lo=0)
    polish_iterations: int = spec(200, int, lo=0, hi=100_000)
    max_demos: int = spec(50, int, lo=1)
    workers: int = spec(2, int, lo=1, hi=256)
    executor: str = _executor()
    scheduler: str = _scheduler()


SPECS: dict[str, type[_Section]] = {
    c.section: c
    for c in (ParallelParams, IngestParams, RetargetParamsSpec, SegmentParams, SampleParams, EvaluateParams)
}


def _meta(section: str, key: str) -> dict | None:
    cls = SPECS.get(section)
    if cls is None:
        return None
    for f in fields(cls):
        if f.name == key:
            return dict(f.metadata)
    return None


def check_value(section: str, key: str, value: Any, source: str | None = None) -> Any:
    """``value`` of ``section.key`` normalised (``"1e3"`` → 1000 for a whole number), or an InputError that
    names ``source`` (the file or ``--set``), the key, what it may be and what it was."""
    meta = _meta(section, key)
    if meta is None:
        return value
    try:
        return _checked(meta, value)
    except ValueError:
        where = f"{source}: " if source else ""
        raise InputError(f"{where}{section}.{key}: expected {_describe(meta)}, got {value!r}") from None


def check_section(section: str, params: dict[str, Any]) -> dict[str, Any]:
    """``params`` of ``section`` checked as a whole (each value and the rules between them), normalised."""
    cls = SPECS.get(section)
    if cls is None:
        return params
    known = {f.name for f in fields(cls)}
    instance = cls(**{k: v for k, v in params.items() if k in known})
    return {k: getattr(instance, k) if k in known else v for k, v in params.items()}


def defaults(section: str) -> dict[str, Any]:
    """The defaults the dataclass of ``section`` states (the stage's DEFAULTS must agree: a test checks it)."""
    return {f.name: f.default for f in fields(SPECS[section]) if f.default is not MISSING}


#: retarget's per-subject options: the SubjectSpec field each sets → its command-line option
SUBJECT_OPTIONS = {
    "side": "--side",
    "markerset": "--markerset",
    "stature": "--stature",
    "calibration_ns": "--calibration",
}
SIDES = ("right", "left", "auto")
STATURE_M = (0.5, 2.5)


def check_subject_overrides(overrides: dict[str, dict[str, str]], persons: set[str] | None) -> None:
    """Refuse a per-subject override (``overrides``: SubjectSpec field → subject → value as typed) that names
    no person of the manifest (``persons``; None: no manifest to check against) or has a bad value."""
    for key, per_subject in overrides.items():
        option = SUBJECT_OPTIONS[key]
        for subject, value in per_subject.items():
            where = f"{option} {subject}={value}"
            if persons is not None and subject not in persons:
                raise InputError(
                    f"{where}: no person {subject!r} in the manifest (persons: {', '.join(sorted(persons)) or 'none'})"
                )
            if key == "side" and value not in SIDES:
                raise InputError(f"{where}: expected one of {', '.join(SIDES)}")
            if key == "stature":
                number = _number(value)
                if number is None or not STATURE_M[0] <= number <= STATURE_M[1]:
                    raise InputError(f"{where}: expected a stature in metres in [{STATURE_M[0]}, {STATURE_M[1]}]")
            if key == "calibration_ns":
                start, sep, end = value.partition(":")
                a, b = _number(start), _number(end)
                if not sep or a is None or b is None or not 0 <= a < b or not math.isfinite(b):
                    raise InputError(f"{where}: expected START_S:END_S with 0 <= START_S < END_S")
