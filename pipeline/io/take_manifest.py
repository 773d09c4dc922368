"""The take manifest (``pipeline/schemas/manifest.md``) an import writes into a recording's MCAP: one subject
per marker-label prefix or pose-file subject, with its role, the marker set it matches, and how ingest
recognises its data (``match``: the marker prefix, and the rigid-body names, frame prefix or topics of the pose
family written); units are always metres (the readers convert)."""

from __future__ import annotations

from pipeline.io.lab_recording import Recording
from pipeline.io.subject_roles import guess_markerset


def _pose_match(subject: str, bodies: list[str], poses_as: str) -> dict:
    """How ingest finds ``subject``'s bodies in the pose family ``poses_as`` (the writer's naming)."""
    if poses_as in ("mocap4r2_rigidbodies", "mocap_msgs_rigidbodies"):
        return {"rigid_bodies": [subject]} if bodies == [subject] else {"rigid_body_prefix": f"{subject}:"}
    if poses_as in ("tf", "transform_stamped"):
        return {"frame_prefix": f"vicon/{subject}/"}
    if poses_as == "foxglove_frame_transform":
        return {"frame_prefix": f"{subject}/"}
    suffix = {"pose_stamped": "pose", "foxglove_poses_in_frame": "poses"}[poses_as]
    return {"topics": {f"/{subject}/{body}/{suffix}": body for body in bodies}}


def take_manifest(
    recording: Recording,
    take: str,
    up_axis: str,
    roles: dict[str, str],
    poses_as: str,
    static: str | None = None,
    participants: dict[str, dict] | None = None,
) -> dict:
    """The take manifest (``pipeline/schemas/manifest.md``) of ``recording`` as written to MCAP by this import;
    ``static`` is the static trial's path relative to the log, ``participants`` the persons' body fields."""
    markers: dict[str, list[str]] = {}
    for stream in recording.markers:
        markers.setdefault(stream.subject, []).extend(stream.names)
    bodies: dict[str, list[str]] = {}
    for pose in recording.poses:
        bodies.setdefault(pose.subject, []).append(pose.body)
    subjects = []
    for name in dict.fromkeys([*markers, *bodies]):
        entry: dict = {"name": name, "role": roles[name]}
        if roles[name] == "person" and (markerset := guess_markerset({*markers.get(name, []), *bodies.get(name, [])})):
            entry["markerset"] = markerset
        match = {"marker_prefix": f"{name}:"} if name in markers else {}
        if name in bodies:
            match |= _pose_match(name, bodies[name], poses_as)
        if roles[name] == "person" and participants and name in participants:
            entry |= participants[name]
        entry["match"] = match
        subjects.append(entry)
    manifest = {"take": take, "units": "m", "up_axis": up_axis, "subjects": subjects}
    if static is not None:
        manifest["static"] = static
    return manifest
