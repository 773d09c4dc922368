"""Who is who in a lab recording: a subject for unprefixed markers, each subject's role, a person's marker set.

A subject is an ``object`` when its name says so (``boite``, ``baton``, ``box``, …), when it is a single rigid
body named like its subject (the KTH ``baton_pose_saved.csv``), or when it has at least three markers whose
pairwise distances stay within ``RIGID_TOLERANCE_M`` over the take (a rigid object; the Vicon box's 8 markers
vary by 0.4 mm, a person's by tens of centimetres); otherwise a ``person``. A person's marker set is the one in
``pipeline/schemas/markersets/`` whose names are nearly all (``MARKERSET_COVERAGE``) present.
"""

from __future__ import annotations

import re
from functools import cache

import numpy as np

from pipeline.io.lab_recording import MarkerStream, Recording

RIGID_TOLERANCE_M = 0.005
MARKERSET_COVERAGE = 0.9
UNPREFIXED_SUBJECT = "subject"
OBJECT_NAMES = re.compile(r"^(boite|box|baton|cup|mug|bottle|table|tray|cube|ball|tool|object|obj)\d*$", re.IGNORECASE)


def name_unprefixed(recording: Recording, subject: str = UNPREFIXED_SUBJECT) -> None:
    """Give markers without a subject prefix a subject: ``<object>_<name>`` (``boite_gauche_ext``, as a TRC
    export flattens ``boite:gauche_ext``) goes to that object, the rest to ``subject``."""
    streams = []
    for stream in recording.markers:
        if stream.subject != "":
            streams.append(stream)
            continue
        groups: dict[str, list[tuple[int, str]]] = {}
        for i, name in enumerate(stream.names):
            head, sep, rest = name.partition("_")
            owner = head if sep and rest and OBJECT_NAMES.match(head) else subject
            groups.setdefault(owner, []).append((i, rest if owner != subject else name))
        for owner, members in groups.items():
            columns = [i for i, _ in members]
            streams.append(MarkerStream(owner, [n for _, n in members], stream.time_ns, stream.xyz[:, columns]))
    recording.markers = streams


def is_rigid(stream: MarkerStream, tolerance_m: float = RIGID_TOLERANCE_M) -> bool:
    """At least three markers whose pairwise distances vary by less than ``tolerance_m`` (std over frames)."""
    if len(stream.names) < 3:
        return False
    xyz = stream.xyz[:: max(1, len(stream.xyz) // 500)]  # a few hundred frames tell rigid from not
    distances = np.linalg.norm(xyz[:, :, None] - xyz[:, None], axis=-1)  # (F, M, M)
    seen = ~np.isnan(distances)
    if seen.sum(axis=0).min() < 2:
        return False
    return bool(np.nanmax(np.nanstd(distances, axis=0)) < tolerance_m)


def subject_roles(recording: Recording) -> dict[str, str]:
    """``person`` or ``object`` per subject (see the module docstring)."""
    roles: dict[str, str] = {}
    for stream in recording.markers:
        rigid = OBJECT_NAMES.match(stream.subject) or is_rigid(stream)
        roles[stream.subject] = "object" if rigid else "person"
    bodies: dict[str, list[str]] = {}
    for pose in recording.poses:
        bodies.setdefault(pose.subject, []).append(pose.body)
    for subject, names in bodies.items():
        own_body = names == [subject]
        roles[subject] = "object" if OBJECT_NAMES.match(subject) or own_body else "person"
    return roles


@cache
def _markerset_names(set_name: str) -> tuple[str, ...]:
    from pipeline.human.markersets import load_markerset

    # parsing the YAML is most of a small file's import time; a folder of trials asks for every set per trial
    markerset = load_markerset(set_name)
    return tuple(spec.name for spec in (*markerset.markers, *markerset.bodies))


def guess_markerset(names: set[str]) -> str | None:
    """The marker set in ``pipeline/schemas/markersets/`` whose markers and bodies are (nearly) all in ``names``;
    the largest such set when several are."""
    from pipeline.human.markersets import available_markersets

    best, best_size = None, 0
    for set_name in available_markersets():
        wanted = _markerset_names(set_name)
        found = sum(name in names for name in wanted)
        if found >= MARKERSET_COVERAGE * len(wanted) and len(wanted) > best_size:
            best, best_size = set_name, len(wanted)
    return best
