"""`mocap-ioc experiment recovery|acceptance|people|goals|curve|predict-people`.

recovery: Figures 2 and 3 of the paper, as CSV, PNG and a printed table. acceptance: the cosine of the
learned to the true weights on the fixtures, input by input (``pipeline.experiments.acceptance``). people:
leave-one-person-out against the classic models of reaching (``pipeline.experiments.people``). goals: goal
inference from a reach's prefix against the hand's direction (``pipeline.experiments.goals``). curve: held-out
DTW against the number of training reaches on the leave-one-person-out folds (``pipeline.experiments.curve``).
predict-people: receding-horizon prediction of each person's reaches by the cost learned without them
(``pipeline.experiments.predict_people``).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

from pipeline.errors import InputError
from pipeline.planning.settings import BOUNDARIES

if TYPE_CHECKING:
    import pandas as pd


def add_boundary_argument(parser: argparse.ArgumentParser) -> None:
    """``--boundary``, one definition for every experiment that replans held-out reaches."""
    parser.add_argument(
        "--boundary",
        choices=BOUNDARIES,
        default=None,
        help="what a plan keeps of the person's, overriding the planner section's boundary: its end positions "
        "(ends), or its end velocities too, from the first and last two waypoints as recorded (demo) or from a "
        "least-squares quadratic over each end's boundary_window_s (fit); see pipeline/planning/boundary.py",
    )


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
        "--params",
        type=Path,
        default=None,
        help="params.yaml (its segment, sample, learn, planner and evaluate sections)",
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
        help="output directory (evaluation.parquet, evaluation_paths.parquet, people_summary.csv, "
        "people_weights.csv, people_fits.json, people.png, people.rrd)",
    )
    pp.add_argument("--params", type=Path, default=None, help="params.yaml (its learn, planner and evaluate sections)")
    pp.add_argument(
        "--by",
        choices=("active", "subject"),
        default="active",
        help="a person is the reaching person's name (active, default) or take/name (subject)",
    )
    add_boundary_argument(pp)
    pp.set_defaults(_experiment=_run_people)

    g = sub.add_parser("goals", help="goal inference: a posterior over the candidate goals from 25/50/75 %% of a reach")
    g.add_argument("segment_dir", type=Path, help="segment output (demos, contexts, reaches)")
    g.add_argument(
        "learn_dir",
        type=Path,
        nargs="?",
        help="learn output (weights.parquet, learn_metrics.json: one cost, its held-out reaches) or a goals output "
        "(goals_costs.csv: a cost per left-out person); omit it with --by-person",
    )
    g.add_argument(
        "--out",
        type=Path,
        required=True,
        help="output directory (goals.parquet, goals_summary.csv, goals_metrics.json)",
    )
    g.add_argument(
        "--by-person",
        type=Path,
        default=None,
        metavar="SAMPLE_DIR",
        help="learn a cost without each person from this sample output (leave one person out) and infer that "
        "person's goals with it; the costs go to goals_costs.csv",
    )
    g.add_argument("--params", type=Path, default=None, help="params.yaml (its learn and evaluate sections)")
    g.add_argument("--by", choices=("active", "subject"), default="active", help="who a person is (as for people)")
    g.add_argument("--fractions", type=str, default="0.25,0.5,0.75", help="observed fractions (default 0.25,0.5,0.75)")
    g.add_argument(
        "--iterations", type=int, default=50, help="polish iterations of each cost-to-go (0: the quintic; default 50)"
    )
    g.add_argument(
        "--calibration", type=int, default=8, help="training reaches per left-out person that fit T (default 8)"
    )
    g.add_argument(
        "--window", type=int, default=40, help="prefix waypoints the junction state is fitted to (default 40)"
    )
    g.add_argument(
        "--every-s",
        type=float,
        default=0.0,
        help="stream the inference as predict does: an update every EVERY_S s of the reach, each warm-started from "
        "the previous one (default 0: infer each fraction afresh, the accurate inference; 0.1 is predict's 10 Hz)",
    )
    g.add_argument(
        "--warm-iterations",
        type=int,
        default=3,
        help="polish iterations of a warm-started update (default 3; the first update uses --iterations)",
    )
    g.add_argument(
        "--restart",
        action="store_true",
        help="each streamed update also polishes the quintic --warm-iterations times and keeps the cheaper",
    )
    g.add_argument(
        "--rest",
        action="store_true",
        help="each goal's completion ends at rest there, as predict's replan does (default: its position only)",
    )
    g.add_argument(
        "--anchor-s",
        type=float,
        default=0.0,
        help="measure the regret from the state ANCHOR_S s into the reach instead of from rest at its start (default 0)",
    )
    g.add_argument(
        "--start-s",
        type=float,
        default=0.0,
        help="V_g(ξ_0) leaves the start with the velocity and acceleration of a quadratic fitted to the reach's first "
        "START_S s, not from rest (default 0: from rest)",
    )
    g.add_argument(
        "--free-start",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="V_g(ξ_0) is the cheapest whole reach from the start, its start velocity free (the default unless "
        "--start-s or --anchor-s is given; --no-free-start: from rest, as until session 21)",
    )
    g.add_argument(
        "--explore",
        type=int,
        default=None,
        help="STOMP iterations exploring each V_g(ξ_0) plan before its polish (0: the quintic's polish alone; "
        "default pipeline.prediction.goal.EXPLORE_ITERATIONS, 60)",
    )
    g.add_argument("--workers", type=int, default=1, help="processes sharing the reaches (default 1)")
    g.set_defaults(_experiment=_run_goals)
    c = sub.add_parser("curve", help="learning curve: held-out DTW against training reaches, leave one person out")
    c.add_argument("segment_dir", type=Path, help="segment output (demos, contexts, reaches) with >= 3 people")
    c.add_argument("sample_dir", type=Path, help="sample output of the same segment output (features.parquet)")
    c.add_argument(
        "--out", type=Path, required=True, help="output directory (curve.parquet, curve_summary.csv, curve.png)"
    )
    c.add_argument("--params", type=Path, default=None, help="params.yaml (its learn and evaluate sections)")
    c.add_argument(
        "--sizes", type=str, default="5,10,20", help="comma-separated training sizes below all (default 5,10,20)"
    )
    c.add_argument("--repeats", type=int, default=3, help="random training subsets per size below all (default 3)")
    c.add_argument("--seed", type=int, default=0, help="of the training subsets")
    c.add_argument("--by", choices=("active", "subject"), default="active", help="as for `experiment people`")
    add_boundary_argument(c)
    c.set_defaults(_experiment=_run_curve)

    pr = sub.add_parser(
        "predict-people", help="predict each person's reaches while they happen by a cost learned without them"
    )
    pr.add_argument("segment_dir", type=Path, help="segment output (demos, contexts, reaches) with >= 3 people")
    pr.add_argument("sample_dir", type=Path, help="sample output of the same segment output (features.parquet)")
    pr.add_argument(
        "--out",
        type=Path,
        required=True,
        help="output directory (predictions.parquet, predict_people_summary.csv, predict_people_costs.csv, "
        "predict_people_metrics.json, predict_people.png)",
    )
    pr.add_argument("--params", type=Path, default=None, help="params.yaml (its learn, evaluate and predict sections)")
    pr.add_argument("--by", choices=("active", "subject"), default="active", help="as for `experiment people`")
    pr.add_argument(
        "--costs",
        type=Path,
        default=None,
        help="the costs learned without each person, from an earlier run (predict_people_costs.csv or goals' "
        "goals_costs.csv of the same inputs): skips the learning",
    )
    pr.set_defaults(_experiment=_run_predict_people)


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
    from pipeline.io.params_spec import check_value

    try:
        noise = tuple(float(d) for d in args.noise.split(",")) if args.noise else ()
    except ValueError as exc:
        raise InputError(f"--noise: expected comma-separated degrees, got {args.noise!r}") from exc
    methods = tuple(m for m in args.methods.split(",") if m)
    for method in methods:  # before the inputs: an unknown learner was named only after the fixtures were read
        check_value("learn", "method", method, "--methods")
    for needed in (
        args.ingest / "bodies.parquet",
        args.retarget / "joints.parquet",
        args.retarget / "subjects.parquet",
    ):
        if not needed.exists():
            raise InputError(f"{needed}: not found (run the pipeline first: `dvc repro` or `mocap-ioc run`)")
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


def _fold_inputs(segment_dir: Path, sample_dir: Path):
    """The segment tables and the sampled features a leave-one-person-out experiment reads: (paths, the demos,
    contexts and reaches tables, ``features_array``); a missing file is an InputError naming it."""
    from pipeline.io.lineage import check_made_from
    from pipeline.io.store import read_table
    from pipeline.ioc.sampling import features_array

    paths = {n: segment_dir / f"{n}.parquet" for n in ("demos", "contexts", "reaches")}
    paths["features"] = sample_dir / "features.parquet"
    for path in paths.values():
        if not path.exists():
            raise InputError(f"{path}: not found (run `mocap-ioc segment` and `mocap-ioc sample` first)")
    tables = {n: read_table(p).to_pandas() for n, p in paths.items()}
    check_made_from(paths["features"], [paths["demos"], paths["contexts"]], made="sampled", role="SAMPLE_DIR")
    return paths, tables, features_array(tables.pop("features"), str(paths["features"]))


def _learn_fold_costs(tables: dict, features, params: dict, by: str, sources, desc: str) -> dict:
    """``goals.fold_costs`` on the fold inputs, a progress bar per person learned."""
    from tqdm import tqdm

    from pipeline.experiments.goals import fold_costs

    with tqdm(desc=desc, unit="person", file=sys.stderr) as bar:
        return fold_costs(
            tables["demos"],
            tables["contexts"],
            tables["reaches"],
            features,
            params["learn"],
            params["evaluate"],
            by=by,
            sources=sources,
            progress=lambda p: bar.set_postfix_str(p) or bar.update(1),
        )


def _run_people(args: argparse.Namespace) -> int:
    import io

    import numpy as np
    import pandas as pd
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
    from pipeline.io.store import check_output_dir, publish
    from pipeline.segment.context_table import contexts_by_demo
    from pipeline.viz.stage_outputs import save_stage_rrd

    check_output_dir(args.out)  # before the work, not after it
    paths, tables, features = _fold_inputs(args.segment_dir, args.sample_dir)
    params = stage_params(args.params)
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
    png = io.BytesIO()
    figure.savefig(png, format="png", dpi=110)
    publish(
        args.out,
        {"evaluation": table, "evaluation_paths": paths_frame(result.plans)},
        {
            "people_summary.csv": result.summary.to_csv(index=False, float_format="%.6g"),
            "people_weights.csv": weights.to_csv(index=False, float_format="%.6g"),
            "people.png": png.getvalue(),
            "people_fits.json": result.fits,
        },
        params={
            "learn": params["learn"],
            "evaluate": params["evaluate"],
            "by": args.by,
            "boundary": args.boundary or params["evaluate"].get("boundary"),
        },
        inputs=inputs,
    )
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
        f"wrote {args.out / 'evaluation.parquet'}, evaluation_paths.parquet, people_summary.csv, "
        "people_weights.csv, people_fits.json, people.png, people.rrd"
    )
    return 0


def _curve_progress(done: dict, rows: pd.DataFrame, out: Path) -> None:
    """Print one learn's summary; keep the rows so far beside the output (an interrupted run keeps them)."""
    print(f"curve: {done}", file=sys.stderr, flush=True)
    partial = out.with_name(out.name + ".partial.csv")
    _atomic_write(partial, lambda p: rows.to_csv(p, index=False, float_format="%.6g"))


def _run_curve(args: argparse.Namespace) -> int:
    import pandas as pd

    from pipeline.experiments.acceptance import stage_params
    from pipeline.experiments.curve import curve_figure, curve_summary, learning_curve
    from pipeline.io.store import check_output_dir, publishing, write_table

    try:
        sizes = tuple(int(n) for n in args.sizes.split(",") if n)
    except ValueError as exc:
        raise InputError(f"--sizes: expected comma-separated integers, got {args.sizes!r}") from exc
    # before the inputs are read and the baselines planned (minutes on a real set)
    if any(n < 1 for n in sizes):
        raise InputError(f"--sizes: expected training sizes ≥ 1, got {args.sizes!r}")
    if args.repeats < 1:
        raise InputError(f"--repeats: expected ≥ 1, got {args.repeats}")
    check_output_dir(args.out)  # before the work, not after it
    paths, tables, features = _fold_inputs(args.segment_dir, args.sample_dir)
    params = stage_params(args.params)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    table = learning_curve(
        tables["demos"],
        tables["contexts"],
        tables["reaches"],
        features,
        params["learn"],
        params["evaluate"],
        sizes=sizes,
        repeats=args.repeats,
        seed=args.seed,
        by=args.by,
        boundary=args.boundary,
        sources=tuple(str(paths[n]) for n in ("demos", "contexts", "reaches")),
        progress=lambda done, rows: _curve_progress(done, rows, args.out),
    )
    summary = curve_summary(table)
    figure = curve_figure(table)
    run_params = {
        "learn": params["learn"],
        "evaluate": params["evaluate"],
        "sizes": list(sizes),
        "repeats": args.repeats,
        "seed": args.seed,
        "by": args.by,
        "boundary": args.boundary or params["evaluate"].get("boundary"),
    }
    with publishing(args.out, run_params, list(paths.values())) as pub:
        # named for the experiment, not the contract (training_curve), as README and the tests know it
        write_table(
            table,
            pub.staging / "curve.parquet",
            contract="training_curve",
            version="1",
            params=run_params,
            inputs=list(paths.values()),
        )
        pub.file("curve_summary.csv", summary.to_csv(index=False, float_format="%.6g"))
        figure.savefig(pub.staging / "curve.png", dpi=110)
    with pd.option_context("display.float_format", "{:.4f}".format, "display.width", 200):
        print("median held-out DTW (m), pooled over the held-out people, by training reaches:")
        print(summary.to_string(index=False))
    args.out.with_name(args.out.name + ".partial.csv").unlink(missing_ok=True)
    print(f"wrote {args.out / 'curve.parquet'}, curve_summary.csv, curve.png")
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
    if args.sigma is not None and not 0 < args.sigma <= 1:  # else refused by the sampler, unnamed, after the plans
        raise InputError(f"--sigma: expected a fraction of each joint's range in (0, 1], got {args.sigma:g}")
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


def _run_goals(args: argparse.Namespace) -> int:
    import pandas as pd
    from tqdm import tqdm

    from pipeline.experiments.acceptance import stage_params
    from pipeline.experiments.goals import FoldCost, goal_experiment
    from pipeline.features import FEATURE_NAMES
    from pipeline.io.lineage import check_made_from
    from pipeline.io.store import check_output_dir, publish, read_json, read_table
    from pipeline.ioc.sampling import features_array

    try:
        fractions = tuple(float(f) for f in args.fractions.split(","))
    except ValueError as exc:
        raise InputError(f"--fractions: expected comma-separated numbers, got {args.fractions!r}") from exc
    if not fractions or any(not 0 < f < 1 for f in fractions):
        raise InputError(f"--fractions: every fraction must lie in (0, 1), got {args.fractions!r}")
    if args.iterations < 0 or args.calibration < 0:
        raise InputError("--iterations and --calibration must be ≥ 0")
    if args.explore is None:
        from pipeline.prediction.goal import EXPLORE_ITERATIONS

        args.explore = EXPLORE_ITERATIONS
    if args.explore < 0:
        raise InputError("--explore must be ≥ 0")
    if args.window < 3 or args.workers < 1:
        raise InputError("--window must be ≥ 3 and --workers ≥ 1")
    if not args.every_s >= 0 or args.warm_iterations < 0 or not args.anchor_s >= 0:
        raise InputError("--every-s, --warm-iterations and --anchor-s must be ≥ 0")
    if not args.start_s >= 0 or (args.start_s > 0 and args.anchor_s > 0):
        raise InputError("--start-s must be ≥ 0, and --start-s and --anchor-s cannot both be given")
    if args.free_start and (args.start_s > 0 or args.anchor_s > 0):
        raise InputError("--free-start cannot be given with --start-s or --anchor-s")
    if args.free_start is None:
        args.free_start = not (args.start_s > 0 or args.anchor_s > 0)
    if (args.learn_dir is None) == (args.by_person is None):
        raise InputError("experiment goals: give LEARN_DIR or --by-person SAMPLE_DIR (one of them)")
    check_output_dir(args.out)  # before the work, not after it
    paths = {n: args.segment_dir / f"{n}.parquet" for n in ("demos", "contexts", "reaches")}
    for path in paths.values():
        if not path.exists():
            raise InputError(f"{path}: not found (run `mocap-ioc segment` first)")
    tables = {n: read_table(p).to_pandas() for n, p in paths.items()}
    sources = tuple(str(paths[n]) for n in ("demos", "contexts", "reaches"))
    params = stage_params(args.params)
    inputs = list(paths.values())
    heldout = None
    if args.by_person is not None:
        features_path = args.by_person / "features.parquet"
        if not features_path.exists():
            raise InputError(f"{features_path}: not found (run `mocap-ioc sample` first)")
        inputs.append(features_path)
        features = features_array(read_table(features_path).to_pandas(), str(features_path))
        check_made_from(features_path, [paths["demos"], paths["contexts"]], made="sampled", role="SAMPLE_DIR")
        costs = _learn_fold_costs(tables, features, params, args.by, sources, "goals: learn")
    elif (args.learn_dir / "goals_costs.csv").is_file():
        costs_path = args.learn_dir / "goals_costs.csv"
        if (args.learn_dir / "goals.parquet").is_file():  # its provenance says what the costs were learned from
            check_made_from(args.learn_dir / "goals.parquet", paths.values())
        inputs.append(costs_path)
        costs = _read_fold_costs(costs_path)
    else:
        weights_path, metrics_path = args.learn_dir / "weights.parquet", args.learn_dir / "learn_metrics.json"
        for p in (weights_path, metrics_path):
            if not p.is_file():
                raise InputError(f"{p}: not found (LEARN_DIR is a learn output or a goals output with goals_costs.csv)")
        check_made_from(weights_path, paths.values())
        inputs += [weights_path, metrics_path]
        weights = read_table(weights_path, contract="weights").to_pandas().set_index("feature").loc[list(FEATURE_NAMES)]
        costs = {
            "all": FoldCost(
                weights["weight"].to_numpy(dtype=float),
                weights["normaliser"].to_numpy(dtype=float),
                weights["identifiable"].to_numpy(dtype=bool),
            )
        }
        heldout = set(read_json(metrics_path, "learn metrics file", expect=dict).get("heldout_reaches", []))
    with tqdm(desc="goals: infer", unit="reach", file=sys.stderr) as bar:
        result = goal_experiment(
            tables["demos"],
            tables["contexts"],
            tables["reaches"],
            costs,
            heldout=heldout,
            by=args.by,
            fractions=fractions,
            iterations=args.iterations,
            calibration=args.calibration,
            window=args.window,
            every_s=args.every_s,
            warm_iterations=args.warm_iterations,
            restart=args.restart,
            rest=args.rest,
            anchor_s=args.anchor_s,
            start_s=args.start_s,
            free_start=args.free_start,
            explore=args.explore,
            workers=args.workers,
            sources=sources,
            progress=bar.update,
        )
    table = result.table.sort_values(["fold", "reach_id", "fraction", "candidate"], kind="stable").reset_index(
        drop=True
    )
    summary = result.summary
    metrics = {
        "accuracy": {f"{r.role}/{r.method}/{r.fraction:g}": r.accuracy for r in summary.itertuples(index=False)},
        "temperatures": result.temperatures,
        "learn_s": {p: c.learn_s for p, c in costs.items()},
        "median_infer_s": float(table.groupby(["fold", "reach_id", "fraction"])["infer_s"].first().median()),
        "median_start_s": float(table.groupby(["fold", "reach_id"])["start_s"].first().median()),
    }
    run_params = {
        "learn": params["learn"],
        "evaluate": params["evaluate"],
        "by": args.by,
        "fractions": list(fractions),
        "iterations": args.iterations,
        "calibration": args.calibration,
        "window": args.window,
        "every_s": args.every_s,
        "warm_iterations": args.warm_iterations,
        "restart": args.restart,
        "rest": args.rest,
        "anchor_s": args.anchor_s,
        "start_s": args.start_s,
        "free_start": args.free_start,
        "explore": args.explore,
    }
    costs_frame = _costs_frame(costs)
    publish(
        args.out,
        {"goals": table},
        {
            "goals_summary.csv": summary.to_csv(index=False, float_format="%.6g"),
            "goals_costs.csv": costs_frame,
            "goals_metrics.json": metrics,
        },
        params=run_params,
        inputs=inputs,
    )
    grid = summary.pivot_table(index=["role", "method"], columns="fraction", values="accuracy", sort=False)
    with pd.option_context("display.float_format", "{:.3f}".format, "display.width", 160):
        print(f"goal accuracy per observed fraction (chance {summary['chance'].iloc[0]:.3f}):")
        print(grid.to_string())
    print(
        f"median seconds per inference {metrics['median_infer_s']:.2f} (+ {metrics['median_start_s']:.2f} once per "
        f"reach); temperatures {', '.join(f'{k} {v:.3g}' for k, v in result.temperatures.items())}"
    )
    print(f"wrote {args.out / 'goals.parquet'}, goals_summary.csv, goals_costs.csv, goals_metrics.json")
    return 0


def _read_fold_costs(path: Path) -> dict:
    import numpy as np
    import pandas as pd

    from pipeline.experiments.goals import FoldCost
    from pipeline.features import FEATURE_NAMES

    try:
        frame = pd.read_csv(path)
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: not a readable CSV ({exc})") from exc
    missing = [c for c in ("person", "feature", "weight", "normaliser", "identifiable") if c not in frame.columns]
    if missing:
        raise InputError(f"{path}: missing column(s) {', '.join(missing)}")
    costs = {}
    for person, g in frame.groupby("person", sort=True):
        g = g.set_index("feature")
        absent = [f for f in FEATURE_NAMES if f not in g.index]
        if absent:
            raise InputError(f"{path}: person {person}: missing feature(s) {', '.join(absent[:3])}")
        g = g.loc[list(FEATURE_NAMES)]
        w, s = g["weight"].to_numpy(dtype=float), g["normaliser"].to_numpy(dtype=float)
        if not (np.all(np.isfinite(w)) and np.all(w >= 0) and np.all(np.isfinite(s)) and np.all(s > 0)):
            raise InputError(f"{path}: person {person}: weights must be finite ≥ 0 and normalisers finite > 0")
        learn_s = float(g["learn_s"].iloc[0]) if "learn_s" in g else 0.0
        costs[str(person)] = FoldCost(w, s, g["identifiable"].to_numpy(dtype=bool), learn_s)
    return costs


def _costs_frame(costs: dict) -> str:
    """The costs per left-out person as CSV (person, feature, weight, normaliser, identifiable, learn_s), exact
    to the last digit, as ``_read_fold_costs`` reads them back."""
    import pandas as pd

    from pipeline.features import FEATURE_NAMES

    frame = pd.concat(
        [
            pd.DataFrame(
                {
                    "person": p,
                    "feature": list(FEATURE_NAMES),
                    "weight": c.weights,
                    "normaliser": c.normaliser,
                    "identifiable": c.identifiable,
                    "learn_s": c.learn_s,
                }
            )
            for p, c in costs.items()
        ],
        ignore_index=True,
    )
    return frame.to_csv(index=False, float_format="%.17g")


def _run_predict_people(args: argparse.Namespace) -> int:
    import io

    import pandas as pd
    from tqdm import tqdm

    from pipeline.experiments.acceptance import stage_params
    from pipeline.experiments.predict_people import (
        POOLED,
        best_at,
        people_summary,
        predict_people,
        predict_people_figure,
        prediction_methods,
    )
    from pipeline.io.store import publish
    from pipeline.parallel import Executor
    from pipeline.prediction.summary import FRACTIONS
    from pipeline.stages import predict as predict_stage
    from pipeline.stages.params import resolve

    paths, tables, features = _fold_inputs(args.segment_dir, args.sample_dir)
    params = stage_params(args.params)
    params["predict"] = resolve(predict_stage.DEFAULTS, args.params, "predict", [])
    prediction_methods(params["predict"]["methods"])  # refused before any learning
    sources = tuple(str(paths[n]) for n in ("demos", "contexts", "reaches"))
    inputs = list(paths.values())
    if args.costs is not None:
        if not args.costs.is_file():
            raise InputError(f"{args.costs}: not found (--costs: a predict_people_costs.csv or goals_costs.csv)")
        inputs.append(args.costs)
        costs = _read_fold_costs(args.costs)
    else:
        costs = _learn_fold_costs(tables, features, params, args.by, sources, "predict-people: learn")
    with tqdm(desc="predict-people: predict", unit="reach", file=sys.stderr) as bar:
        table = predict_people(
            tables["demos"],
            tables["contexts"],
            tables["reaches"],
            costs,
            params["predict"],
            by=args.by,
            sources=sources,
            executor=Executor.from_params(params["evaluate"]),
            progress=bar.update,
        )
    summary = people_summary(table)
    half = best_at(summary, 0.5)
    metrics = {
        "reaches": {str(p): int(n) for p, n in table.groupby("person")["demo_id"].nunique().items()},
        "predictions": int((table["method"] == "learned").sum()),
        "learn_s": {p: c.learn_s for p, c in costs.items()},
        "best_dtw_at": {f"{round(100 * f)}%": best_at(summary, f) for f in FRACTIONS},
        "learned_best_at_50%": {p: m == "learned" for p, m in half.items()},
    }
    png = io.BytesIO()
    predict_people_figure(table).savefig(png, format="png", dpi=110)
    publish(
        args.out,
        {"predictions": table},
        {
            "predict_people_summary.csv": summary.to_csv(index=False, float_format="%.6g"),
            "predict_people_costs.csv": _costs_frame(costs),
            "predict_people_metrics.json": metrics,
            "predict_people.png": png.getvalue(),
        },
        params={
            "learn": params["learn"],
            "evaluate": params["evaluate"],
            "predict": params["predict"],
            "by": args.by,
            "costs": str(args.costs) if args.costs else None,
        },
        inputs=inputs,
    )
    grid = summary.pivot_table(index=["person", "observed"], columns="method", values="dtw_m", sort=False)
    grid = grid[list(dict.fromkeys(summary["method"]))]
    with pd.option_context("display.float_format", "{:.4f}".format, "display.width", 200):
        print("median DTW (m) of the rest of the reach, per held-out person and fraction observed:")
        print(grid.to_string())
    print(f"best at 50 % observed: {', '.join(f'{p} {m}' for p, m in half.items())} ({POOLED}: all people)")
    print(
        f"wrote {args.out / 'predictions.parquet'}, predict_people_summary.csv, predict_people_costs.csv, "
        "predict_people_metrics.json, predict_people.png"
    )
    return 0
