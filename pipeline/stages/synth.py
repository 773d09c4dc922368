"""Synth: write a synthetic two-person session as MCAP, with its ground truth beside it.

``mocap-ioc synth -o LOG.mcap [--seed S] [--reaches N] [--markerset NAME]`` writes

* ``LOG.mcap``: the people's markers (``mocap4r2_msgs/Markers`` on ``/markers``, named ``<person>:<marker>``),
  the objects and any tracked bodies of the marker set (``mocap4r2_msgs/RigidBodies``), and the take manifest
  as metadata, so ``mocap-ioc ingest LOG.mcap`` needs nothing else;
* ``LOG.truth.json``: weights by feature name, segment lengths, objects, reach and retreat boundaries
  (frames and ns), planner settings;
* ``LOG.truth.parquet``: the true configurations in the layout of the ``joints`` table;
* ``LOG.plans.parquet``: each reach's planned waypoints (``reach, i, time_ns``, 15 joints).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

DEFAULT_MARKERSET = "authors"


def truth_paths(log: Path) -> tuple[Path, Path]:
    """``LOG.truth.json`` and ``LOG.truth.parquet`` beside ``LOG.mcap``."""
    stem = log.with_suffix("")
    return stem.with_name(stem.name + ".truth.json"), stem.with_name(stem.name + ".truth.parquet")


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-o", "--output", type=Path, required=True, metavar="LOG.mcap", help="the MCAP log to write")
    parser.add_argument("--seed", type=int, default=0, help="random seed: the session is a function of it")
    parser.add_argument("--reaches", type=int, default=12, metavar="N", help="number of reaches (alternating people)")
    parser.add_argument(
        "--markerset",
        default=DEFAULT_MARKERSET,
        help="marker set name in pipeline/schemas/markersets/ or a YAML path; 'model' for skin markers "
        f"near the model's points (default {DEFAULT_MARKERSET})",
    )
    parser.add_argument("--rate", type=float, default=120.0, metavar="HZ", help="frame rate")
    parser.add_argument(
        "--polish",
        type=int,
        default=None,
        metavar="ITERATIONS",
        help="L-BFGS iterations that take each STOMP plan to a stationary point of its cost "
        "(the main cost of a session; 0 for STOMP only; default SessionSettings')",
    )
    parser.add_argument(
        "--max-cross-body",
        type=float,
        default=None,
        metavar="M",
        help="the right hand reaches only objects at most M metres to the person's left of their pelvis "
        "(0: none across the body's midline; default: any object)",
    )
    parser.add_argument("--take", help="take name (default synth_<seed>)")


def run(args: argparse.Namespace) -> int:
    from pipeline.errors import InputError
    from pipeline.human.markersets import load_markerset
    from pipeline.io.mcap_writer import write_recording
    from pipeline.io.store import write_json_atomic, write_table
    from pipeline.synth.markers import model_point_markers
    from pipeline.synth.session import SessionSettings, generate_session

    if args.polish is None:
        args.polish = SessionSettings().polish_iterations
    markerset = model_point_markers() if args.markerset == "model" else load_markerset(args.markerset)
    if args.reaches < 1:
        raise InputError(f"--reaches {args.reaches}: need at least one reach")
    if args.seed < 0:  # numpy's generators take non-negative seeds only (a ValueError traceback)
        raise InputError(f"--seed {args.seed}: expected a whole number >= 0")
    if not args.rate > 0 or args.polish < 0:
        raise InputError(f"--rate {args.rate} must be > 0 and --polish {args.polish} ≥ 0")
    settings = SessionSettings(
        n_reaches=args.reaches,
        rate_hz=args.rate,
        polish_iterations=args.polish,
        max_cross_body_m=args.max_cross_body,
    )
    session = generate_session(args.seed, settings, markerset, take=args.take)
    log = Path(args.output)
    log.parent.mkdir(parents=True, exist_ok=True)
    json_path, parquet_path = truth_paths(log)
    write_table(
        session.plans_table(),
        parquet_path.with_name(parquet_path.name.replace(".truth.", ".plans.")),
        contract="synth_plans",
        version="1",
        params={"seed": args.seed, "reaches": args.reaches},
        inputs=[],
    )
    write_table(
        session.joints_table(),
        parquet_path,
        contract="synth_truth_joints",
        version="1",
        params={
            "seed": args.seed,
            "reaches": args.reaches,
            "markerset": markerset.name,
            "rate_hz": args.rate,
            "polish": args.polish,
            "max_cross_body_m": args.max_cross_body,
        },
        inputs=[],
    )
    write_json_atomic(session.truth(), json_path)
    write_recording(session.recording(), log, manifest=session.manifest())
    print(
        f"mocap-ioc synth: {len(session.reaches)} reaches, {len(session.time_ns)} frames "
        f"({len(session.time_ns) / args.rate:.1f} s) -> {log}, {json_path.name}, {parquet_path.name}",
        file=sys.stderr,
    )
    return 0
