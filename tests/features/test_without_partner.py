import numpy as np
import pandas as pd
from numpy.testing import assert_allclose

from pipeline.features import (
    FAMILIES,
    PARTNER_FEATURES,
    Context,
    reference_waypoint_features,
    waypoint_features,
)
from pipeline.human.body import DEFAULT_BODY
from pipeline.human.joints import JOINT_NAMES
from pipeline.segment.context_table import context_row, contexts_by_demo


def _reach(n=20):
    q = np.zeros((1, n, len(JOINT_NAMES)))
    q[0, :, 6:] = np.linspace(0, 0.6, n)[:, None]  # the arm moves, the torso stays
    return q


def test_features_needing_a_partner_read_zero_without_one_and_the_rest_are_unchanged():
    alone = Context.without_partner(np.array([[0.5, -0.2, 0.8]]))
    partner = Context(np.zeros(len(JOINT_NAMES)), np.array([[0.5, -0.2, 0.8]]), DEFAULT_BODY, DEFAULT_BODY)
    q = _reach()
    for features in (waypoint_features, reference_waypoint_features):
        phi_alone, phi_partner = features(q, alone, 0.01), features(q, partner, 0.01)
        for family in ("distance", "visibility"):
            assert (phi_alone[..., FAMILIES[family]] == 0).all()
        for family in ("effort", "smoothness"):
            assert_allclose(phi_alone[..., FAMILIES[family]], phi_partner[..., FAMILIES[family]])
            assert np.ptp(phi_alone[..., FAMILIES[family]]) > 0
    assert len(PARTNER_FEATURES) == 23


def test_sample_gives_a_partnerless_demo_a_context_instead_of_skipping_it():
    row = context_row(None, np.array([[0.4, 0.1, 0.7]]), ["cup"], DEFAULT_BODY, None)
    contexts = pd.DataFrame([{"demo_id": 3, "reach_id": 0, "time_ns": 0, "mirrored": False, **row}])
    ctx = contexts_by_demo(contexts, "contexts.parquet")[3]
    assert not ctx.has_partner
    assert_allclose(ctx.objects, [[0.4, 0.1, 0.7]])
