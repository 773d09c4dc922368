"""The take manifest: who is who in a log, and the log's units and up axis (format: ``pipeline/schemas/manifest.md``).

It is YAML, read from a file (:func:`load_manifest`) or from a log's MCAP metadata record
``mocap-ioc/manifest`` (:func:`manifest_from_dict`). It maps what the log names (marker-name prefixes,
rigid-body names, tf frame prefixes, topics) to subjects, each a person or an object.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from pipeline.errors import InputError
from pipeline.io import yaml_safe

METRES_PER_UNIT = {"m": 1.0, "cm": 0.01, "mm": 0.001}
UP_AXES = ("z", "y")
ROLES = ("person", "object")
POSE_TOPIC_SUFFIXES = ("/pose", "/poses", "/transform")

_TOP_KEYS = {"take", "units", "up_axis", "subjects", "static"}
_SUBJECT_KEYS = {"name", "role", "markerset", "segments", "match", "stature_m", "mass_kg", "segment_lengths"}
#: the lengths a manifest may give (``pipeline/schemas/manifest.md``): the body model's, and the left arm's
LENGTH_FIELDS = ("lumbar", "trunk", "neck", "shoulder_width", "upper_arm", "forearm", "hand")
LENGTH_KEYS = (*LENGTH_FIELDS, *(f"{f}_left" for f in ("upper_arm", "forearm", "hand")))
STATURE_RANGE_M = (0.5, 2.6)
MASS_RANGE_KG = (10.0, 400.0)
SEGMENT_RANGE_M = (0.01, 1.5)
_MATCH_KEYS = {"marker_prefix", "rigid_body_prefix", "rigid_bodies", "frame_prefix", "topics"}


def _strip(name: str, prefix: str) -> str | None:
    return name[len(prefix) :] if prefix and name.startswith(prefix) else None


@dataclass(frozen=True)
class Subject:
    """A person or an object of the take, and how its data are recognised in the log."""

    name: str
    role: str
    markerset: str | None = None
    segments: dict[str, str] = field(default_factory=dict)
    marker_prefix: str | None = None
    rigid_body_prefix: str | None = None
    rigid_bodies: dict[str, str] = field(default_factory=dict)
    frame_prefixes: tuple[str, ...] = ()
    topics: dict[str, str | None] = field(default_factory=dict)
    topic_prefix: str | None = None  # only by convention: "/<name>/<body>/pose"
    stature_m: float | None = None
    mass_kg: float | None = None
    segment_lengths: dict[str, float] = field(default_factory=dict)  # measured, metres

    @classmethod
    def by_convention(
        cls, name: str, role: str, markerset: str | None = None, segments: dict[str, str] | None = None, **body
    ) -> Subject:
        """The names this project's writer and the common drivers use for ``name``; ``body``: stature_m,
        mass_kg, segment_lengths."""
        return cls(
            name,
            role,
            markerset,
            dict(segments or {}),
            marker_prefix=f"{name}:",
            rigid_body_prefix=f"{name}:",
            rigid_bodies={name: name},
            frame_prefixes=(f"vicon/{name}/", f"{name}/"),
            topic_prefix=f"/{name}/",
            **body,
        )

    def marker(self, topic: str, name: str) -> str | None:
        """This subject's label for marker ``name`` seen on ``topic``, or None if it is not this subject's."""
        if self.marker_prefix is not None and (rest := _strip(name, self.marker_prefix)):
            return rest
        if topic in self.topics:
            return _strip(name, self.marker_prefix or "") or name
        return None

    def body_of_rigid_body(self, name: str) -> str | None:
        if name in self.rigid_bodies:
            return self.rigid_bodies[name]
        return _strip(name, self.rigid_body_prefix or "") or None

    def body_of_frame(self, frame: str) -> str | None:
        frame = frame.lstrip("/")
        for prefix in self.frame_prefixes:
            if rest := _strip(frame, prefix):
                return rest
        return None

    def body_of_topic(self, topic: str) -> str | None:
        if topic in self.topics:
            return self.topics[topic] or self.name
        if self.topic_prefix:
            for suffix in POSE_TOPIC_SUFFIXES:
                topic = topic.removesuffix(suffix)
            if (topic + "/").startswith(self.topic_prefix):
                return (topic + "/")[len(self.topic_prefix) :].strip("/") or self.name
        return None


@dataclass(frozen=True)
class Manifest:
    """A take's manifest; ``source`` says where it was read from (for error messages)."""

    subjects: tuple[Subject, ...]
    take: str | None = None
    units: str = "m"
    up_axis: str = "z"
    source: str = "<manifest>"
    raw: dict = field(default_factory=dict, compare=False)
    static: str | None = None  #: the take's static trial, as written (relative to the manifest or log)

    def static_path(self, relative_to: str | os.PathLike) -> Path | None:
        """The static trial's path, a relative one taken from the folder of ``relative_to`` (the manifest
        file, or the log the manifest is embedded in)."""
        if self.static is None:
            return None
        path = Path(self.static)
        return path if path.is_absolute() else Path(relative_to).parent / path

    @property
    def metres_per_unit(self) -> float:
        return METRES_PER_UNIT[self.units]

    def subject(self, name: str) -> Subject:
        return next(s for s in self.subjects if s.name == name)

    def assign_marker(self, topic: str, name: str) -> tuple[str, str] | None:
        """(subject, marker label) of a marker named ``name`` on ``topic``; the longest matching prefix wins."""
        hits = [(s.name, m) for s in self.subjects if (m := s.marker(topic, name)) is not None]
        return min(hits, key=lambda h: len(h[1])) if hits else None

    def assign_body(self, kind: str, topic: str, name: str) -> tuple[str, str] | None:
        """(subject, body) of a pose; ``kind`` is "rigid_body", "frame" (tf-like child frame) or "topic"."""
        hits = []
        for s in self.subjects:
            if kind == "rigid_body":
                body = s.body_of_rigid_body(name)
                if body is None and topic in s.topics:  # every rigid body on the subject's topic
                    body = name
            elif kind == "frame":
                body = s.body_of_frame(name)
                if body is None and topic in s.topics:
                    body = s.topics[topic] or s.name
            else:
                body = s.body_of_topic(topic)
            if body is not None:
                hits.append((s.name, body))
        return min(hits, key=lambda h: len(h[1])) if hits else None


def guess_marker(topic: str, name: str) -> tuple[str, str]:
    """Without a manifest: ``subject:marker`` names split at the first colon; unprefixed names are "unlabelled"."""
    subject, sep, marker = name.partition(":")
    return (subject, marker) if sep and subject and marker else ("unlabelled", name)


def guess_body(kind: str, topic: str, name: str) -> tuple[str, str]:
    """Without a manifest: the conventions of :mod:`pipeline.io.mcap_writer` and the drivers it imitates."""
    if kind == "rigid_body":
        subject, sep, body = name.partition(":")
        return (subject, body) if sep and subject and body else (name, name)
    if kind == "frame":
        parts = name.strip("/").split("/")
    else:
        parts = topic.strip("/").split("/")
        if parts and "/" + parts[-1] in POSE_TOPIC_SUFFIXES:
            parts = parts[:-1]
    if parts and parts[0] == "vicon":
        parts = parts[1:]
    if not parts:
        return (name or topic, name or topic)
    return (parts[0], "/".join(parts[1:]) or parts[0])


def _fail(source: str, where: str, message: str) -> InputError:
    return InputError(f"{source}: {where}: {message}")


def _string(value, source: str, where: str, *, optional: bool = False) -> str | None:
    if value is None and optional:
        return None
    if not isinstance(value, str) or not value:
        raise _fail(source, where, f"expected a non-empty string, got {value!r}")
    return value


def _string_map(value, source: str, where: str, *, null_values: bool = False) -> dict:
    if isinstance(value, list):
        value = {v: None if null_values else v for v in value}
    if not isinstance(value, dict):
        raise _fail(source, where, f"expected a mapping (or a list) of names, got {value!r}")
    out = {}
    for k, v in value.items():
        _string(k, source, f"{where} key")
        out[k] = _string(v, source, f"{where}[{k!r}]", optional=null_values)
    return out


def _number(value, source: str, where: str, bounds: tuple[float, float], unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _fail(source, where, f"expected a number ({unit}), got {value!r}")
    if not bounds[0] <= value <= bounds[1]:
        raise _fail(source, where, f"{value:g} {unit} is outside {bounds[0]:g}–{bounds[1]:g} {unit} (a unit mistake?)")
    return float(value)


def _body_fields(raw: dict, source: str, where: str) -> dict:
    body: dict = {}
    if raw.get("stature_m") is not None:
        body["stature_m"] = _number(raw["stature_m"], source, f"{where}.stature_m", STATURE_RANGE_M, "m")
    if raw.get("mass_kg") is not None:
        body["mass_kg"] = _number(raw["mass_kg"], source, f"{where}.mass_kg", MASS_RANGE_KG, "kg")
    lengths = raw.get("segment_lengths")
    if lengths is not None:
        if not isinstance(lengths, dict):
            raise _fail(source, f"{where}.segment_lengths", f"expected a mapping segment -> metres, got {lengths!r}")
        unknown = sorted(set(lengths) - set(LENGTH_KEYS))
        if unknown:
            raise _fail(
                source, f"{where}.segment_lengths.{unknown[0]}", f"unknown segment (known: {', '.join(LENGTH_KEYS)})"
            )
        body["segment_lengths"] = {
            k: _number(v, source, f"{where}.segment_lengths.{k}", SEGMENT_RANGE_M, "m") for k, v in lengths.items()
        }
    return body


def _subject(raw, source: str, where: str) -> Subject:
    if not isinstance(raw, dict):
        raise _fail(source, where, f"expected a mapping with name and role, got {raw!r}")
    unknown = set(raw) - _SUBJECT_KEYS
    if unknown:
        raise _fail(source, f"{where}.{min(unknown)}", f"unknown field (known: {', '.join(sorted(_SUBJECT_KEYS))})")
    name = _string(raw.get("name"), source, f"{where}.name")
    role = raw.get("role")
    if role not in ROLES:
        raise _fail(source, f"{where}.role", f"expected one of {', '.join(ROLES)}, got {role!r}")
    markerset = _string(raw.get("markerset"), source, f"{where}.markerset", optional=True)
    segments = _string_map(raw.get("segments", {}), source, f"{where}.segments")
    body = _body_fields(raw, source, where)
    if "match" not in raw:
        return Subject.by_convention(name, role, markerset, segments, **body)
    match = raw["match"]
    if not isinstance(match, dict) or not match:
        raise _fail(source, f"{where}.match", f"expected a mapping with any of {', '.join(sorted(_MATCH_KEYS))}")
    unknown = set(match) - _MATCH_KEYS
    if unknown:
        raise _fail(source, f"{where}.match.{min(unknown)}", f"unknown field (known: {', '.join(sorted(_MATCH_KEYS))})")
    frames = match.get("frame_prefix", [])
    frames = [frames] if isinstance(frames, str) else frames
    if not isinstance(frames, list):
        raise _fail(source, f"{where}.match.frame_prefix", f"expected a string or a list, got {frames!r}")
    return Subject(
        name=name,
        role=role,
        markerset=markerset,
        segments=segments,
        marker_prefix=_string(match.get("marker_prefix"), source, f"{where}.match.marker_prefix", optional=True),
        rigid_body_prefix=_string(
            match.get("rigid_body_prefix"), source, f"{where}.match.rigid_body_prefix", optional=True
        ),
        rigid_bodies=_string_map(match.get("rigid_bodies", {}), source, f"{where}.match.rigid_bodies"),
        frame_prefixes=tuple(
            _string(f, source, f"{where}.match.frame_prefix[{i}]").lstrip("/") for i, f in enumerate(frames)
        ),
        topics=_string_map(match.get("topics", {}), source, f"{where}.match.topics", null_values=True),
        **body,
    )


def manifest_from_dict(raw, source: str) -> Manifest:
    """Validate a parsed manifest; errors name ``source`` and the field, e.g. ``subjects[1].role``."""
    if not isinstance(raw, dict):
        raise InputError(f"{source}: expected a YAML mapping with take, units, up_axis, subjects")
    unknown = set(raw) - _TOP_KEYS
    if unknown:
        raise _fail(source, min(unknown), f"unknown field (known: {', '.join(sorted(_TOP_KEYS))})")
    take = raw.get("take")
    take = None if take is None else _string(str(take), source, "take")
    units = raw.get("units", "m")
    if units not in METRES_PER_UNIT:
        raise _fail(source, "units", f"expected one of {', '.join(METRES_PER_UNIT)}, got {units!r}")
    up_axis = raw.get("up_axis", "z")
    if up_axis not in UP_AXES:
        raise _fail(source, "up_axis", f"expected one of {', '.join(UP_AXES)}, got {up_axis!r}")
    subjects_raw = raw.get("subjects")
    if not isinstance(subjects_raw, list) or not subjects_raw:
        raise _fail(source, "subjects", f"expected a non-empty list of subjects, got {subjects_raw!r}")
    static = _string(raw.get("static"), source, "static", optional=True)
    subjects = tuple(_subject(s, source, f"subjects[{i}]") for i, s in enumerate(subjects_raw))
    names = [s.name for s in subjects]
    for i, n in enumerate(names):
        if n in names[:i]:
            raise _fail(source, f"subjects[{i}].name", f"{n!r} appears twice")
    return Manifest(subjects=subjects, take=take, units=units, up_axis=up_axis, source=source, raw=raw, static=static)


def load_manifest(path: str | os.PathLike) -> Manifest:
    """Read and validate a take manifest YAML file."""
    path = Path(path)
    return manifest_from_dict(yaml_safe.load(path, "manifest"), str(path))
