"""`mocap-ioc export DIR5 -o cost.yaml`: the learned cost as a file a robot planner loads (``pipeline.Cost``).

Writes the weights, normalisers and identifiable flags of ``DIR5/weights.parquet``, the features' version and
the active person's body (the default adult, or a subject calibrated by ``retarget``: ``--subjects``,
``--subject``, ``--take``); with ``--urdf``, that body as ``body.urdf`` beside the cost. The format is
``pipeline/schemas/cost.md``. Both files are published together or not at all.

The science is imported when the stage runs, so ``mocap-ioc export --help`` starts at once.
"""

from __future__ import annotations

import argparse
from pathlib import Path


def export(
    learn_dir: Path,
    output: Path,
    subjects: Path | None = None,
    subject: str | None = None,
    take: str | None = None,
    urdf: bool = False,
) -> list[Path]:
    """Read the weights (and the subject's body), build the cost, publish cost.yaml (and body.urdf)."""
    from pipeline.cost import Cost, subject_body
    from pipeline.errors import InputError
    from pipeline.human.body import DEFAULT_BODY
    from pipeline.human.urdf import to_urdf
    from pipeline.io.lineage import check_made_from
    from pipeline.io.store import is_dataset, publish, read_json, read_sha256, read_table

    weights_path = learn_dir / "weights.parquet"
    if not weights_path.exists():
        raise InputError(f"{weights_path}: not found (run `mocap-ioc learn` first)")
    if (subjects is None) != (subject is None):
        raise InputError("--subjects and --subject go together: the retarget output and the person in it")
    if take is not None and subject is None:
        raise InputError("--take needs --subject")
    if output.suffix not in (".yaml", ".yml"):
        raise InputError(f"{output}: the cost file's name must end in .yaml")
    for target in (output, *([output.parent / "body.urdf"] if urdf else [])):
        if target.is_dir():  # publishing would replace the folder, and all in it, by the file
            raise InputError(f"{target}: is a folder, cannot be replaced by a file")
    inputs = [weights_path]
    source = {"weights": str(weights_path)}
    metrics_path = learn_dir / "learn_metrics.json"
    if metrics_path.exists():
        source["method"] = read_json(metrics_path, "learn metrics file", expect=dict).get("method")
        inputs.append(metrics_path)
    body = DEFAULT_BODY
    if subjects is not None:
        subjects_path = subjects / "subjects.parquet" if subjects.is_dir() and not is_dataset(subjects) else subjects
        table = read_table(subjects_path, contract="subjects").to_pydict()
        check_made_from(weights_path, [subjects_path])  # the body of a person the cost was learned on
        body = subject_body(table, subject, take, str(subjects_path))
        inputs.append(subjects_path)
        source |= {"subjects": str(subjects_path), "subject": subject, "take": take}
    weights = read_table(weights_path, contract="weights").to_pydict()
    source["weights_sha256"] = read_sha256(weights_path)
    cost = Cost.from_weights(weights, body, source, str(weights_path))
    files = {output.name: cost.to_yaml()}
    if urdf:
        files["body.urdf"] = to_urdf(body, name=subject or "human")
    params = {"subject": subject, "take": take, "urdf": urdf}
    return publish(output.parent, {}, files, params=params, inputs=inputs)


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("input", type=Path, help="learn output directory (weights.parquet)")
    parser.add_argument("-o", "--output", type=Path, required=True, help="the cost file to write (e.g. cost.yaml)")
    parser.add_argument(
        "--subjects",
        type=Path,
        default=None,
        help="retarget output directory (or its subjects.parquet): take the body of --subject",
    )
    parser.add_argument("--subject", default=None, help="the person whose calibrated body the cost carries")
    parser.add_argument("--take", default=None, help="the take of --subject's calibration, if there are several")
    parser.add_argument("--urdf", action="store_true", help="also write the body as body.urdf beside the cost file")


def run(args: argparse.Namespace) -> int:
    paths = export(args.input, args.output, args.subjects, args.subject, args.take, args.urdf)
    print("export: wrote " + ", ".join(str(p) for p in paths))
    return 0
