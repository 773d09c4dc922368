"""Every take of a folder retargeted: where each take's rows are (:class:`TakeSources`), which takes to
retarget and with whose subject specs (:func:`plan_takes`: a rerun keeps the takes whose inputs did not change),
and each take retargeted by a task that reads that take's rows alone (:func:`retarget_each`), so that no process
holds every take's markers; :func:`retarget_takes` collects the whole tables."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from pipeline.parallel import Executor, parallel_map

if TYPE_CHECKING:
    import pandas as pd

    from pipeline.retarget.settings import RetargetParams
    from pipeline.retarget.take import SubjectSpec


@dataclass(frozen=True)
class TakeSources:
    """Where a take's rows are: the markers table, and the bodies and static trials tables if there are any.
    A task reads its own take from them (``pipeline.io.store.read_take``), so no process holds every take."""

    markers: Path
    bodies: Path | None
    static: Path | None

    def read(self, take: str) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
        """The markers, bodies and static trials of ``take``, with the columns of the whole tables."""
        import pandas as pd

        from pipeline.io.store import read_take, table_schema

        markers = read_take(self.markers, take, contract="markers").to_pandas()
        bodies = (
            read_take(self.bodies, take, contract="bodies").to_pandas()
            if self.bodies is not None
            else pd.DataFrame(columns=["take", "time_ns", "subject", "body", "x", "y", "z", "qx", "qy", "qz", "qw"])
        )
        static = (
            read_take(self.static, take, contract="static_markers").to_pandas()
            if self.static is not None
            else table_schema(self.markers).empty_table().to_pandas()
        )
        return markers, bodies, static


def _present(specs: dict[str, SubjectSpec], markers: pd.DataFrame, bodies: pd.DataFrame) -> dict[str, SubjectSpec]:
    """The specs of the subjects seen in a take's markers or bodies."""
    seen = set(markers["subject"]) | set(bodies["subject"])
    return {k: v for k, v in specs.items() if k in seen}


def _retarget_one(
    sources: TakeSources,
    take: str,
    specs: dict[str, SubjectSpec],
    params: RetargetParams,
    progress: Callable[[str], None] | None = None,
):
    """One take: its rows read here, in the task, and retargeted with the specs of its subjects."""
    from pipeline.errors import InputError
    from pipeline.retarget.take import retarget_take

    markers, bodies, static = sources.read(take)
    here = _present(specs, markers, bodies)
    try:
        return retarget_take(markers, bodies, here, params, static=static, progress=progress)
    except InputError as exc:  # the take's message names the take and subject; the user also needs the table
        raise InputError(f"{sources.markers}: {exc}") from exc


@dataclass(frozen=True)
class RetargetRun:
    """The takes retargeted (their subjects and joints), each take's input digest, and the takes kept."""

    subjects: pd.DataFrame
    joints: pd.DataFrame
    digests: dict[str, str]
    kept: set[str]


@dataclass(frozen=True)
class TakePlan:
    """The takes to retarget, in take order, with where their rows are and each one's subject specs; each
    take's input digest, and the takes kept as they were published."""

    sources: TakeSources
    takes: list[str]
    specs: dict[str, dict[str, SubjectSpec]]
    digests: dict[str, str]
    kept: set[str]


def plan_takes(
    in_dir: Path,
    specs: dict[str, SubjectSpec],
    take_specs: dict[str, dict[str, SubjectSpec]] | None = None,
    current: Callable[[dict[str, str]], set[str]] | None = None,
) -> TakePlan:
    """The takes of ``in_dir``; ``current`` (each take's digest of its markers, bodies, static trials and
    subject specs → the takes whose published tables are current) names the takes not retargeted again."""
    import hashlib

    from pipeline.io.store import column_values, combine_digests, partition_digests, record_table

    in_dir = Path(in_dir).absolute()  # the tasks may run in other processes, on other machines
    bodies_path, static_path = in_dir / "bodies.parquet", in_dir / "static_markers.parquet"
    sources = TakeSources(
        in_dir / "markers.parquet",
        bodies_path if bodies_path.exists() else None,
        static_path if static_path.exists() else None,
    )
    tables = [p for p in (sources.markers, sources.bodies, sources.static) if p is not None]
    for path in tables:  # hashed for the provenance once here; the tasks read their takes
        record_table(path)
    takes = sorted(set(column_values(sources.markers)) | set(column_values(sources.bodies) if sources.bodies else ()))
    own = {take: (take_specs or {}).get(take, specs) for take in takes}
    digests, kept = {}, set()
    if current is not None:  # each take's rows read once more, one take at a time, for its digest
        per_table: list[dict[str, str]] = [{}, {}, {}]
        spec_digests = {}
        for take in takes:
            rows = sources.read(take)
            for digest, t in zip(per_table, rows):
                digest.update(partition_digests(t, t["take"].astype(str)))
            here = _present(own[take], rows[0], rows[1])
            spec_digests[take] = hashlib.sha256(repr(sorted(here.items())).encode()).hexdigest()
        digests = combine_digests(*per_table, spec_digests)
        kept = current(digests)
        takes = [t for t in takes if t not in kept]
    return TakePlan(sources, takes, own, digests, kept)


def retarget_each(
    plan: TakePlan, params: RetargetParams, progress: bool = True, workers: int | Executor = 1
) -> Iterator[tuple[pd.DataFrame, pd.DataFrame]]:
    """Each planned take's subjects and joints, sorted by subject (and frame), in take order as they are done
    (the whole tables' order, sorted by take first), on the executor ``workers``."""
    from tqdm import tqdm

    bar = tqdm(total=len(plan.takes), desc="retarget", unit="take", file=sys.stderr, disable=not progress)
    executor = workers if isinstance(workers, Executor) else Executor(workers=int(workers))
    if executor.executor == "dask" or (executor.workers > 1 and len(plan.takes) > 1):
        tasks = [(take, plan.specs[take], params) for take in plan.takes]
        results = parallel_map(_retarget_one, tasks, executor, shared=(plan.sources,))  # in take order
    else:

        def postfix(take: str) -> Callable[[str], None]:  # the bar names the take and subject being retargeted
            return lambda name: bar.set_postfix_str(f"{take}/{name}")

        results = (_retarget_one(plan.sources, take, plan.specs[take], params, postfix(take)) for take in plan.takes)
    try:
        for s, j in results:
            bar.update()
            yield (
                s.sort_values("subject", kind="stable", ignore_index=True),
                j.sort_values(["subject", "frame"], ignore_index=True),
            )
    finally:
        bar.close()


def retarget_takes(
    in_dir: Path,
    specs: dict[str, SubjectSpec],
    params: RetargetParams,
    progress: bool = True,
    workers: int | Executor = 1,
    take_specs: dict[str, dict[str, SubjectSpec]] | None = None,
    current: Callable[[dict[str, str]], set[str]] | None = None,
) -> RetargetRun:
    """Every take of ``in_dir``, the tables collected; ``take_specs`` (take → specs, from each log's own manifest)
    before ``specs``; the takes on the executor ``workers`` (a number: a local pool of that many processes);
    ``current`` as for :func:`plan_takes`."""
    import pandas as pd

    from pipeline.retarget.take import JOINTS_TABLE_COLUMNS, SUBJECT_COLUMNS

    plan = plan_takes(in_dir, specs, take_specs, current)
    subjects, joints = [], []
    for s, j in retarget_each(plan, params, progress, workers):
        subjects.append(s)
        joints.append(j)
    subjects_df = pd.concat(subjects, ignore_index=True) if subjects else pd.DataFrame(columns=SUBJECT_COLUMNS)
    joints_df = pd.concat(joints, ignore_index=True) if joints else pd.DataFrame(columns=JOINTS_TABLE_COLUMNS)
    return RetargetRun(
        subjects_df.sort_values(["take", "subject"], ignore_index=True),
        joints_df.sort_values(["take", "subject", "frame"], ignore_index=True),
        plan.digests,
        plan.kept,
    )
