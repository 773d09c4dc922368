"""Every take of a folder retargeted, each by a task that reads its own take: the same tables in worker
processes, and the tables of the whole markers table retargeted take by take."""

import numpy as np
import pandas as pd
import pytest

from pipeline.io.store import write_dataset
from pipeline.retarget.take import JOINTS_TABLE_COLUMNS, SUBJECT_COLUMNS, SubjectSpec, retarget_take
from pipeline.retarget.takes import retarget_takes
from pipeline.stages.retarget import DEFAULTS, retarget_params
from tests.stages.test_retarget import _write_inputs, marker_table, no_bodies, reach_session


def test_takes_in_worker_processes_give_the_same_tables(tmp_path):
    rng = np.random.default_rng(11)
    q = reach_session(rng, n_reaches=1)
    one = marker_table(q)
    two = marker_table(q)
    two["take"] = "second"
    _write_inputs(tmp_path, pd.concat([one, two], ignore_index=True))
    specs = {"alice": SubjectSpec("alice", markerset="plugin_gait_upper", side="right")}
    params = retarget_params(DEFAULTS)
    serial = retarget_takes(tmp_path, specs, params, progress=False, workers=1)
    parallel = retarget_takes(tmp_path, specs, params, progress=False, workers=2)
    assert sorted(serial.joints["take"].unique()) == sorted(one["take"].unique().tolist() + ["second"])
    pd.testing.assert_frame_equal(serial.subjects, parallel.subjects)
    pd.testing.assert_frame_equal(serial.joints, parallel.joints)


@pytest.mark.parametrize("partitioned", [False, True])
def test_each_task_reads_its_own_take_and_gets_the_tables_of_the_whole_table_path(tmp_path, partitioned):
    rng = np.random.default_rng(12)
    q = reach_session(rng, n_reaches=1)
    second = marker_table(q)
    second["take"] = "second"
    markers = pd.concat([second, marker_table(q)], ignore_index=True)  # not in take order
    _write_inputs(tmp_path, markers)
    if partitioned:  # markers as ingest writes them with parallel.partitioned: a dataset by take
        (tmp_path / "markers.parquet").unlink()
        write_dataset(markers, tmp_path / "markers.parquet", contract="markers", params={}, inputs=[])
    specs = {"alice": SubjectSpec("alice", markerset="plugin_gait_upper", side="right")}
    params = retarget_params(DEFAULTS)
    run = retarget_takes(tmp_path, specs, params, progress=False, workers=1)
    subjects, joints = run.subjects, run.joints
    # the tables retargeted from the whole markers table in memory, take by take (what the stage did before)
    whole = [
        retarget_take(markers[markers["take"] == take], no_bodies(), specs, params, static=markers.iloc[:0])
        for take in sorted(markers["take"].unique())
    ]
    pd.testing.assert_frame_equal(subjects, pd.concat([s for s, _ in whole], ignore_index=True)[SUBJECT_COLUMNS])
    pd.testing.assert_frame_equal(joints, pd.concat([j for _, j in whole], ignore_index=True)[JOINTS_TABLE_COLUMNS])


def test_a_take_that_cannot_be_calibrated_is_named_with_its_table_and_subject(tmp_path):
    from pipeline.errors import InputError

    rng = np.random.default_rng(13)
    markers = marker_table(reach_session(rng, n_reaches=1))
    _write_inputs(tmp_path, markers)
    late = (10**15, 10**15 + 10**9)  # a calibration window after the take's last frame
    specs = {"alice": SubjectSpec("alice", markerset="plugin_gait_upper", side="right", calibration_ns=late)}
    with pytest.raises(InputError) as raised:
        retarget_takes(tmp_path, specs, retarget_params(DEFAULTS), progress=False)
    take = markers["take"].iloc[0]
    assert str(raised.value).startswith(f"{tmp_path.absolute() / 'markers.parquet'}: take {take!r}, subject 'alice': ")
