"""V_g(ξ_0) with STOMP's exploration before the polish (``start_plans(explore=...)``): its plans and values, and
on the fixtures' costliest reach, whose optimum under the true cost a polish from the quintic does not reach,
the value the generator's own plan has."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from pipeline import Cost
from pipeline.features import FEATURE_NAMES, Context, waypoint_cost
from pipeline.human.body import Body
from pipeline.human.joints import JOINT_NAMES, REST
from pipeline.prediction.goal import EXPLORE_ITERATIONS, cost_to_go, start_plans, start_values
from tests.prediction.test_goal import DT, N, _goals

FIXTURES = Path(__file__).resolve().parents[2] / "datasets" / "fixtures"


def test_start_plans_run_from_the_start_to_each_goal_and_cost_their_values():
    cost = Cost.uniform()
    w, ctx, goals = cost.original_weights, cost.context(), _goals()
    held = np.zeros(15, dtype=bool)
    held[:6] = True
    values, plans = start_plans(REST, goals, N, w, ctx, DT, held, iterations=10, explore=5, seed=3)
    assert plans.shape == (len(goals), N, 15)
    assert_allclose(plans[:, 0], np.repeat(REST[None], len(goals), axis=0))
    assert_allclose(plans[:, -1], goals)
    assert_allclose(values, start_values(REST, goals, N, w, ctx, DT, held, iterations=10, explore=5, seed=3))
    for g, plan, value in zip(goals, plans, values):
        # the value is the plan's cost as cost_to_go counts it (from rest at ξ_0: its history is ξ_0 repeated)
        padded = np.concatenate([np.repeat(REST[None], 3, axis=0), plan])
        per_waypoint = waypoint_cost(w, ctx, DT)(padded[None])[0]
        assert_allclose(value, per_waypoint[2:].sum(), rtol=1e-12)
        # the exploration's plan is kept only when it is cheaper than the quintic's polish
        assert value <= cost_to_go(REST[None], g, N, w, ctx, DT, held, 10)[0] + 1e-12


@pytest.mark.slow
def test_exploring_finds_the_optimum_of_the_costliest_fixture_reach_under_the_true_cost():
    meta = json.loads((FIXTURES / "session_b.truth.json").read_text())
    r = int(np.argmax([reach["cost"] for reach in meta["reaches"]]))
    reach = meta["reaches"][r]
    plans = pd.read_parquet(FIXTURES / "session_b.plans.parquet")
    truth = pd.read_parquet(FIXTURES / "session_b.truth.parquet")
    theta = plans[plans["reach"] == r].sort_values("i")[list(JOINT_NAMES)].to_numpy()
    partner = truth[(truth["subject"] == reach["passive"]) & (truth["frame"] == reach["frame_start"])]
    bodies = {name: Body(**lengths) for name, lengths in meta["subjects"].items()}
    ctx = Context(
        partner[list(JOINT_NAMES)].to_numpy()[0],
        np.array(list(meta["objects"].values())),
        bodies[reach["active"]],
        bodies[reach["passive"]],
    )
    w = np.array([meta["weights"][f] for f in FEATURE_NAMES])
    dt = (reach["frame_end"] - reach["frame_start"]) / meta["rate_hz"] / (len(theta) - 1)
    held = np.zeros(15, dtype=bool)
    held[:6] = True
    # the generator's problem: its plan's ends, the start velocity free (unpadded features), the same cost
    person = float(waypoint_cost(w, ctx, dt)(theta[None]).sum())
    assert_allclose(person, reach["cost"], rtol=1e-9)
    polished, _ = start_plans(theta[0], theta[-1:], len(theta), w, ctx, dt, held, free_start=True)
    explored, _ = start_plans(
        theta[0], theta[-1:], len(theta), w, ctx, dt, held, free_start=True, explore=EXPLORE_ITERATIONS
    )
    assert explored[0] <= 1.02 * person
    assert explored[0] <= polished[0]
