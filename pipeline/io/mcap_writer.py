"""Write a :class:`~pipeline.io.lab_recording.Recording` to MCAP in the message families mocap setups record.

Markers of every stream go out together, one ``Markers`` message per frame time on ``/markers``, each
marker named ``<subject>:<name>``; an occluded (NaN) marker is left out of its frame, as a live driver would.
Poses go out in one of these families (topic and naming as the drivers that publish them):

- ``mocap4r2_rigidbodies`` / ``mocap_msgs_rigidbodies``: ``/rigid_bodies``, one RigidBodies message per frame,
  ``rigid_body_name = <subject>:<body>``;
- ``tf``: ``/tf``, one TFMessage per frame, ``child_frame_id = vicon/<subject>/<body>`` (vicon_bridge);
- ``transform_stamped``: topic ``/vicon/<subject>/<body>``, ``child_frame_id = vicon/<subject>/<body>`` (vicon_bridge);
- ``pose_stamped``: topic ``/<subject>/<body>/pose``;
- ``foxglove_frame_transform``: ``/frame_transforms`` (JSON), ``child_frame_id = <subject>/<body>``;
- ``foxglove_poses_in_frame``: topic ``/<subject>/<body>/poses`` (JSON), one pose per message.

A body that is its own subject (an object: ``subject == body``) is named by the subject alone where the
family uses one name (``rigid_body_name = box``). Parent frame: ``world``. Log time and header stamps are
``start_ns + time_ns``. The take manifest, if given, is stored as the metadata record ``mocap-ioc/manifest``
(YAML under key ``yaml``); the recording's source and metadata as ``mocap-ioc/recording``.
"""

from __future__ import annotations

import heapq
import json
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Literal

import numpy as np
import yaml
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import CompressionType, Writer
from mcap_ros2._dynamic import serialize_dynamic

from pipeline.errors import InputError
from pipeline.io.lab_recording import PoseStream, Recording
from pipeline.io.markers_cdr import MarkersEncoder
from pipeline.io.message_schemas import MANIFEST_METADATA, MARKERS_SCHEMA, POSES_SCHEMA, RECORDING_METADATA
from pipeline.io.msgdefs import json_schema, ros2_msgdef

WORLD_FRAME = "world"

MarkersAs = Literal["mocap4r2", "mocap_msgs"]
PosesAs = Literal[
    "mocap4r2_rigidbodies",
    "mocap_msgs_rigidbodies",
    "tf",
    "pose_stamped",
    "transform_stamped",
    "foxglove_frame_transform",
    "foxglove_poses_in_frame",
]

# (log_time, tie-breaker, topic, schema name, payload)
_Event = tuple[int, int, str, str, bytes]


def body_name(stream: PoseStream) -> str:
    """One-word name of a body: ``<subject>:<body>``, or the subject alone for an object."""
    return stream.subject if stream.body == stream.subject else f"{stream.subject}:{stream.body}"


def tf_frame(stream: PoseStream) -> str:
    """vicon_bridge-style frame of a body: ``vicon/<subject>/<body>``."""
    return f"vicon/{stream.subject}/{stream.body}"


def _stamp(t: int) -> dict:
    sec, nanosec = divmod(int(t), 1_000_000_000)
    return {"sec": sec, "nanosec": nanosec}


def _header(t: int) -> dict:
    return {"stamp": _stamp(t), "frame_id": WORLD_FRAME}


def _pose(stream: PoseStream, i: int) -> tuple[dict, dict]:
    p, q = stream.position[i], stream.quaternion[i]
    return (
        {"x": float(p[0]), "y": float(p[1]), "z": float(p[2])},
        {"x": float(q[0]), "y": float(q[1]), "z": float(q[2]), "w": float(q[3])},
    )


def _valid(stream: PoseStream) -> np.ndarray:
    return ~(np.isnan(stream.position).any(axis=1) | np.isnan(stream.quaternion).any(axis=1))


def _marker_events(recording: Recording, schema: str, start_ns: int) -> Iterator[_Event]:
    streams = [s for s in recording.markers if s.names]
    if not streams:
        return
    names = [f"{s.subject}:{n}" for s in streams for n in s.names]
    times = np.unique(np.concatenate([np.asarray(s.time_ns, np.int64) for s in streams]))
    # Each stream's rows placed on the union of frame times; a stream without that time is occluded there.
    xyz = np.full((times.size, len(names), 3), np.nan)
    col = 0
    for s in streams:
        rows = np.searchsorted(times, np.asarray(s.time_ns, np.int64))
        xyz[rows, col : col + len(s.names)] = s.xyz
        col += len(s.names)
    encoder = MarkersEncoder(names, WORLD_FRAME)
    for frame, t in enumerate(times):
        stamp = start_ns + int(t)
        yield stamp, 0, "/markers", schema, encoder.encode(stamp, frame, xyz[frame])


def _per_frame_pose_messages(recording: Recording, poses_as: str, start_ns: int, encode) -> Iterator[_Event]:
    """Families that carry every body of one frame time in one message."""
    streams = recording.poses
    if not streams:
        return
    valid = [_valid(s) for s in streams]
    times = np.unique(np.concatenate([np.asarray(s.time_ns, np.int64) for s in streams]))
    lookup = [dict(zip(np.asarray(s.time_ns, np.int64).tolist(), range(len(s.time_ns)))) for s in streams]
    schema = POSES_SCHEMA[poses_as]
    for frame, t in enumerate(times.tolist()):
        stamp = start_ns + t
        present = [(s, lookup[k][t]) for k, s in enumerate(streams) if t in lookup[k] and valid[k][lookup[k][t]]]
        if poses_as in ("mocap4r2_rigidbodies", "mocap_msgs_rigidbodies"):
            bodies = []
            for s, i in present:
                position, orientation = _pose(s, i)
                bodies.append(
                    {
                        "rigid_body_name": body_name(s),
                        "markers": [],
                        "pose": {"position": position, "orientation": orientation},
                    }
                )
            msg = {"header": _header(stamp), "frame_number": frame, "rigidbodies": bodies}
            yield stamp, 1, "/rigid_bodies", schema, encode(schema, msg)
        elif poses_as == "tf":
            transforms = []
            for s, i in present:
                translation, rotation = _pose(s, i)
                transforms.append(
                    {
                        "header": _header(stamp),
                        "child_frame_id": tf_frame(s),
                        "transform": {"translation": translation, "rotation": rotation},
                    }
                )
            yield stamp, 1, "/tf", schema, encode(schema, {"transforms": transforms})
        elif poses_as == "foxglove_frame_transform":
            for s, i in present:
                translation, rotation = _pose(s, i)
                msg = {
                    "timestamp": {"sec": stamp // 1_000_000_000, "nsec": stamp % 1_000_000_000},
                    "parent_frame_id": WORLD_FRAME,
                    "child_frame_id": f"{s.subject}/{s.body}",
                    "translation": translation,
                    "rotation": rotation,
                }
                yield stamp, 1, "/frame_transforms", schema, json.dumps(msg).encode()


def _per_body_pose_messages(stream: PoseStream, poses_as: str, start_ns: int, encode) -> Iterator[_Event]:
    """Families with one topic per body."""
    schema = POSES_SCHEMA[poses_as]
    valid = _valid(stream)
    for i, t in enumerate(np.asarray(stream.time_ns, np.int64).tolist()):
        if not valid[i]:
            continue
        stamp = start_ns + t
        position, orientation = _pose(stream, i)
        if poses_as == "pose_stamped":
            topic = f"/{stream.subject}/{stream.body}/pose"
            data = encode(
                schema, {"header": _header(stamp), "pose": {"position": position, "orientation": orientation}}
            )
        elif poses_as == "transform_stamped":
            topic = f"/{tf_frame(stream)}"
            data = encode(
                schema,
                {
                    "header": _header(stamp),
                    "child_frame_id": tf_frame(stream),
                    "transform": {"translation": position, "rotation": orientation},
                },
            )
        else:  # foxglove_poses_in_frame
            topic = f"/{stream.subject}/{stream.body}/poses"
            data = json.dumps(
                {
                    "timestamp": {"sec": stamp // 1_000_000_000, "nsec": stamp % 1_000_000_000},
                    "frame_id": WORLD_FRAME,
                    "poses": [{"position": position, "orientation": orientation}],
                }
            ).encode()
        yield stamp, 1, topic, schema, data


class _CdrEncoders:
    def __init__(self) -> None:
        self._by_schema: dict[str, object] = {}

    def __call__(self, schema: str, msg: dict) -> bytes:
        encoder = self._by_schema.get(schema)
        if encoder is None:
            encoder = self._by_schema[schema] = serialize_dynamic(schema, ros2_msgdef(schema))[schema]
        return encoder(msg)


# Header stamps hold int32 seconds.
_LAST_STAMP_NS = (2**31 - 1) * 10**9


def _check_times(recording: Recording, what: str, time_ns: np.ndarray, start_ns: int) -> None:
    """Frames at one time would be written as one message (the others lost); a stamp out of range would wrap."""
    t = np.asarray(time_ns, np.int64)
    bad = (t < -start_ns) | (t > _LAST_STAMP_NS - start_ns)
    bad[1:] |= t[1:] <= t[:-1]
    if bad.any():
        i = int(np.argmax(bad))
        in_order = i == 0 or t[i] > t[i - 1]
        problem = "is out of range" if in_order else "does not follow the frame before"
        raise InputError(
            f"{recording.source}: {what}: frame {i} at {t[i]} ns {problem} "
            "(a time column or frame rate that is wrong or out of range)"
        )


def _check_shapes(recording: Recording, start_ns: int) -> None:
    for s in recording.markers:
        _check_times(recording, f"markers of {s.subject!r}", s.time_ns, start_ns)
        f = len(s.time_ns)
        if np.shape(s.xyz) != (f, len(s.names), 3):
            raise InputError(
                f"{recording.source}: markers of {s.subject!r}: xyz has shape {np.shape(s.xyz)}, "
                f"expected (frames, markers, 3) = ({f}, {len(s.names)}, 3)"
            )
    for s in recording.poses:
        _check_times(recording, f"pose of {s.subject!r}/{s.body!r}", s.time_ns, start_ns)
        f = len(s.time_ns)
        if np.shape(s.position) != (f, 3) or np.shape(s.quaternion) != (f, 4):
            raise InputError(
                f"{recording.source}: pose of {s.subject!r}/{s.body!r}: position {np.shape(s.position)} "
                f"and quaternion {np.shape(s.quaternion)}, expected ({f}, 3) and ({f}, 4)"
            )


def write_recording(
    recording: Recording,
    path: str | os.PathLike,
    *,
    markers_as: MarkersAs = "mocap4r2",
    poses_as: PosesAs = "mocap4r2_rigidbodies",
    manifest: dict | None = None,
    start_ns: int = 0,
    chunk_size: int = 1 << 20,
    compression: Literal["zstd", "lz4", "none"] = "zstd",
) -> Path:
    """Write ``recording`` to ``path`` atomically (a temp file beside it, then renamed) and return the path."""
    if markers_as not in MARKERS_SCHEMA:
        raise ValueError(f"markers_as={markers_as!r}: expected one of {sorted(MARKERS_SCHEMA)}")
    if poses_as not in POSES_SCHEMA:
        raise ValueError(f"poses_as={poses_as!r}: expected one of {sorted(POSES_SCHEMA)}")
    _check_shapes(recording, start_ns)
    path = Path(path)
    encode = _CdrEncoders()
    sources: list[Iterator[_Event]] = [_marker_events(recording, MARKERS_SCHEMA[markers_as], start_ns)]
    if poses_as in ("pose_stamped", "transform_stamped", "foxglove_poses_in_frame"):
        sources += [_per_body_pose_messages(s, poses_as, start_ns, encode) for s in recording.poses]
    else:
        sources.append(_per_frame_pose_messages(recording, poses_as, start_ns, encode))

    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            writer = Writer(f, chunk_size=chunk_size, compression=CompressionType[compression.upper()])
            writer.start(profile="ros2", library="mocap-ioc")
            # Metadata first, so that a log cut short still says what it is.
            if manifest is not None:
                writer.add_metadata(MANIFEST_METADATA, {"yaml": yaml.safe_dump(manifest, sort_keys=False)})
            writer.add_metadata(
                RECORDING_METADATA, {"source": recording.source, **{k: str(v) for k, v in recording.metadata.items()}}
            )
            schema_ids: dict[str, int] = {}
            channel_ids: dict[str, int] = {}
            for t, _, topic, schema, data in heapq.merge(*sources, key=lambda e: (e[0], e[1])):
                if topic not in channel_ids:
                    if schema not in schema_ids:
                        if schema.startswith("foxglove."):
                            schema_ids[schema] = writer.register_schema(
                                schema, SchemaEncoding.JSONSchema, json_schema(schema)
                            )
                        else:
                            schema_ids[schema] = writer.register_schema(
                                schema, SchemaEncoding.ROS2, ros2_msgdef(schema).encode()
                            )
                    encoding = MessageEncoding.JSON if schema.startswith("foxglove.") else MessageEncoding.CDR
                    channel_ids[topic] = writer.register_channel(topic, encoding, schema_ids[schema])
                writer.add_message(channel_ids[topic], log_time=t, data=data, publish_time=t)
            writer.finish()
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
