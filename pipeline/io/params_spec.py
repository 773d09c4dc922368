"""What each stage's parameters may be: one frozen dataclass per section of ``params.yaml``, checked where read.

A field's metadata gives its kind and range (:func:`spec`). Where the science states a parameter in its own
settings dataclass (``pipeline.retarget.settings``, ``pipeline.segment.settings``), or the planner in
``pipeline.planning.settings``, the field takes its default and its kind from there (:func:`of`), so each
default is written once; the stages' own parameters (sample, learn, evaluate, workers) are stated here.
:func:`check_value` checks and normalises one value as it arrives from ``params.yaml`` or ``--set`` (so the
error names where it came from and the key); :func:`check_section` builds the section's dataclass from the
whole section, which also checks the rules that tie fields together. ``learn`` and ``evaluate`` also read the
shared ``planner`` section (:data:`SHARED`).

Bounds are about what a run can hold, not about taste: ``sample.k`` at most 10 000 perturbations (one demo's
samples then take ~120 MB), a chunk of demos at most 2·10⁶ sampled trajectories.
"""

from __future__ import annotations

import math
import types
import typing
from dataclasses import MISSING, Field, dataclass, field, fields, make_dataclass
from typing import Any

from pipeline.errors import InputError
from pipeline.parallel import EXECUTORS
from pipeline.planning.settings import BOUNDARIES, PLANNER_DEFAULTS
from pipeline.retarget.settings import CalibrationParams, IKParams, RetargetParams
from pipeline.segment.settings import DetectionSettings, SegmentSettings


def spec(
    default: Any,
    kind: type,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    choices: tuple | None = None,
    nullable: bool = False,
) -> Field:
    """A dataclass field holding a ``kind`` (int, float, str, bool; tuple: a fixed-length tuple of whole
    numbers, each in the range) in [lo, hi] (``lo_open``: (lo, hi]), one of ``choices``, or None if
    ``nullable``."""
    return field(
        default=default,
        metadata={
            "kind": kind,
            "lo": lo,
            "hi": hi,
            "lo_open": lo_open,
            "choices": choices,
            "nullable": nullable,
            "length": len(default) if kind is tuple else None,
        },
    )


@dataclass(frozen=True)
class _Of:
    source: Any  # a settings dataclass, or a mapping of defaults
    bounds: dict


def of(source: Any, **bounds: Any) -> _Of:
    """A field whose default and kind are those of the field of the same name in ``source`` (a settings
    dataclass, or a mapping of defaults such as PLANNER_DEFAULTS); ``bounds`` as for :func:`spec`."""
    return _Of(source, bounds)


def _kind(hint: Any) -> tuple[type, bool]:
    """The kind of a settings field's type hint, and whether it may be None."""
    args = typing.get_args(hint)
    if isinstance(hint, types.UnionType) and type(None) in args:
        (inner,) = [a for a in args if a is not type(None)]
        return inner, True
    return hint, False


def _field_of(name: str, ref: _Of) -> tuple[type, Field]:
    if isinstance(ref.source, dict):
        default = ref.source[name]
        kind, nullable = type(default), False
    else:
        kind, nullable = _kind(typing.get_type_hints(ref.source)[name])
        default = getattr(ref.source(), name)
    return kind, spec(default, kind, nullable=nullable, **ref.bounds)


def _section_class(name: str, section: str, doc: str, entries: dict[str, Field | _Of], check=None) -> type:
    """The frozen dataclass of ``section``: a field per entry, in order."""
    specs = []
    for key, entry in entries.items():
        kind, f = _field_of(key, entry) if isinstance(entry, _Of) else (entry.metadata["kind"], entry)
        specs.append((key, kind | None if f.metadata["nullable"] else kind, f))
    namespace: dict[str, Any] = {"section": section, "__doc__": doc}
    if check is not None:
        namespace["check"] = check
    return make_dataclass(name, specs, bases=(_Section,), frozen=True, namespace=namespace)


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
    if meta["kind"] is tuple:
        kind = f"a list of {meta['length']} whole numbers"
        return kind + (f", each >= {meta['lo']:g}" if meta["lo"] is not None else "")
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
    if kind is tuple:
        if not isinstance(value, (list, tuple)) or len(value) != meta["length"]:
            raise ValueError
        return tuple(_checked({**meta, "kind": int}, v) for v in value)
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


def _partitioned():
    """The ``partitioned`` field: the per-take tables as datasets with one file per take (pipeline.io.store)."""
    return spec(False, bool)


ParallelParams = _section_class(
    "ParallelParams",
    "parallel",
    "``parallel``: where the parallel stages (retarget, sample, learn, evaluate, predict) run their tasks\n"
    "(pipeline.parallel), and whether the per-take tables of retarget, segment, sample and evaluate are\n"
    "datasets partitioned by take; each stage takes these before its own section, which may override them.",
    {"executor": _executor(), "scheduler": _scheduler(), "partitioned": _partitioned()},
)


def check_parallel(section: str, params: dict[str, Any]) -> None:
    """``executor`` and ``scheduler`` of ``section``, checked as the ``parallel`` section's; the error names
    ``section``."""
    for f in fields(ParallelParams):
        try:
            _checked(dict(f.metadata), params.get(f.name, f.default))
        except ValueError:
            raise InputError(
                f"{section}.{f.name}: expected {_describe(dict(f.metadata))}, got {params.get(f.name)!r}"
            ) from None


IngestParams = _section_class(
    "IngestParams", "ingest", "``ingest``: no parameters yet (an unknown key is refused by name).", {}
)

RetargetParamsSpec = _section_class(
    "RetargetParamsSpec",
    "retarget",
    "``retarget``: RetargetParams, CalibrationParams and IKParams of pipeline.retarget.settings, flat.",
    {
        "max_gap_s": of(RetargetParams, lo=0, hi=60),
        "min_seen_fraction": of(RetargetParams, lo=0, hi=1),
        "max_rms_m": of(RetargetParams, lo=0, lo_open=True, hi=1),
        "min_valid_fraction": of(RetargetParams, lo=0, hi=1),
        "length_tolerance": of(RetargetParams, lo=0, lo_open=True, hi=1),
        "overfit_ratio": of(RetargetParams, lo=1),
        "window_s": of(CalibrationParams, lo=0, lo_open=True, hi=600),
        "length_prior": of(CalibrationParams, lo=0),
        "lumbar_prior": of(CalibrationParams, lo=0),
        "move_markers": of(CalibrationParams),
        "prior_weight": of(IKParams, lo=0),
        "restart_rms": of(IKParams, lo=0, lo_open=True),
        "restart_factor": of(IKParams, lo=1),
        "threads": of(IKParams, lo=1, hi=256),
        "workers": spec(2, int, lo=1, hi=256),  # takes retargeted in parallel processes
        "executor": _executor(),
        "scheduler": _scheduler(),
        "partitioned": _partitioned(),
    },
)


def _check_segment(self) -> None:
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


SegmentParams = _section_class(
    "SegmentParams",
    "segment",
    "``segment``: DetectionSettings and SegmentSettings of pipeline.segment.settings, flat.",
    {
        "speed_on": of(DetectionSettings, lo=0, lo_open=True, hi=10),
        "speed_off": of(DetectionSettings, lo=0, lo_open=True, hi=10),
        "speed_rest": of(DetectionSettings, lo=0, hi=10),
        "dwell_s": of(DetectionSettings, lo=0, hi=60),
        "min_duration_s": of(DetectionSettings, lo=0, hi=60),
        "near_m": of(DetectionSettings, lo=0, lo_open=True, hi=5),
        "still_m": of(DetectionSettings, lo=0, hi=1),
        "cutoff_hz": of(DetectionSettings, lo=0, lo_open=True, hi=1000),
        "relative_threshold": of(DetectionSettings, lo=0, hi=1),
        "step": of(SegmentSettings, lo=1),
        "min_remaining": of(SegmentSettings, lo=1),
        "n_waypoints": of(SegmentSettings, lo=4, hi=10_000),
        "speed_point": of(SegmentSettings),
        "grasp_point": of(SegmentSettings),
        "speed_marker": of(SegmentSettings),
        "partitioned": _partitioned(),
    },
    _check_segment,
)

#: most sampled trajectories one task (a chunk of demos) may hold
MAX_CHUNK_SAMPLES = 2_000_000


def _check_sample(self) -> None:
    if self.k * self.chunk > MAX_CHUNK_SAMPLES:
        raise InputError(
            f"sample.chunk: {self.chunk} demos × k = {self.k} samples make one task hold "
            f"{self.k * self.chunk} trajectories, more than {MAX_CHUNK_SAMPLES}; lower chunk"
        )


SampleParams = _section_class(
    "SampleParams",
    "sample",
    "``sample`` (see pipeline.stages.sample and pipeline.ioc.sampling).",
    {
        "k": spec(300, int, lo=1, hi=10_000),  # perturbations per demonstration
        "sigma": spec(1e-5, float, lo=0, lo_open=True, hi=1),  # σ_j = sigma · range_j (the recovery sweep)
        "n_modes": spec(10, int, lo=1, nullable=True),  # the n smoothest modes of R⁻¹; null: all
        "held": spec(2, int, lo=1),  # waypoints held fixed at each end
        "joints": spec("body", str, choices=("body", "all")),  # torso and arm only, or the pelvis too
        "seed": spec(0, int, lo=0),
        "workers": spec(2, int, lo=1, hi=256),
        "executor": _executor(),
        "scheduler": _scheduler(),
        "chunk": spec(32, int, lo=1, hi=10_000),  # demos per task and per Parquet row group
        "partitioned": _partitioned(),
        "view_demos": spec(3, int, lo=0),  # demos whose sampled trajectories are kept for viewing
        "view_samples": spec(30, int, lo=0, hi=10_000),
    },
    _check_sample,
)

LearnParams = _section_class(
    "LearnParams",
    "learn",
    "``learn`` (see pipeline.stages.learn; matching: pipeline.ioc.trajectory_matching.MatchingSettings).",
    {
        "method": spec("matching", str, choices=("matching", "pi_irl")),
        "holdout": spec(0.25, float, lo=0, hi=1),  # fraction of reaches held out (below 1: split_reaches)
        "seed": spec(0, int, lo=0),
        "lam": spec(1e-4, float, lo=0),  # pi_irl: λ as a fraction of λ_max
        "max_iter": spec(1000, int, lo=1, hi=1_000_000),  # pi_irl: L-BFGS iterations
        "trim": spec((2, 6), tuple, lo=0),  # matching: waypoints dropped at a reach's start and end
        "offset_std_deg": spec(5.0, float, lo=0, lo_open=True),  # matching: prior std of a subject's offset
        "noise_floor_deg": spec(0.01, float, lo=0, lo_open=True),  # matching: least per-joint error std
        "kink_step": spec(0.01, float, lo=0, lo_open=True),  # matching: rad, the kinked features' differences
        "matching_iterations": spec(150, int, lo=1, hi=100_000),  # matching: L-BFGS iterations per start
        "select_tolerance": spec(0.02, float, lo=0),  # matching: minima within this fraction are compared
        "select_max_reaches": spec(20, int, lo=1),  # matching: training reaches planned per compared minimum
        "select_min_reaches": spec(4, int, lo=2),  # matching: reaches planned before a minimum can drop out
        "select_race_z": spec(3.0, float, lo=0),  # matching: standard errors worse that drop a minimum (.inf: none)
        "start_reaches": spec(20, int, lo=1),  # matching: beyond this many, the starts search a subset first
        "bootstrap": spec(20, int, lo=0, hi=10_000),  # matching: resamples for the weights' intervals (0: none)
        "bootstrap_level": spec(0.9, float, lo=0, lo_open=True, hi=1),  # matching: the intervals' level
        "bootstrap_unit": spec("auto", str, choices=("auto", "reach", "person")),  # matching: what is resampled
        "refine": spec(
            "auto", str, choices=("auto", "none", "plans")
        ),  # matching: refine the chosen minimum on the plans
        "refine_iterations": spec(2, int, lo=1, hi=100),  # matching: Gauss-Newton steps of the first refinement stage
        "refine_boundary_iterations": spec(6, int, lo=1, hi=100),  # matching: ... steps of the second stage
        "refine_boundary": spec("ends", str, choices=("ends", "demo", "fit")),  # matching: the second stage's
        "refine_polish": spec(60, int, lo=0, hi=100_000),  # matching: polish iterations of the refinement's plans
        "refine_max_reaches": spec(60, int, lo=1, hi=1_000_000),  # matching: training reaches the refinement plans
        "workers": spec(2, int, lo=1, hi=256),  # matching: processes for the models, the starts and the plans
        "executor": _executor(),
        "scheduler": _scheduler(),
    },
)

#: STOMP keeps its 5 best rollouts for the next iteration (pipeline.planning.stomp.StompSettings.n_reuse) and
#: needs at least one new one; fewer were refused only once the planner started, after the stage's other work
MIN_STOMP_ROLLOUTS = 6

PlannerParams = _section_class(
    "PlannerParams",
    "planner",
    "``planner``: STOMP then polish, as learn's selection and evaluate replan (pipeline.planning.settings).",
    {
        "stomp_iterations": of(PLANNER_DEFAULTS, lo=1, hi=100_000),
        "stomp_rollouts": of(PLANNER_DEFAULTS, lo=MIN_STOMP_ROLLOUTS, hi=10_000),
        "stomp_sigma": of(PLANNER_DEFAULTS, lo=0, lo_open=True, hi=10),
        "control_weight": of(PLANNER_DEFAULTS, lo=0),
        "polish_iterations": of(PLANNER_DEFAULTS, lo=0, hi=100_000),
        "boundary": of(PLANNER_DEFAULTS, choices=BOUNDARIES),
        "boundary_window_s": of(PLANNER_DEFAULTS, lo=0, lo_open=True, hi=1),
    },
)

EvaluateParams = _section_class(
    "EvaluateParams",
    "evaluate",
    "``evaluate``: its own parameters; the planner's are the ``planner`` section.",
    {
        "seed": spec(0, int, lo=0),
        "max_demos": spec(50, int, lo=1),
        "workers": spec(2, int, lo=1, hi=256),  # reaches replanned in parallel
        "executor": _executor(),
        "scheduler": _scheduler(),
        "partitioned": _partitioned(),
    },
)

PredictParams = _section_class(
    "PredictParams",
    "predict",
    "``predict`` (see pipeline.stages.predict and pipeline.prediction).",
    {
        "seed": spec(0, int, lo=0),
        "every_s": spec(0.1, float, lo=0, lo_open=True, hi=10),
        "state_window_s": spec(0.2, float, lo=0, hi=1),
        # comma-separated names of pipeline.prediction.methods.METHODS, checked by the stage
        "methods": spec("learned,uniform,distance,zero,smoothness_only,constant_velocity,min_jerk", str),
        "stomp_iterations": spec(20, int, lo=1, hi=100_000),
        "stomp_rollouts": spec(15, int, lo=MIN_STOMP_ROLLOUTS, hi=10_000),
        "stomp_sigma": spec(0.05, float, lo=0, lo_open=True, hi=10),
        "control_weight": spec(1e-6, float, lo=0),
        "polish_iterations": spec(5, int, lo=0, hi=100_000),
        "max_reaches": spec(50, int, lo=1),
        # the goal each replan plans to: the demonstrated end, or the MAP of the posterior over the context's
        # objects (pipeline.prediction.goal), updated at every replan
        "goal": spec("known", str, choices=("known", "inferred")),
        "goal_temperature": spec(6.3, float, lo=0, lo_open=True),
        "goal_iterations": spec(50, int, lo=0, hi=100_000),
        "goal_warm_iterations": spec(3, int, lo=0, hi=100_000),
        "workers": spec(2, int, lo=1, hi=256),  # reaches predicted in parallel
        "executor": _executor(),
        "scheduler": _scheduler(),
    },
)


SPECS: dict[str, type[_Section]] = {
    c.section: c
    for c in (
        ParallelParams,
        IngestParams,
        RetargetParamsSpec,
        SegmentParams,
        SampleParams,
        LearnParams,
        PlannerParams,
        EvaluateParams,
        PredictParams,
    )
}
#: the sections a stage reads besides its own (their keys share the stage's --set)
SHARED: dict[str, tuple[str, ...]] = {"learn": ("planner",), "evaluate": ("planner",)}


def sections_of(stage: str) -> tuple[str, ...]:
    """The sections of params.yaml that ``stage`` reads: its own first."""
    return (stage, *SHARED.get(stage, ()))


def section_of(stage: str, key: str) -> str:
    """The section of params.yaml that holds ``stage``'s parameter ``key`` (its own when none declares it)."""
    return next((s for s in SHARED.get(stage, ()) if _meta(s, key) is not None), stage)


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


def stage_defaults(stage: str) -> dict[str, Any]:
    """The defaults of every parameter ``stage`` reads, over all its sections."""
    return {k: v for s in sections_of(stage) for k, v in defaults(s).items()}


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
