"""`mocap-ioc report DIR [--metrics FILE]`: a run's result, short enough to read at the end of `make run`.

Reads a run folder (``DIR/<stage>/``, as ``dvc repro`` or ``mocap-ioc run`` leave it): the medians per
method of ``evaluate/evaluation.parquet``, the learner and its bootstrap of ``learn/learn_metrics.json`` and
``learn/weights.parquet``, the prediction at half the reach observed of ``predict/predict_metrics.json`` (when
the run has a predict stage), and, when every ingested take has a ``TAKE.truth.json`` beside its log
(synthetic takes, such as the fixtures), the cosine of the learned weights to the true ones. Prints them as a
table with where the tables, plots and recordings are (every recording the pipeline declares:
:func:`declared_recordings`); ``--metrics`` also writes the headline figures as one flat JSON object, the
file DVC shows as the pipeline's metrics (the detailed JSON of each stage stays beside its tables), with
keys few and short enough that `dvc metrics show` fits in 100 columns (a test renders it). An evaluation or a
prediction not made from the run's weights (left from an earlier learn) is refused, naming both folders.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from pipeline.errors import InputError
from pipeline.evaluation.run_summary import best_other, flat_metrics, run_summary

#: what learn's bootstrap resampled (learn_metrics.json's bootstrap.unit), as the report says it
PLURAL = {"reach": "reaches", "person": "people"}


def declared_recordings(run_dir: Path, dvc_yaml: Path = Path("dvc.yaml")) -> list[str]:
    """The stages whose Rerun recording ``run_dir/<stage>.rrd`` the pipeline declares: the ``.rrd`` outputs of
    ``dvc.yaml`` (DVC runs the report from the project's root) that lie in ``run_dir``; for a run folder
    ``dvc.yaml`` does not make (``mocap-ioc run``), every stage folder of the run holding tables, as that
    command saves one recording per stage."""
    import yaml

    names = []
    if dvc_yaml.is_file():
        try:
            spec = yaml.safe_load(dvc_yaml.read_text()) or {}
        except yaml.YAMLError as exc:
            raise InputError(f"{dvc_yaml}: not readable YAML ({exc})") from exc
        variables = {k: v for entry in spec.get("vars", []) if isinstance(entry, dict) for k, v in entry.items()}
        for stage in (spec.get("stages") or {}).values():
            for out in stage.get("outs", []) if isinstance(stage, dict) else []:
                path = str(next(iter(out)) if isinstance(out, dict) else out)
                for key, value in variables.items():
                    path = path.replace("${" + key + "}", str(value))
                if path.endswith(".rrd") and Path(path).parent.resolve() == run_dir.resolve():
                    names.append(Path(path).stem)
    if names:
        return names
    folders = sorted(d for d in run_dir.iterdir() if d.is_dir()) if run_dir.is_dir() else []
    return [d.name for d in folders if any(d.glob("*.parquet"))]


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
    if s["predict"]:
        best = best_other(s["predict"])
        lines.append(
            f"predicted from half the reach (median DTW): learned {s['predict'].get('learned', math.nan):.4f} m, "
            + (f"best baseline {best} {s['predict'][best]:.4f} m" if best else "no baseline")
        )
    if s["bootstrap"]:
        b = s["bootstrap"]
        width = "" if b["width"] is None else f"; median width {b['width']:.0%} of the weight"
        lines.append(
            f"bootstrap: {b.get('level', math.nan):.0%} intervals from {b['resamples']} resamples of the training "
            f"{PLURAL.get(b.get('unit'), b.get('unit'))}{width}"
        )
    declared = declared_recordings(run_dir)
    missing = [f"{name}.rrd" for name in declared if not (run_dir / f"{name}.rrd").is_file()]
    details = [st for st in ("learn", "evaluate", "predict") if (run_dir / st / f"{st}_metrics.json").is_file()]
    pngs = sorted(p.parent.name for p in run_dir.glob("*/*.png") if p.stem == p.parent.name)
    lines += [
        "",
        f"tables:     {run_dir}/<stage>/*.parquet",
        f"details:    {run_dir}/<stage>/<stage>_metrics.json ({', '.join(details)})",
        "plots:      `dvc plots show`" + (f"; {run_dir}/<stage>/<stage>.png ({', '.join(pngs)})" if pngs else ""),
        f"recordings: {run_dir}/<stage>.rrd ({len(declared) - len(missing)} of {len(declared)}); open: "
        f"mocap-ioc view {run_dir}/<stage>",
    ]
    if missing:
        lines.append(f"missing:    {', '.join(missing)}")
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
    s = run_summary(args.run_dir)
    if args.metrics is not None:
        from pipeline.io.store import write_json_atomic

        args.metrics.parent.mkdir(parents=True, exist_ok=True)
        write_json_atomic(flat_metrics(s), args.metrics)
    print(render(args.run_dir, s, args.metrics))
    return 0
