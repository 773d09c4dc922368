"""Retarget's per-subject options: a misspelt subject or a bad value is refused by name, not ignored."""

from __future__ import annotations

import argparse

import pytest

from pipeline.errors import InputError
from pipeline.io.manifest import manifest_from_dict
from pipeline.stages.retarget import subject_specs

MANIFEST = manifest_from_dict(
    {
        "subjects": [
            {"name": "alice", "role": "person"},
            {"name": "bob", "role": "person"},
            {"name": "box", "role": "object"},
        ]
    },
    "take.yaml",
)


def _args(**options) -> argparse.Namespace:
    return argparse.Namespace(**{"side": [], "markerset": [], "stature": [], "calibration": [], **options})


@pytest.mark.parametrize(
    "options, match",
    [
        (
            {"stature": ["alcie=1.7"]},
            "--stature alcie=1.7: no person 'alcie' in the manifest \\(persons: alice, bob\\)",
        ),
        ({"side": ["box=left"]}, "--side box=left: no person 'box' in the manifest"),
        ({"side": ["alice=up"]}, "--side alice=up: expected one of right, left, auto"),
        ({"stature": ["alice=tall"]}, "--stature alice=tall: expected a stature in metres in \\[0.5, 2.5\\]"),
        ({"stature": ["alice=175"]}, "--stature alice=175: expected a stature in metres"),
        ({"calibration": ["bob=3:1"]}, "--calibration bob=3:1: expected START_S:END_S with 0 <= START_S < END_S"),
        ({"calibration": ["bob=a:b"]}, "--calibration bob=a:b: expected START_S:END_S"),
    ],
)
def test_bad_subject_options_are_refused_by_name(options, match):
    with pytest.raises(InputError, match=match):
        subject_specs(MANIFEST, _args(**options))


def test_good_subject_options_are_applied():
    specs = subject_specs(MANIFEST, _args(side=["bob=left"], stature=["alice=1.62"], calibration=["alice=0.5:2"]))
    assert specs["bob"].side == "left" and specs["alice"].stature == 1.62
    assert specs["alice"].calibration_ns == (500_000_000, 2_000_000_000)


def test_without_a_manifest_any_subject_name_is_taken():
    assert subject_specs(None, _args(side=["carol=right"]))["carol"].side == "right"
