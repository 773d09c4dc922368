"""A run's summary: the best baseline, and the flat headline figures with a figure the run has not as null (the
report stage's tests read the summary of whole run folders through the command)."""

from hypothesis import given
from hypothesis import strategies as st

from pipeline.evaluation.run_summary import best_other, flat_metrics

FIGURES = ("cosine", "dtw", "dtw_ratio", "pred_ratio", "ci_width")


def _summary(medians, best=None, predict=None, cosine=None, bootstrap=None):
    return {"medians": medians, "best_baseline": best, "predict": predict, "cosine": cosine, "bootstrap": bootstrap}


@given(st.dictionaries(st.sampled_from(["learned", "a", "b", "c"]), st.floats(0.0, 10.0), min_size=1))
def test_the_best_other_is_the_least_method_but_the_learned_one(values):
    best = best_other(values)
    others = {m: v for m, v in values.items() if m != "learned"}
    if not others:
        assert best is None
    else:
        assert best != "learned" and values[best] == min(others.values())


def test_the_flat_figures_are_rounded_ratios_to_the_best_baseline():
    s = _summary(
        {"learned": {"dtw_m": 0.0123456789}, "min_jerk": {"dtw_m": 0.02}},
        best="min_jerk",
        predict={"learned": 0.003, "min_jerk": 0.004, "straight": 0.006},
        cosine=0.987654321,
        bootstrap={"width": 0.375},
    )
    assert flat_metrics(s) == {
        "cosine": 0.98765,
        "dtw": 0.01235,
        "dtw_ratio": 0.61728,
        "pred_ratio": 0.75,
        "ci_width": 0.375,
    }


def test_a_figure_the_run_has_not_is_null():
    assert flat_metrics(_summary({"learned": {"dtw_m": 0.01}})) == {
        "cosine": None,
        "dtw": 0.01,
        "dtw_ratio": None,
        "pred_ratio": None,
        "ci_width": None,
    }
    # a baseline at zero distance gives no ratio (it would be infinite), and no learned median no figures
    zero = flat_metrics(_summary({"learned": {"dtw_m": 0.01}, "copy": {"dtw_m": 0.0}}, best="copy"))
    assert zero["dtw_ratio"] is None and zero["dtw"] == 0.01
    assert set(flat_metrics(_summary({"min_jerk": {"dtw_m": 0.02}}, best="min_jerk"))) == set(FIGURES)
    assert flat_metrics(_summary({"min_jerk": {"dtw_m": 0.02}}, best="min_jerk"))["dtw_ratio"] is None
