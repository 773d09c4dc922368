import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from pipeline.errors import InputError
from pipeline.io.c3d import read_c3d
from pipeline.io.trc import read_trc
from tests.conftest import SHARED_REAL, needs_shared

needs_real = needs_shared()


def _trc_text(names, xyz, sep="\t", units="mm", rate=100.0, num_frames=None):
    """A TRC file as OpenSim writes it; ``xyz`` is (F, M, 3), NaN written as an empty cell."""
    f = len(xyz)
    lines = [
        sep.join(["PathFileType", "4", "(X/Y/Z)", "t.trc"]),
        sep.join(["DataRate", "CameraRate", "NumFrames", "NumMarkers", "Units", "OrigDataRate"]),
        sep.join(
            [f"{rate:g}", f"{rate:g}", str(f if num_frames is None else num_frames), str(len(names)), units, "100"]
        ),
        sep.join(["Frame#", "Time"] + [c for n in names for c in (n, "", "")]),
        sep.join(["", ""] + [f"{a}{i + 1}" for i in range(len(names)) for a in "XYZ"]),
        "",
    ]
    for k in range(f):
        cells = ["" if np.isnan(v) else repr(float(v)) for v in xyz[k].ravel()]
        lines.append(sep.join([str(k + 1), f"{k / rate:.6f}"] + cells))
    return "\n".join(lines) + "\n"


@needs_real
def test_thoracoscapular_tab_separated():
    recording = read_trc(SHARED_REAL / "rmr_thoracoscapular_FLX01.trc")
    assert recording.warnings == []
    (stream,) = recording.markers
    assert stream.names == ["gu", "centelbow", "EpL", "centpxt8", "centijc7", "ij", "ts", "aa", "ai"]
    assert stream.xyz.shape == (794, 9, 3)
    assert_array_equal(stream.time_ns[:2], [0, 10_000_000])
    assert stream.time_ns[-1] == 7_930_000_000
    assert_allclose(stream.xyz[0, 0], [-0.080285, -0.017057, 0.166835])  # first gu row, mm → m
    humerus = np.linalg.norm(stream.xyz[:, 0] - stream.xyz[:, 1], axis=1)  # glenohumeral centre to elbow
    assert 0.2 < np.median(humerus) < 0.35
    assert not np.isnan(stream.xyz).any()


@needs_real
def test_truncated_comma_separated_reads_what_is_there_and_counts_the_missing_frames():
    recording = read_trc(SHARED_REAL / "pyomeca_markers_truncated.trc")
    (stream,) = recording.markers
    assert stream.xyz.shape == (93, 51, 3)
    (warning,) = recording.warnings
    assert "559 frames missing" in warning and "652" in warning
    vicon = next(m for m in read_c3d(SHARED_REAL / "pyomeca_markers_analogs.c3d").markers if m.subject == "Daphnee")
    assert set(stream.names[:43]) == set(vicon.names)  # "same marker set as the C3D"
    i, j = stream.names.index("STYLr"), stream.names.index("STYLu")
    assert 0.03 < np.median(np.linalg.norm(stream.xyz[:, i] - stream.xyz[:, j], axis=1)) < 0.08


@settings(max_examples=25, deadline=None)
@given(
    frames=st.integers(1, 6),
    markers=st.integers(1, 4),
    sep=st.sampled_from(["\t", ","]),
    seed=st.integers(0, 2**31),
)
def test_written_markers_read_back_in_metres(tmp_path_factory, frames, markers, sep, seed):
    rng = np.random.default_rng(seed)
    xyz = rng.uniform(-2000, 2000, (frames, markers, 3)).round(3)
    xyz[rng.random((frames, markers)) < 0.2] = np.nan
    path = tmp_path_factory.mktemp("trc") / "t.trc"
    path.write_text(_trc_text([f"m{i}" for i in range(markers)], xyz, sep=sep))
    (stream,) = read_trc(path).markers
    assert_allclose(stream.xyz, xyz / 1000, equal_nan=True)
    assert_array_equal(stream.time_ns, np.round(np.arange(frames) * 1e7).astype(np.int64))


def test_prefixed_names_split_into_subjects(tmp_path):
    path = tmp_path / "t.trc"
    path.write_text(_trc_text(["P:a", "P:b", "box:c"], np.ones((2, 3, 3)), units="m"))
    assert [(m.subject, m.names) for m in read_trc(path).markers] == [("P", ["a", "b"]), ("box", ["c"])]


def test_row_cut_mid_way_is_dropped_and_counted(tmp_path):
    text = _trc_text(["a", "b"], np.ones((3, 2, 3)))
    path = tmp_path / "t.trc"
    path.write_text(text[: text.rstrip("\n").rfind("\t")])  # last row loses its last cell
    recording = read_trc(path)
    assert recording.markers[0].xyz.shape == (2, 2, 3)
    assert any("1 frames missing" in w for w in recording.warnings)
    assert any("1 incomplete rows" in w for w in recording.warnings)


def test_no_data_rows_names_file_and_line(tmp_path):
    path = tmp_path / "empty.trc"
    path.write_text(_trc_text(["a"], np.ones((0, 1, 3)), num_frames=10))
    with pytest.raises(InputError, match=r"empty\.trc: line 7: no data rows"):
        read_trc(path)


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda ls: ls.__setitem__(2, ls[2].replace("100\t", "\t", 1)), r"line 3: header field DataRate"),
        (lambda ls: ls.__setitem__(2, ls[2].replace("\tmm", "\tfurlong")), r"line 3: Units.*furlong"),
        (lambda ls: ls.__setitem__(2, "abc\t100\t2\t1\tmm\t100"), r"line 3: header field DataRate='abc'"),
        (
            lambda ls: ls.__setitem__(3, "Frame#\tTime\ta\t\t\tb\t\t"),
            r"line 4: 2 marker names, header NumMarkers says 1",
        ),
        (lambda ls: ls.__setitem__(0, "hello"), r"line 1: expected 'PathFileType'"),
        (lambda ls: ls.__setitem__(7, ls[7].replace("1.0", "x", 1)), r"line 8, column 3: 'x'"),
        (lambda ls: ls.__delitem__(slice(2, None)), r"line 3: file ends inside"),
    ],
)
def test_broken_header_or_cell_names_file_and_line(tmp_path, edit, match):
    lines = _trc_text(["a"], np.ones((2, 1, 3))).splitlines()
    edit(lines)
    path = tmp_path / "broken.trc"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=r"broken\.trc: " + match):
        read_trc(path)


@pytest.mark.parametrize(
    ("times", "match"),
    [
        (["0", "0.01", "inf"], r"line 9: Time inf is out of range"),
        (["0", "1e300"], r"line 8: Time 1e\+300 is out of range"),
        (["0", "0.01", "0.01"], r"line 9: Time 0.01 is not after the previous row's"),
        (["0", "0.02", "0.01"], r"line 9: Time 0.01 is not after the previous row's"),
    ],
)
def test_time_column_must_be_finite_and_increasing(tmp_path, times, match):
    """A repeated time made two frames one in the log (one silently lost); inf or 1e300 crashed the writer."""
    lines = _trc_text(["a"], np.ones((len(times), 1, 3))).splitlines()
    for k, t in enumerate(times):
        cells = lines[6 + k].split("\t")
        lines[6 + k] = "\t".join([cells[0], t, *cells[2:]])
    path = tmp_path / "times.trc"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=r"times\.trc: " + match):
        read_trc(path)


@pytest.mark.parametrize("rate", ["nan", "inf"])
def test_non_finite_data_rate_is_refused(tmp_path, rate):
    lines = _trc_text(["a"], np.ones((2, 1, 3))).splitlines()
    lines[2] = lines[2].replace("100", rate, 1)
    path = tmp_path / "rate.trc"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=rf"rate\.trc: line 3: header field DataRate={rate} must be a positive finite"):
        read_trc(path)
