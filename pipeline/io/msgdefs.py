"""The message definitions this project reads and writes, as MCAP schema text.

ROS 2 schemas are `ros2msg` text: the top-level definition followed by one ``MSG: pkg/Type`` block per
dependent type, separated by a line of ``=`` (what rosbag2 and mcap_ros2 expect). The mocap4r2 texts follow
MOCAP4ROS2-Project/mocap4r2_msgs (Marker with ``id_type``, ``marker_index``, ``marker_name``); the older
``mocap_msgs`` package has the same layout under the old name. Foxglove schemas are JSON Schema.
"""

from __future__ import annotations

import json

_SEPARATOR = "=" * 80

_ROS2_TYPES: dict[str, str] = {
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec\n",
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
    "geometry_msgs/Point": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Quaternion": "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
    "geometry_msgs/Pose": "Point position\nQuaternion orientation\n",
    "geometry_msgs/Transform": "Vector3 translation\nQuaternion rotation\n",
    "geometry_msgs/PoseStamped": "std_msgs/Header header\nPose pose\n",
    "geometry_msgs/TransformStamped": "std_msgs/Header header\nstring child_frame_id\nTransform transform\n",
    "tf2_msgs/TFMessage": "geometry_msgs/TransformStamped[] transforms\n",
}
for _pkg in ("mocap4r2_msgs", "mocap_msgs"):
    _ROS2_TYPES[f"{_pkg}/Marker"] = (
        "int8 USE_NAME=0\nint8 USE_INDEX=1\nint8 USE_BOTH=2\n\n"
        "int8 id_type\nint32 marker_index\nstring marker_name\ngeometry_msgs/Point translation\n"
    )
    _ROS2_TYPES[f"{_pkg}/Markers"] = f"std_msgs/Header header\nuint32 frame_number\n{_pkg}/Marker[] markers\n"
    _ROS2_TYPES[f"{_pkg}/RigidBody"] = f"string rigid_body_name\n{_pkg}/Marker[] markers\ngeometry_msgs/Pose pose\n"
    _ROS2_TYPES[f"{_pkg}/RigidBodies"] = (
        f"std_msgs/Header header\nuint32 frame_number\n{_pkg}/RigidBody[] rigidbodies\n"
    )

_DEPENDENCIES: dict[str, list[str]] = {
    "std_msgs/Header": ["builtin_interfaces/Time"],
    "geometry_msgs/Pose": ["geometry_msgs/Point", "geometry_msgs/Quaternion"],
    "geometry_msgs/Transform": ["geometry_msgs/Vector3", "geometry_msgs/Quaternion"],
    "geometry_msgs/PoseStamped": ["std_msgs/Header", "geometry_msgs/Pose"],
    "geometry_msgs/TransformStamped": ["std_msgs/Header", "geometry_msgs/Transform"],
    "tf2_msgs/TFMessage": ["geometry_msgs/TransformStamped"],
}
for _pkg in ("mocap4r2_msgs", "mocap_msgs"):
    _DEPENDENCIES[f"{_pkg}/Marker"] = ["geometry_msgs/Point"]
    _DEPENDENCIES[f"{_pkg}/Markers"] = ["std_msgs/Header", f"{_pkg}/Marker"]
    _DEPENDENCIES[f"{_pkg}/RigidBody"] = [f"{_pkg}/Marker", "geometry_msgs/Pose"]
    _DEPENDENCIES[f"{_pkg}/RigidBodies"] = ["std_msgs/Header", f"{_pkg}/RigidBody"]


def _closure(short_name: str) -> list[str]:
    """Dependent types of ``short_name`` in depth-first order, each once."""
    seen: list[str] = []

    def visit(name: str) -> None:
        for dep in _DEPENDENCIES.get(name, []):
            if dep not in seen:
                seen.append(dep)
                visit(dep)

    visit(short_name)
    return seen


def ros2_msgdef(schema_name: str) -> str:
    """Full ``ros2msg`` text of ``schema_name`` (e.g. ``"mocap4r2_msgs/msg/Markers"``) with its MSG: blocks."""
    pkg, _, msg = schema_name.split("/")
    short = f"{pkg}/{msg}"
    blocks = [_ROS2_TYPES[short]]
    blocks += [f"{_SEPARATOR}\nMSG: {dep}\n{_ROS2_TYPES[dep]}" for dep in _closure(short)]
    return "\n".join(blocks)


_TIME = {
    "type": "object",
    "title": "time",
    "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
    },
}
_VECTOR3 = {
    "title": "foxglove.Vector3",
    "type": "object",
    "properties": {k: {"type": "number"} for k in "xyz"},
}
_QUATERNION = {
    "title": "foxglove.Quaternion",
    "type": "object",
    "properties": {k: {"type": "number"} for k in "xyzw"},
}

JSON_SCHEMAS: dict[str, dict] = {
    "foxglove.FrameTransform": {
        "title": "foxglove.FrameTransform",
        "description": "A transform between two reference frames in 3D space",
        "type": "object",
        "properties": {
            "timestamp": _TIME,
            "parent_frame_id": {"type": "string"},
            "child_frame_id": {"type": "string"},
            "translation": _VECTOR3,
            "rotation": _QUATERNION,
        },
    },
    "foxglove.PosesInFrame": {
        "title": "foxglove.PosesInFrame",
        "description": "An array of timestamped poses for an object or reference frame in 3D space",
        "type": "object",
        "properties": {
            "timestamp": _TIME,
            "frame_id": {"type": "string"},
            "poses": {
                "type": "array",
                "items": {
                    "title": "foxglove.Pose",
                    "type": "object",
                    "properties": {"position": _VECTOR3, "orientation": _QUATERNION},
                },
            },
        },
    },
}


def json_schema(schema_name: str) -> bytes:
    """JSON Schema text of a Foxglove schema, as stored in an MCAP Schema record."""
    return json.dumps(JSON_SCHEMAS[schema_name], indent=2).encode()
