"""The committed fixtures test the paper's claim: in the truth's own units the human-aware families (distance and
visibility) carry ≥ 30 % of the true weights, and planning the reaches without them moves them ≥ 2 cm (median
DTW over the joint-centre paths). Both are recomputed here from the committed plans, not read back."""

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from pipeline.evaluation.metrics import reach_errors
from pipeline.evaluation.truth import family_shares, normalised_truth
from pipeline.experiments.acceptance import read_truth
from pipeline.features import FAMILIES, FEATURE_NAMES, Context
from pipeline.human.body import Body
from pipeline.human.joints import JOINT_NAMES
from pipeline.planning import StompSettings
from pipeline.synth.ablation import human_aware_shift
from pipeline.synth.reference_units import plan_normaliser
from pipeline.synth.session import SessionSettings, plan_reach

FIXTURES = Path(__file__).resolve().parents[2] / "datasets" / "fixtures"
TAKES = ("session_a", "session_b")


def _reaches(take: str):
    """(truth.json, plans (N, 15), contexts, durations (s)) of a fixture take, contexts as the generator made them."""
    meta = json.loads((FIXTURES / f"{take}.truth.json").read_text())
    plans = pd.read_parquet(FIXTURES / f"{take}.plans.parquet")
    truth = pd.read_parquet(FIXTURES / f"{take}.truth.parquet")
    bodies = {name: Body(**lengths) for name, lengths in meta["subjects"].items()}
    objects = np.array(list(meta["objects"].values()))
    thetas, contexts, durations = [], [], []
    for r, reach in enumerate(meta["reaches"]):
        thetas.append(plans[plans["reach"] == r].sort_values("i")[list(JOINT_NAMES)].to_numpy())
        partner = truth[(truth["subject"] == reach["passive"]) & (truth["frame"] == reach["frame_start"])]
        contexts.append(
            Context(
                passive_q=partner[list(JOINT_NAMES)].to_numpy()[0],
                objects=objects,
                active_body=bodies[reach["active"]],
                passive_body=bodies[reach["passive"]],
            )
        )
        durations.append((reach["frame_end"] - reach["frame_start"]) / meta["rate_hz"])
    return meta, thetas, contexts, durations


@pytest.mark.parametrize("take", TAKES)
def test_the_human_aware_families_carry_30_percent_of_the_truth_in_its_units(take):
    meta = json.loads((FIXTURES / f"{take}.truth.json").read_text())
    shares = meta["family_shares"]
    assert shares["distance"] + shares["visibility"] >= 0.3, shares


def test_the_human_aware_families_carry_30_percent_of_the_pooled_truth():
    """In the acceptance's units: the two takes' normalisers pooled by RMS (``read_truth``)."""
    truth = read_truth(FIXTURES, list(TAKES))
    shares = family_shares(normalised_truth(truth.weights, *truth.normaliser), FAMILIES)
    assert shares["distance"] + shares["visibility"] >= 0.3, shares


def test_the_right_hand_reaches_only_objects_on_its_side_where_the_truth_says_so():
    """session_b was drawn with ``max_cross_body_m`` 0: no reach crosses the reacher's midline; session_a, made
    before the setting, with any object (and it has such reaches)."""
    crossing = {}
    for take in TAKES:
        meta = json.loads((FIXTURES / f"{take}.truth.json").read_text())
        truth = pd.read_parquet(FIXTURES / f"{take}.truth.parquet")
        across = []
        for reach in meta["reaches"]:
            row = truth[(truth["subject"] == reach["active"]) & (truth["frame"] == reach["frame_start"])]
            x, y, yaw = row[["pelvis_tx", "pelvis_ty", "pelvis_yaw"]].to_numpy()[0]
            across.append((np.array(meta["objects"][reach["object"]][:2]) - (x, y)) @ (-np.sin(yaw), np.cos(yaw)))
        crossing[take] = (meta.get("max_cross_body_m"), max(across))
    assert crossing["session_b"][0] == 0.0 and crossing["session_b"][1] <= 0.0, crossing
    assert crossing["session_a"][0] is None and crossing["session_a"][1] > 0.0, crossing


@pytest.mark.parametrize("take", TAKES)
def test_the_recorded_units_and_shares_are_those_of_the_committed_plans(take):
    meta, thetas, contexts, durations = _reaches(take)
    w = np.array([meta["weights"][name] for name in FEATURE_NAMES])
    dts = [d / (len(t) - 1) for t, d in zip(thetas, durations)]
    k = meta["normaliser_samples"] // len(thetas)
    normaliser, identifiable = plan_normaliser(thetas, contexts, dts, k=k, seed=meta["seed"])
    recorded = np.array([meta["normaliser"][name] or 1.0 for name in FEATURE_NAMES])
    assert_allclose(normaliser, recorded, rtol=1e-6)
    shares = family_shares(normalised_truth(w, normaliser, identifiable), FAMILIES)
    assert shares == pytest.approx(meta["family_shares"], abs=1e-6)
    # every family has a share the per-family acceptance check can hold a learner to
    assert min(shares.values()) >= 0.03, shares
    # and every family the truth weighs has a weighted feature the plans excite
    for family, part in FAMILIES.items():
        if w[part].any():
            assert (identifiable[part] & (w[part] > 0)).any(), family


def test_the_recorded_shifts_without_the_human_aware_terms_are_over_2_cm():
    for take in TAKES:
        meta = json.loads((FIXTURES / f"{take}.truth.json").read_text())
        shift = [r["shift_without_human_aware_m"] for r in meta["reaches"]]
        assert np.median(shift) >= 0.02, (take, shift)
        assert meta["human_aware_shift_median_m"] == pytest.approx(np.median(shift))


@pytest.mark.slow
def test_planning_without_the_human_aware_terms_moves_the_reaches_as_recorded():
    """Three reaches of session_a replanned by the generator's planner (its settings from the truth) without
    the distance and visibility weights: the recorded shifts come back, and with the full weights the plans
    come back to within a small fraction of it."""
    meta, thetas, contexts, durations = _reaches("session_a")
    planner = meta["planner"]
    settings = replace(
        SessionSettings(),
        stomp=StompSettings(**planner["stomp"]),
        stomp_sigma=planner["stomp_sigma_fraction_of_range"],
        polish_iterations=planner["polish_iterations"],
    )
    w = np.array([meta["weights"][name] for name in FEATURE_NAMES])

    def plan(q_start, goal, ctx, duration, w_plan, rng):
        return plan_reach(q_start, goal, ctx, duration, w_plan, settings, rng)[0]

    pick = [0, 1, 2]
    shift = human_aware_shift([thetas[i] for i in pick], [contexts[i] for i in pick], durations, w, plan, meta["seed"])
    recorded = np.array([meta["reaches"][i]["shift_without_human_aware_m"] for i in pick])
    assert_allclose(shift, recorded, rtol=0.05)
    assert np.median(shift) >= 0.02
    # the shift is the terms', not the planner's: under the full weights, from other random draws, the same
    # reaches come back far closer
    floor = [
        reach_errors(
            plan(thetas[i][0], thetas[i][-1], contexts[i], durations[i], w, np.random.default_rng(i)),
            thetas[i],
            contexts[i].active_body,
        )["dtw_m"]
        for i in pick
    ]
    assert np.median(floor) < 0.25 * np.median(shift), (floor, shift)
