"""A run's summary, as the report prints it: the medians per method of the evaluation table, the learner and
its bootstrap (the intervals' median relative width), the prediction at half the reach observed, and the
cosine of the learned weights to the true ones where every ingested take has them; the headline figures as
one flat object with short keys (DVC's metrics). An evaluation or a prediction not made from the run's
weights is refused."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from pipeline.errors import InputError

#: a weight below this has no relative interval width worth a headline (the bootstrap's relative spread of a
#: weight near 0 is unbounded)
CI_MIN_WEIGHT = 1e-3


def _json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError as exc:
        raise InputError(f"{path}: not found (run the pipeline first: `make run` or `mocap-ioc run`)") from exc
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{path}: not readable JSON ({exc})") from exc


def method_medians(run_dir: Path) -> tuple[dict[str, dict[str, float]], int]:
    """Median DTW and wrist error (m) per method of the evaluation table, and the number of reaches."""
    import numpy as np

    from pipeline.io.store import read_table

    path = run_dir / "evaluate" / "evaluation.parquet"
    if not path.exists():  # a file, or a folder partitioned by take
        raise InputError(f"{path}: not found (run the pipeline first: `make run` or `mocap-ioc run`)")
    table = read_table(path, contract="evaluation")
    method = np.asarray(table.column("method").to_pylist(), dtype=object)
    columns = {c: table.column(c).to_numpy() for c in ("dtw_m", "wrist_error_m")}
    # the evaluation table lists the methods of a demo in the order it ran them: keep that order
    order = list(dict.fromkeys(method.tolist()))
    medians = {m: {c: float(np.median(v[method == m])) for c, v in columns.items()} for m in order}
    return medians, len(set(table.column("demo_id").to_pylist()))


def truth_cosine(run_dir: Path) -> tuple[float | None, str]:
    """Cosine of the learned weights to the true ones, if every ingested take has them; else None and why."""
    import numpy as np

    from pipeline.evaluation.truth import weight_cosine
    from pipeline.io.store import read_table

    report_path = run_dir / "ingest" / "ingest_report.json"
    logs = [Path(entry["log"]) for entry in _json(report_path).get("logs", []) if "log" in entry]
    truths = [log.with_name(log.with_suffix("").name + ".truth.json") for log in logs]
    missing = [t for t in truths if not t.is_file()]
    if not truths or missing:
        return None, f"no true weights ({missing[0] if missing else report_path} lists no log with them)"
    weights = read_table(run_dir / "learn" / "weights.parquet", contract="weights")
    names = weights.column("feature").to_pylist()
    true: list[np.ndarray] = []  # each take's, while they agree
    for path in truths:
        given = _json(path).get("weights")
        if not isinstance(given, dict):
            raise InputError(f"{path}: field 'weights' must be a mapping of feature names to weights")
        w = np.array([float(given.get(name, 0.0)) for name in names])
        if true and not np.array_equal(w, true[0]):
            return None, f"the takes' true weights differ ({path} from {truths[0]})"
        true.append(w)
    cosine = weight_cosine(
        weights.column("weight").to_numpy(),
        true[0],
        weights.column("normaliser").to_numpy(),
        weights.column("identifiable").to_numpy(),
    )
    return cosine, ", ".join(t.name for t in truths)


def bootstrap_width(run_dir: Path) -> float | None:
    """Median width of the learned weights' bootstrap intervals relative to the weight, over the identifiable
    weights above :data:`CI_MIN_WEIGHT`; None without a bootstrap (the intervals are NaN)."""
    import numpy as np

    from pipeline.io.store import read_table

    w = read_table(run_dir / "learn" / "weights.parquet", contract="weights")
    weight, lo, hi = (w.column(c).to_numpy() for c in ("weight", "weight_lo", "weight_hi"))
    use = w.column("identifiable").to_numpy() & (weight > CI_MIN_WEIGHT) & np.isfinite(lo) & np.isfinite(hi)
    return float(np.median((hi[use] - lo[use]) / weight[use])) if use.any() else None


def prediction_at_half(run_dir: Path) -> dict[str, float] | None:
    """Median DTW (m) per method of the predictions made at 50 % of the reach observed, or None when the run
    has no predict stage (``mocap-ioc run`` runs none)."""
    path = run_dir / "predict" / "predict_metrics.json"
    if not path.is_file():
        return None
    at = _json(path).get("median_at_observed", {}).get("50%")
    if not isinstance(at, dict):
        raise InputError(f"{path}: field 'median_at_observed' has no '50%' medians")
    out = {}
    for method, v in at.items():
        dtw = v.get("dtw_m") if isinstance(v, dict) else None
        if not isinstance(dtw, (int, float)) or isinstance(dtw, bool):
            raise InputError(f"{path}: median_at_observed.50%.{method}.dtw_m: expected a number, got {dtw!r}")
        if math.isfinite(dtw):
            out[method] = float(dtw)
    return out


def best_other(values: dict[str, float]) -> str | None:
    """The method other than the learned one with the least value, or None if there is none."""
    others = {m: v for m, v in values.items() if m != "learned"}
    return min(others, key=lambda m: others[m]) if others else None


def _check_made_from_the_weights(run_dir: Path) -> None:
    """The evaluation and the predictions reported beside the weights were made from them (not left from an
    earlier learn, which a learn run by hand after `make run` leaves): an InputError naming both otherwise."""
    from pipeline.io.lineage import check_made_from

    weights = run_dir / "learn" / "weights.parquet"
    for table in (run_dir / "evaluate" / "evaluation.parquet", run_dir / "predict" / "predictions.parquet"):
        if table.is_file():
            check_made_from(table, [weights], made="made", role=f"the {table.parent.name} output")


def run_summary(run_dir: Path) -> dict[str, Any]:
    """The figures the report prints: medians per method, the learner and its bootstrap, the prediction at
    half the reach, the cosine to the truth."""
    medians, reaches = method_medians(run_dir)
    learn = _json(run_dir / "learn" / "learn_metrics.json")
    cosine, truth_source = truth_cosine(run_dir)
    learned = medians.get("learned", {}).get("dtw_m")
    best = best_other({m: v["dtw_m"] for m, v in medians.items()})
    bootstrap = learn.get("bootstrap") if isinstance(learn.get("bootstrap"), dict) else {}
    width = bootstrap_width(run_dir)
    _check_made_from_the_weights(run_dir)
    return {
        "reaches": reaches,
        "medians": medians,
        "method": learn.get("method"),
        "demos_train": learn.get("demos_train"),
        "cosine": cosine,
        "truth": truth_source,
        "learned_beats_baselines": None if learned is None or best is None else learned < medians[best]["dtw_m"],
        "best_baseline": best,
        "bootstrap": {**bootstrap, "width": width} if bootstrap.get("resamples") else None,
        "predict": prediction_at_half(run_dir),
    }


def flat_metrics(s: dict[str, Any]) -> dict[str, Any]:
    """The headline figures as one flat object with few, short keys, so that `dvc metrics show` fits in 100
    columns: the cosine to the truth; the learned plans' median DTW (m), and its ratio to the best baseline's
    (below 1: the learned cost wins), in evaluate and in predict at 50 % observed; and the median relative width
    of the bootstrap intervals. A figure the run has not is null."""
    learned = s["medians"].get("learned", {}).get("dtw_m")
    best = s["medians"].get(s["best_baseline"], {}).get("dtw_m") if s["best_baseline"] else None
    pred = s["predict"] or {}
    pred_best = best_other(pred)
    return {
        "cosine": _round(s["cosine"]),
        "dtw": _round(learned),
        "dtw_ratio": _round(_ratio(learned, best)),
        "pred_ratio": _round(_ratio(pred.get("learned"), pred.get(pred_best) if pred_best else None)),
        "ci_width": _round((s["bootstrap"] or {}).get("width")),
    }


def _ratio(a: float | None, b: float | None) -> float | None:
    return None if a is None or b is None or b <= 0 else a / b


def _round(x: float | None) -> float | None:
    return None if x is None else round(x, 5)
