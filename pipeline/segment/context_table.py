"""Context snapshots: what surrounds a demonstration when it starts.

The context of a demonstration is the passive person's configuration and the object positions at its
first frame (DESIGN.md, "Segmentation and context"), plus both people's segment lengths so the
features can place their bodies. Objects come from the ``bodies`` table (and marker centroids of object
subjects, :func:`marker_centroids`): every rigid body that is not part of a person (a person's bodies are named ``<subject>``, ``<subject>/…``, ``<subject>:…`` or
``<subject>_…``).
"""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pandas as pd

from pipeline.errors import InputError
from pipeline.features.context import Context
from pipeline.human.body import DEFAULT_BODY, Body
from pipeline.human.joints import JOINT_NAMES

BODY_FIELDS: tuple[str, ...] = tuple(f.name for f in fields(Body))
#: an object sample further than this from the requested time does not say where the object is then.
MAX_LAG_NS = 100_000_000


def is_person_body(name: str, people: set[str]) -> bool:
    """Whether a rigid body named ``name`` belongs to one of ``people`` rather than being an object."""
    return any(name == p or name.startswith((f"{p}/", f"{p}:", f"{p}_")) for p in people)


def body_from_lengths(row: pd.Series | dict, prefix: str = "") -> Body:
    """A :class:`Body` from ``<prefix><field>`` entries; a missing mass takes the default."""
    values = {f: float(row[f"{prefix}{f}"]) for f in BODY_FIELDS if f"{prefix}{f}" in row}
    values.setdefault("mass", DEFAULT_BODY.mass)
    return Body(**values)


def object_tracks(bodies: pd.DataFrame, people: set[str], time_ns: np.ndarray) -> tuple[list[str], np.ndarray]:
    """Object names and positions ``(T, M, 3)`` at the times ``time_ns (T,)``: each object's nearest sample.

    ``bodies`` holds one take's rows (``time_ns, [subject,] body, x, y, z``); with a ``subject`` column
    the objects are the subjects that are not people (named by the subject, or ``subject/body`` for an
    object of several bodies), without one the bodies not named after a person. Times farther than
    :data:`MAX_LAG_NS` from any sample of an object are NaN for it.
    """
    time_ns = np.asarray(time_ns, dtype=np.int64)
    if "subject" in bodies.columns:
        subject, body = bodies["subject"].astype(str), bodies["body"].astype(str)
        label = subject.where(subject == body, subject + "/" + body)
        label = label.where(~subject.isin(people))
    else:
        label = bodies["body"].astype(str)
        label = label.where(~label.map(lambda b: is_person_body(b, people)))
    names = sorted(label.dropna().unique())
    tracks = np.full((len(time_ns), len(names), 3), np.nan)
    for k, name in enumerate(names):
        rows = bodies[label == name].sort_values("time_ns")
        t = rows["time_ns"].to_numpy(dtype=np.int64)
        xyz = rows[["x", "y", "z"]].to_numpy(dtype=float)
        i = np.clip(np.searchsorted(t, time_ns), 1, len(t) - 1) if len(t) > 1 else np.zeros(len(time_ns), int)
        if len(t) > 1:
            i = np.where(np.abs(t[i - 1] - time_ns) <= np.abs(t[i] - time_ns), i - 1, i)
        near = np.abs(t[i] - time_ns) <= MAX_LAG_NS
        tracks[near, k] = xyz[i[near]]
    return [str(n) for n in names], tracks


def marker_centroids(markers: pd.DataFrame, people: set[str], source: str) -> pd.DataFrame:
    """Objects tracked by markers as bodies rows (``take, time_ns, subject, body, x, y, z``): per object
    subject and sample time, the centroid of its markers seen then (occluded ones left out)."""
    missing = [c for c in ("take", "time_ns", "subject", "x", "y", "z") if c not in markers.columns]
    if missing:
        raise InputError(f"{source}: missing column(s) {', '.join(missing)}")
    rows = markers[~markers["subject"].astype(str).isin(people)]
    if "occluded" in rows.columns:
        rows = rows[~rows["occluded"].astype(bool)]
    rows = rows.dropna(subset=["x", "y", "z"])
    centroids = rows.groupby(["take", "time_ns", "subject"], as_index=False)[["x", "y", "z"]].mean()
    centroids.insert(3, "body", centroids["subject"])
    return centroids


def context_row(
    passive_q: np.ndarray | None,
    objects: np.ndarray,
    object_names: list[str],
    active_body: Body,
    passive_body: Body | None,
) -> dict[str, float]:
    """One contexts row (without ids): ``passive_<joint>``, ``active_body_<field>``, ``passive_body_<field>``,
    ``obj_<name>_x/y/z``. A reach with no partner has NaN passive entries."""
    row: dict[str, float] = {}
    q = np.full(len(JOINT_NAMES), np.nan) if passive_q is None else np.asarray(passive_q, dtype=float)
    row.update({f"passive_{j}": float(v) for j, v in zip(JOINT_NAMES, q)})
    row.update({f"active_body_{f}": float(getattr(active_body, f)) for f in BODY_FIELDS})
    row.update({f"passive_body_{f}": float(getattr(passive_body, f)) if passive_body else np.nan for f in BODY_FIELDS})
    for name, xyz in zip(object_names, np.asarray(objects, dtype=float).reshape(-1, 3)):
        row.update({f"obj_{name}_{a}": float(v) for a, v in zip("xyz", xyz)})
    return row


def context_objects(row: pd.Series | dict) -> tuple[list[str], np.ndarray]:
    """The object names and positions ``(M, 3)`` of a contexts row; objects not seen (NaN) are left out."""
    names = sorted({k[4:-2] for k in row.keys() if k.startswith("obj_") and k[-2:] in ("_x", "_y", "_z")})  # noqa: SIM118 (a Series iterates values)
    xyz = np.array([[float(row[f"obj_{n}_{a}"]) for a in "xyz"] for n in names]).reshape(-1, 3)
    seen = ~np.isnan(xyz).any(axis=1)
    return [n for n, s in zip(names, seen) if s], xyz[seen]


def context_passive(row: pd.Series | dict) -> tuple[np.ndarray, Body | None]:
    """The passive configuration ``(15,)`` and body of a contexts row (``None`` body without a partner)."""
    q = np.array([float(row[f"passive_{j}"]) for j in JOINT_NAMES])
    body = None if np.isnan(float(row["passive_body_trunk"])) else body_from_lengths(row, "passive_body_")
    return q, body


def contexts_by_demo(contexts: pd.DataFrame, source: str) -> dict[int, Context]:
    """Context per demo id; a demo without a partner gets :meth:`Context.without_partner` (its distance and
    visibility features are not identifiable and read 0)."""
    lengths = [f for f in BODY_FIELDS if f != "mass"]  # a missing mass takes the default
    required = ["demo_id", *(f"passive_{j}" for j in JOINT_NAMES)]
    required += [f"{who}_body_{f}" for who in ("active", "passive") for f in lengths]
    missing = [c for c in required if c not in contexts.columns]
    if missing:
        more = f" (and {len(missing) - 5} more)" if len(missing) > 5 else ""
        raise InputError(f"{source}: missing column(s) {', '.join(missing[:5])}{more}")
    text = [c for c in required if not pd.api.types.is_numeric_dtype(contexts[c])]
    if text:  # a column of strings was a ValueError traceback where a row was first converted
        raise InputError(f"{source}: column {text[0]!r} holds {contexts[text[0]].dtype}, expected numbers")
    out: dict[int, Context] = {}
    for _, row in contexts.iterrows():
        passive_q, passive_body = context_passive(row)
        _, objects = context_objects(row)
        active_body = body_from_lengths(row, "active_body_")
        if passive_body is None or not np.isfinite(passive_q).all():
            out[int(row["demo_id"])] = Context.without_partner(objects, active_body)
            continue
        out[int(row["demo_id"])] = Context(
            passive_q=passive_q, objects=objects, active_body=active_body, passive_body=passive_body
        )
    return out
