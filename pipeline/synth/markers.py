"""The marker set synthetic sessions use when no named set is asked for: skin markers near the model's points.

Written in the format of ``pipeline/schemas/markersets/*.yaml`` (``pipeline.human.markersets``): each marker rides a
model segment at an offset that scales with the segment lengths, a few centimetres off the joint centre
as a skin marker sits. Three or more markers per moving segment keep the retargeting well posed.
"""

from __future__ import annotations

from pipeline.human.markersets import MarkerSet, parse_markerset

#: offsets in the segment's joint frame (x forward, y left, z up at q = 0 with the arm hanging).
MODEL_POINT_MARKERS = {
    "name": "synth_model_points",
    "description": "skin markers a few cm off the 15-DoF model's points (synthetic sessions)",
    "markers": {
        "RASI": {"segment": "pelvis", "offset": [0.10, -0.12, 0.0]},
        "LASI": {"segment": "pelvis", "offset": [0.10, 0.12, 0.0], "mirror": "RASI"},
        "SACR": {"segment": "pelvis", "offset": [-0.10, 0.0, 0.02]},
        "STRN": {"segment": "thorax", "offset": [0.10, 0.0, 0.0], "at": {"trunk": [0, 0, 0.7]}},
        "C7": {"segment": "thorax", "offset": [-0.08, 0.0, 0.0], "at": {"trunk": [0, 0, 1.0]}},
        "T10": {"segment": "thorax", "offset": [-0.10, 0.0, 0.0], "at": {"trunk": [0, 0, 0.5]}},
        "RSHO": {
            "segment": "thorax",
            "offset": [0.0, 0.0, 0.04],
            "at": {"trunk": [0, 0, 1], "shoulder_width": [0, -0.5, 0]},
        },
        "LSHO": {
            "segment": "thorax",
            "offset": [0.0, 0.0, 0.04],
            "at": {"trunk": [0, 0, 1], "shoulder_width": [0, 0.5, 0]},
            "mirror": "RSHO",
        },
        "HEAD": {"segment": "head", "offset": [0.0, 0.0, 0.10], "at": {"trunk": [0, 0, 1], "neck": [0, 0, 1]}},
        "FHEAD": {"segment": "head", "offset": [0.09, 0.0, 0.04], "at": {"trunk": [0, 0, 1], "neck": [0, 0, 1]}},
        "RUPA": {"segment": "upper_arm", "offset": [0.0, -0.05, 0.0], "at": {"upper_arm": [0, 0, -0.5]}},
        "RELB": {"segment": "upper_arm", "offset": [0.0, -0.04, 0.0], "at": {"upper_arm": [0, 0, -1]}},
        "RELM": {"segment": "upper_arm", "offset": [0.0, 0.04, 0.0], "at": {"upper_arm": [0, 0, -1]}},
        "RFRM": {"segment": "forearm", "offset": [0.03, -0.03, 0.0], "at": {"forearm": [0, 0, -0.5]}},
        "RWRA": {"segment": "forearm", "offset": [0.0, -0.03, 0.0], "at": {"forearm": [0, 0, -1]}},
        "RWRB": {"segment": "forearm", "offset": [0.0, 0.03, 0.0], "at": {"forearm": [0, 0, -1]}},
        "RFIN": {"segment": "hand", "offset": [0.0, 0.0, -0.01], "at": {"hand": [0, 0, -1]}},
        "RHND": {"segment": "hand", "offset": [0.03, 0.0, 0.0], "at": {"hand": [0, 0, -0.5]}},
        "LELB": {
            "segment": "thorax",
            "offset": [0.0, 0.04, 0.0],
            "at": {"trunk": [0, 0, 1], "shoulder_width": [0, 0.5, 0], "upper_arm": [0, 0, -1]},
            "mirror": "RELB",
        },
        "LWRA": {
            "segment": "thorax",
            "offset": [0.0, 0.03, 0.0],
            "at": {"trunk": [0, 0, 1], "shoulder_width": [0, 0.5, 0], "upper_arm": [0, 0, -1], "forearm": [0, 0, -1]},
            "mirror": "RWRA",
        },
    },
}


def model_point_markers() -> MarkerSet:
    return parse_markerset(MODEL_POINT_MARKERS, "pipeline.synth.markers.MODEL_POINT_MARKERS")
