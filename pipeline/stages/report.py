"""`mocap-ioc report DIR [--metrics FILE]`: a run's result, short enough to read at the end of `make run`.

Reads a run folder (``DIR/<stage>/``, as ``dvc repro`` or ``mocap-ioc run`` leave it): the medians per
method of ``evaluate/evaluation.parquet``, the learner of ``learn/learn_metrics.json``, and, when every
ingested take has a ``TAKE.truth.json`` beside its log (synthetic takes, such as the fixtures), the cosine
of ``learn/weights.parquet`` to the true weights. Prints them as a table with where the tables, plots and
recordings are; ``--metrics`` also writes the headline figures as one flat JSON object, the file DVC
shows as the pipeline's metrics (the detailed JSON of each stage stays beside its tables).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from pipeline.errors import InputError

STAGES = ("ingest", "retarget", "segment", "sample", "learn", "evaluate")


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
    true = None
    for path in truths:
        given = _json(path).get("weights")
        if not isinstance(given, dict):
            raise InputError(f"{path}: field 'weights' must be a mapping of feature names to weights")
        w = np.array([float(given.get(name, 0.0)) for name in names])
        if true is not None and not np.array_equal(w, true):
            return None, f"the takes' true weights differ ({path} from {truths[0]})"
        true = w
    cosine = weight_cosine(
        weights.column("weight").to_numpy(),
        true,
        weights.column("normaliser").to_numpy(),
        weights.column("identifiable").to_numpy(),
    )
    return cosine, ", ".join(t.name for t in truths)


def summary(run_dir: Path) -> dict[str, Any]:
    """The figures the report prints: medians per method, the learner, the cosine to the truth."""
    medians, reaches = method_medians(run_dir)
    learn = _json(run_dir / "learn" / "learn_metrics.json")
    cosine, truth_source = truth_cosine(run_dir)
    learned = medians.get("learned", {}).get("dtw_m")
    baselines = {m: v["dtw_m"] for m, v in medians.items() if m != "learned"}
    return {
        "reaches": reaches,
        "medians": medians,
        "method": learn.get("method"),
        "demos_train": learn.get("demos_train"),
        "cosine": cosine,
        "truth": truth_source,
        "learned_beats_baselines": None if learned is None or not baselines else learned < min(baselines.values()),
        "best_baseline": min(baselines, key=baselines.get) if baselines else None,
    }


def flat_metrics(s: dict[str, Any]) -> dict[str, Any]:
    """The headline figures as one flat object with few, short keys, so that `dvc metrics show` fits in 100
    columns: held-out reaches, cosine to the truth, median DTW (m) of the learned plans and of the best
    baseline, and whether the learned plans beat every baseline."""
    learned = s["medians"].get("learned", {})
    best = s["medians"].get(s["best_baseline"], {}) if s["best_baseline"] else {}
    return {
        "reaches": s["reaches"],
        "cosine": _round(s["cosine"]),
        "dtw_learned": _round(learned.get("dtw_m")),
        "dtw_baseline": _round(best.get("dtw_m")),
        "learned_wins": s["learned_beats_baselines"],
    }


def _round(x: float | None) -> float | None:
    return None if x is None else round(x, 5)


def render(run_dir: Path, s: dict[str, Any], metrics_path: Path | None) -> str:
    head = f"{run_dir}: {s['reaches']} held-out reaches replanned; learner {s['method']} on {s['demos_train']} demos"
    width = max([len("method"), *map(len, s["medians"])])  # the longest method name sets the column
    lines = [head, "", f"  {'method':<{width}} {'median DTW (m)':>15} {'median wrist error (m)':>23}"]
    for method, v in s["medians"].items():
        lines.append(f"  {method:<{width}} {v['dtw_m']:>15.4f} {v['wrist_error_m']:>23.4f}")
    lines.append("")
    if s["learned_beats_baselines"] is not None:
        lines.append(
            f"learned plans closer to people than every baseline (median DTW): "
            f"{'yes' if s['learned_beats_baselines'] else 'no, best is ' + s['best_baseline']}"
        )
    lines.append(
        f"cosine to the true weights: {s['cosine']:.4f} ({s['truth']})"
        if s["cosine"] is not None
        else f"cosine to the true weights: not known, {s['truth']}"
    )
    rrd = [f"{run_dir / st}.rrd" for st in STAGES if (run_dir / f"{st}.rrd").is_file()]
    pngs = sorted(str(p) for p in run_dir.glob("*/*.png"))
    lines += [
        "",
        f"tables:     {run_dir}/<stage>/*.parquet",
        f"details:    {run_dir / 'learn' / 'learn_metrics.json'}, {run_dir / 'evaluate' / 'evaluate_metrics.json'}",
        f"plots:      `dvc plots show` (learn curve, DTW per method){'; ' + ', '.join(pngs) if pngs else ''}",
        f"recordings: {run_dir}/<stage>.rrd ({len(rrd)} of {len(STAGES)}); open: mocap-ioc view {run_dir}/<stage>",
    ]
    if metrics_path is not None:
        lines.append(f"metrics:    {metrics_path} (`dvc metrics show`)")
    return "\n".join(lines)


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "run_dir", type=Path, metavar="DIR", help="a run folder: DIR/ingest, DIR/learn, DIR/evaluate, …"
    )
    parser.add_argument(
        "--metrics",
        type=Path,
        metavar="FILE.json",
        help="also write the headline figures here, as one flat JSON object (DVC's metrics file)",
    )


def run(args: argparse.Namespace) -> int:
    s = summary(args.run_dir)
    if args.metrics is not None:
        from pipeline.io.store import write_json_atomic

        args.metrics.parent.mkdir(parents=True, exist_ok=True)
        write_json_atomic(flat_metrics(s), args.metrics)
    print(render(args.run_dir, s, args.metrics))
    return 0
