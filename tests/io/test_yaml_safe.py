"""Untrusted YAML: aliases are bounded, self-reference and binary files are refused by name."""

from __future__ import annotations

import time

import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from pipeline.errors import InputError
from pipeline.io import yaml_safe


def billion_laughs(levels: int = 9) -> str:
    lines = ['a0: &a0 "lol"']
    for i in range(1, levels + 1):
        lines.append(f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]")
    return "\n".join(lines) + "\n"


def test_a_billion_laughs_document_is_refused_quickly(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text(billion_laughs())
    start = time.perf_counter()
    with pytest.raises(InputError, match="params.yaml: YAML aliases expand to more than 100000 values"):
        yaml_safe.load(path)
    assert time.perf_counter() - start < 5  # measured, not computed: the expansion is never built


def test_a_few_aliases_load_as_usual():
    text = "base: &b {units: mm, up: z}\ntake: {<<: *b, up: y}\nlist: [*b, *b]\n"
    assert yaml_safe.loads(text, "m.yaml") == {
        "base": {"units": "mm", "up": "z"},
        "take": {"units": "mm", "up": "y"},
        "list": [{"units": "mm", "up": "z"}] * 2,
    }
    assert yaml_safe.loads(billion_laughs(4), "x")["a4"][0][0][0] == ["lol"] * 10


def test_an_alias_to_its_own_container_is_refused():
    with pytest.raises(InputError, match="x.yaml: line 1: a YAML alias refers to the node that contains it"):
        yaml_safe.loads("a: &a [1, *a]\n", "x.yaml")


def test_binary_and_malformed_files_name_the_file(tmp_path):
    binary = tmp_path / "m.yaml"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00")
    with pytest.raises(InputError, match="m.yaml: not a text YAML file \\(byte 0"):
        yaml_safe.load(binary)
    broken = tmp_path / "b.yaml"
    broken.write_text("a: [1, 2\nb: 3\n")
    with pytest.raises(InputError, match="b.yaml: not valid YAML: line 2"):
        yaml_safe.load(broken)
    with pytest.raises(InputError, match="is a folder"):
        yaml_safe.load(tmp_path)


@given(
    st.recursive(
        st.none() | st.booleans() | st.integers() | st.text(max_size=5),
        lambda c: st.lists(c, max_size=4) | st.dictionaries(st.text(max_size=4), c, max_size=4),
        max_leaves=30,
    )
)
def test_documents_without_aliases_load_as_safe_load_does(value):
    text = yaml.safe_dump(value)
    assert yaml_safe.loads(text, "x") == yaml.safe_load(text)


def test_manifest_and_params_loaders_refuse_a_billion_laughs(tmp_path):
    from pipeline.io.manifest import load_manifest
    from pipeline.stages.params import resolve

    path = tmp_path / "take.yaml"
    path.write_text(billion_laughs())
    with pytest.raises(InputError, match="take.yaml: YAML aliases expand"):
        load_manifest(path)
    with pytest.raises(InputError, match="take.yaml: YAML aliases expand"):
        resolve({"k": 1}, path, "sample", [])
    with pytest.raises(InputError, match="--set 'k=.*': YAML aliases expand"):
        resolve({"k": 1}, None, "sample", ["k=" + billion_laughs().replace("\n", ", ").join("{}")])
