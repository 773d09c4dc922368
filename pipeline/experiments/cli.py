"""`mocap-ioc experiment recovery|acceptance|people`.

recovery: Figures 2 and 3 of the paper, as CSV, PNG and a printed table. acceptance: the cosine of the
learned to the true weights on the fixtures, input by input (``pipeline.experiments.acceptance``). people:
leave-one-person-out against the classic models of reaching (``pipeline.experiments.people``).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

from pipeline.errors import InputError

if TYPE_CHECKING:
    import pandas as pd


def configure(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="experiment", required=True, metavar="EXPERIMENT")
    p = sub.add_parser("recovery", help="recover a user-given cost from STOMP demonstrations (Figures 2 and 3)")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--runs", type=int, default=10, help="runs with different seeds (default 10)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--ks", type=str, default="10,20,50,100,200,500,1000", help="comma-separated sample counts K")
    p.add_argument("--sigma", type=float, default=None, help="sampling σ as a fraction of each joint's range")
    p.set_defaults(_experiment=_run_recovery)

    a = sub.add_parser("acceptance", help="cosine of learned to true weights on the fixtures, input by input")
    a.add_argument("--out", type=Path, required=True, help="output directory (acceptance.csv)")
    a.add_argument(
        "--fixtures",
        type=Path,
        default=Path("datasets/fixtures"),
        help="folder with TAKE.truth.json and TAKE.truth.parquet (default datasets/fixtures)",
    )
    a.add_argument("--ingest", type=Path, default=Path("runs/fixtures/ingest"), help="ingest output (bodies.parquet)")
    a.add_argument(
        "--retarget",
        type=Path,
        default=Path("runs/fixtures/retarget"),
        help="retarget output (joints.parquet, subjects.parquet)",
    )
    a.add_argument(
        "--params", type=Path, default=None, help="params.yaml (its segment, sample, learn and evaluate sections)"
    )
    a.add_argument(
        "--noise", type=str, default="0.001,0.01,0.1,1", help="comma-separated joint noise levels in degrees"
    )
    a.add_argument("--seed", type=int, default=0, help="of the added noise")
    a.add_argument(
        "--methods",
        type=str,
        default="matching,pi_irl",
        help="comma-separated learners (learn.method) to run on every rung (default matching,pi_irl)",
    )
    a.set_defaults(_experiment=_run_acceptance)

    pp = sub.add_parser("people", help="leave-one-person-out: learn on the others, replan each person's reaches")
    pp.add_argument("segment_dir", type=Path, help="segment output (demos, contexts, reaches) with >= 3 people")
    pp.add_argument("sample_dir", type=Path, help="sample output of the same segment output (features.parquet)")
    pp.add_argument(
        "--out",
        type=Path,
        required=True,
        help="output directory (people_evaluation.parquet, people_paths.parquet, people_summary.csv, "
        "people_weights.csv, people_fits.json, people.png, people.rrd)",
    )
    pp.add_argument("--params", type=Path, default=None, help="params.yaml (its learn and evaluate sections)")
    pp.add_argument(
        "--by",
        choices=("active", "subject"),
        default="active",
        help="a person is the reaching person's name (active, default) or take/name (subject)",
    )
    pp.add_argument(
        "--boundary",
        choices=("ends", "demo"),
        default="ends",
        help="what a replanned reach keeps of the person's: its end positions (ends, default) or its first and "
        "last two waypoints, start and end velocity too (demo); see pipeline/planning/reach.py",
    )
    pp.set_defaults(_experiment=_run_people)


def _atomic_write(path: Path, write) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=path.suffix)
    os.close(fd)
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _plots(table: pd.DataFrame, paths: dict, scene, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pipeline.human import forward_kinematics

    stats = table.groupby("k").agg(
        rec_mean=("gap_recovered", "mean"),
        rec_std=("gap_recovered", "std"),
        rand_mean=("gap_random", "mean"),
        floor_mean=("gap_floor", "mean"),
    )
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.errorbar(stats.index, stats.rec_mean, yerr=stats.rec_std, marker="o", capsize=3, label="recovered weights")
    ax.axhline(stats.rand_mean.iloc[0], color="tab:red", ls="--", label="random weights (mean)")
    ax.axhline(stats.floor_mean.iloc[0], color="gray", ls=":", label="replanning with the user weights")
    ax.set_xscale("log")
    ax.set_xlabel("samples per demonstration K")
    ax.set_ylabel("cost gap under the user weights")
    ax.set_title("Cost recovery (cf. Mainprice et al. 2014, Fig. 3)")
    ax.legend()
    fig.tight_layout()
    _atomic_write(out / "recovery.png", lambda p: fig.savefig(p, format="png", dpi=120))
    plt.close(fig)

    fig = plt.figure(figsize=(6, 5))
    ax = fig.add_subplot(projection="3d")
    style = {
        "user": {"color": "tab:blue", "lw": 4, "alpha": 0.5},
        "recovered": {"color": "tab:green", "lw": 1.5, "ls": "--"},
        "random": {"color": "tab:red", "lw": 1.5},
    }
    for name, path in paths.items():
        ax.plot(*path.T, **style[name], label=f"{name} weights")
    from pipeline.human.kinematics import POINT_INDEX
    from pipeline.viz.log import SKELETON

    for who, q, colour in (("partner", scene.context.passive_q, "k"), ("active (start)", scene.start, "tab:gray")):
        points, _ = forward_kinematics(q)
        for i, strip in enumerate(SKELETON):
            ax.plot(*points[[POINT_INDEX[p] for p in strip]].T, color=colour, lw=2, label=who if i == 0 else None)
    ax.scatter(*scene.context.objects.T, color="orange", s=40, marker="*", label="target")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title("Wrist paths (cf. Fig. 2)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    _atomic_write(out / "trajectories.png", lambda p: fig.savefig(p, format="png", dpi=120))
    plt.close(fig)


def run(args: argparse.Namespace) -> int:
    return args._experiment(args)


def _run_acceptance(args: argparse.Namespace) -> int:
    import pandas as pd
    from tqdm import tqdm

    from pipeline.experiments.acceptance import acceptance, stage_params

    try:
        noise = tuple(float(d) for d in args.noise.split(",")) if args.noise else ()
    except ValueError as exc:
        raise InputError(f"--noise: expected comma-separated degrees, got {args.noise!r}") from exc
    for needed in (
        args.ingest / "bodies.parquet",
        args.retarget / "joints.parquet",
        args.retarget / "subjects.parquet",
    ):
        if not needed.is_file():
            raise InputError(f"{needed}: not found (run the pipeline first: `dvc repro` or `mocap-ioc run`)")
    methods = tuple(m for m in args.methods.split(",") if m)
    params = stage_params(args.params)
    args.out.mkdir(parents=True, exist_ok=True)
    with tqdm(total=(4 + len(noise)) * len(methods), desc="acceptance", unit="learner", file=sys.stderr) as bar:
        table = acceptance(
            args.fixtures,
            args.ingest,
            args.retarget,
            params,
            noise,
            args.seed,
            methods,
            progress=lambda row: bar.update(1),
        )
    _atomic_write(args.out / "acceptance.csv", lambda p: table.to_csv(p, index=False, float_format="%.6g"))
    with pd.option_context("display.float_format", "{:.4g}".format, "display.width", 120):
        print(table.to_string(index=False))
    print(f"wrote {args.out / 'acceptance.csv'}")
    return 0


def _run_people(args: argparse.Namespace) -> int:
    import numpy as np
    from tqdm import tqdm

    from pipeline.evaluation import (
        evaluation_figure,
        example_reaches,
        paths_frame,
        wrist_paths,
    )
    from pipeline.experiments.acceptance import stage_params
    from pipeline.experiments.people import leave_one_person_out
    from pipeline.features import FEATURE_NAMES
    from pipeline.io.store import published_together, read_table, write_table
    from pipeline.ioc.sampling import features_array
    from pipeline.segment.context_table import contexts_by_demo
    from pipeline.viz.stage_outputs import save_stage_rrd

    paths = {n: args.segment_dir / f"{n}.parquet" for n in ("demos", "contexts", "reaches")}
    paths["features"] = args.sample_dir / "features.parquet"
    for path in paths.values():
        if not path.is_file():
            raise InputError(f"{path}: not found (run `mocap-ioc segment` and `mocap-ioc sample` first)")
    tables = {n: read_table(p).to_pandas() for n, p in paths.items()}
    params = stage_params(args.params)
    features = features_array(tables.pop("features"), str(paths["features"]))
    with tqdm(desc="people", unit="person", file=sys.stderr) as bar:
        result = leave_one_person_out(
            tables["demos"],
            tables["contexts"],
            tables["reaches"],
            features,
            params["learn"],
            params["evaluate"],
            by=args.by,
            boundary=args.boundary,
            sources=tuple(str(paths[n]) for n in ("demos", "contexts", "reaches")),
            progress=lambda person: bar.set_postfix_str(person) or bar.update(1),
        )
    table = result.per_reach
    learned = table[table["method"] == "learned"]
    ctx = contexts_by_demo(tables["contexts"], str(paths["contexts"]))
    examples = [
        (label, wrist_paths(result.plans[d], ctx[d].active_body))
        for d, label in example_reaches(dict(zip(learned["demo_id"], learned["dtw_m"])))
    ]
    figure = evaluation_figure(
        {m: g["dtw_m"].to_numpy() for m, g in table.groupby("method", sort=False)},
        examples,
        title=f"leave one person out: {table['person'].nunique()} people, "
        f"{learned.shape[0]} held-out reaches, best median first",
    )
    weights = pd.DataFrame({"feature": list(FEATURE_NAMES), **{p: w for p, w in result.weights.items()}})
    inputs = [paths["demos"], paths["contexts"], paths["reaches"]]
    with published_together(args.out, "people") as staging:
        write_table(
            table,
            staging / "people_evaluation.parquet",
            contract="evaluation",
            version="1",
            params={"learn": params["learn"], "evaluate": params["evaluate"], "by": args.by, "boundary": args.boundary},
            inputs=inputs,
        )
        result.summary.to_csv(staging / "people_summary.csv", index=False, float_format="%.6g")
        weights.to_csv(staging / "people_weights.csv", index=False, float_format="%.6g")
        write_table(
            paths_frame(result.plans),
            staging / "people_paths.parquet",
            contract="evaluation_paths",
            version="1",
            params={"by": args.by},
            inputs=inputs,
        )
        figure.savefig(staging / "people.png", dpi=110)
        (staging / "people_fits.json").write_text(json.dumps(result.fits, indent=1))
    save_stage_rrd(args.out, args.out / "people.rrd", context=[args.segment_dir])
    pooled = table.groupby("method", sort=False)[["dtw_m", "wrist_error_m"]].median()
    grid = result.summary.pivot(index="person", columns="method", values="dtw_m")[list(pooled.index)]
    with pd.option_context("display.float_format", "{:.4f}".format, "display.width", 200):
        print("median DTW (m) per held-out person and method:")
        print(grid.to_string())
        print("pooled over the held-out people:")
        print(pooled.T.to_string())
    best = pooled["dtw_m"].drop("learned").idxmin()
    print(
        f"learned {pooled.loc['learned', 'dtw_m']:.4f} m against the best baseline {best} "
        f"{pooled.loc[best, 'dtw_m']:.4f} m; learned beats every baseline: "
        f"{bool(np.all(pooled.loc['learned', 'dtw_m'] < pooled['dtw_m'].drop('learned')))}"
    )
    print(
        f"wrote {args.out / 'people_evaluation.parquet'}, people_paths.parquet, people_summary.csv, "
        "people_weights.csv, people_fits.json, people.png, people.rrd"
    )
    return 0


def _run_recovery(args: argparse.Namespace) -> int:
    import pandas as pd
    from tqdm import tqdm

    from pipeline.experiments import recovery

    try:
        ks = tuple(int(k) for k in args.ks.split(","))
    except ValueError as exc:
        raise InputError(f"--ks: expected comma-separated integers, got {args.ks!r}") from exc
    if args.runs < 1 or any(k < 1 for k in ks):
        raise InputError("--runs and every K must be positive")
    settings = recovery.RecoverySettings(ks=ks, runs=args.runs, seed=args.seed)
    if args.sigma is not None:
        settings.sigma = args.sigma
    args.out.mkdir(parents=True, exist_ok=True)
    with tqdm(total=len(ks) * args.runs, desc="recovery", unit="plan", file=sys.stderr) as bar:
        rows, paths, scene = recovery.run(settings, progress=bar)
    table = pd.DataFrame(rows)
    _atomic_write(args.out / "recovery.csv", lambda p: table.to_csv(p, index=False, float_format="%.6g"))
    _plots(table, paths, scene, args.out)
    summary = table.groupby("k").agg(
        gap_recovered_mean=("gap_recovered", "mean"),
        gap_recovered_std=("gap_recovered", "std"),
        gap_random_mean=("gap_random", "mean"),
        gap_floor_mean=("gap_floor", "mean"),
        cosine_mean=("cosine", "mean"),
    )
    with pd.option_context("display.float_format", "{:.4g}".format, "display.width", 120):
        print(summary.to_string())
    ratio = summary.gap_recovered_mean.iloc[-1] / summary.gap_random_mean.iloc[-1]
    print(f"K={summary.index[-1]}: mean recovered gap / mean random gap = {ratio:.3g}")
    print(f"wrote {args.out / 'recovery.csv'}, {args.out / 'recovery.png'}, {args.out / 'trajectories.png'}")
    return 0
