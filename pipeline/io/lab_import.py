"""A lab file, or a folder of Vicon Nexus CSV trials, into MCAP logs carrying their take manifests
(:mod:`pipeline.io.take_manifest`), so that every recording goes through the same ingest.

Unprefixed markers get a subject, the subjects their roles (:mod:`pipeline.io.subject_roles`), and the take its
up axis: the one given, or else the one its people's trunks point along (:mod:`pipeline.io.up_axis`; ``z``,
with a warning, when none is detected). The manifest is validated as ingest will read it before anything is
written.

Nexus CSV trials. A take's static (calibration) trial is the ``static`` file, or else the ``*_static.csv``
beside the trial whose people are the trial's (the one named like the trial's start when several are); it
is imported too, to ``static/<its stem>.mcap`` beside the take's log, and the take manifest names it
(``static:``, relative to the log). A folder of Nexus CSVs imports every trial (not the static ones, nor the
lab's ``*angles.csv`` and other CSVs that are not Nexus exports, which are returned as left out) into the
output folder, one ``<stem>.mcap`` each. ``participants`` adds each person's stature, mass and measured segment
lengths to the manifest (:mod:`pipeline.io.participants`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from pipeline.errors import InputError
from pipeline.io.lab_file import is_trial_folder, nexus_csvs, read_recording
from pipeline.io.lab_recording import Recording
from pipeline.io.manifest import UP_AXES, manifest_from_dict
from pipeline.io.subject_roles import UNPREFIXED_SUBJECT, name_unprefixed, subject_roles
from pipeline.io.take_manifest import take_manifest
from pipeline.io.up_axis import detect_up_axis

STATIC_SUFFIX = "_static"
STATIC_FOLDER = "static"


@dataclass
class ImportResult:
    """What one import wrote, for the summary."""

    recording: Recording
    manifest: dict
    output: Path
    static: ImportResult | None = None

    def moved(self, staging: Path, out_dir: Path) -> ImportResult:
        """This result with its outputs where publishing moved them from ``staging``."""
        static = self.static.moved(staging, out_dir) if self.static is not None else None
        return replace(self, output=out_dir / self.output.relative_to(staging), static=static)


def _prepare(recording: Recording, up_axis: str | None, subject: str) -> tuple[dict[str, str], str]:
    """Name unprefixed markers, guess the roles and the up axis (warnings into the recording)."""
    name_unprefixed(recording, subject)
    roles = subject_roles(recording)
    detected = detect_up_axis(recording, roles)
    if up_axis is None:
        if detected not in UP_AXES:
            found = f"the trunks point along {detected}, which ingest cannot turn" if detected else "not detected"
            recording.warnings.append(f"up axis {found}; assumed z (pass --up)")
        up_axis = detected if detected in UP_AXES else "z"
    elif detected is not None and detected != up_axis:
        recording.warnings.append(f"up axis given as {up_axis}, but the people's trunks point along {detected}")
    recording.metadata["up_axis"] = up_axis
    recording.metadata["up_axis_detected"] = detected or "none"
    return roles, up_axis


def _people(recording: Recording, roles: dict[str, str]) -> set[str]:
    return {s.subject for s in recording.markers if roles.get(s.subject) == "person"}


def find_static(trial: Path, people: set[str]) -> Path | None:
    """The ``*_static.csv`` beside ``trial`` recorded of the trial's ``people``: among those beside it, the
    one whose stem starts the trial's name (``ADL001_static`` for ``ADL001FL1``), else the only one there."""
    candidates = sorted(p for p in trial.parent.glob(f"*{STATIC_SUFFIX}.csv") if p != trial)
    if not candidates:
        return None
    named = [p for p in candidates if trial.stem.startswith(p.stem[: -len(STATIC_SUFFIX)])]
    if len(named) == 1:
        return named[0]
    named = [p for p in candidates if p.stem[: -len(STATIC_SUFFIX)] in people]
    if len(named) == 1:
        return named[0]
    return candidates[0] if len(candidates) == 1 else None


def _participants_of(
    recording: Recording, roles: dict[str, str], participants: dict[str, dict] | None, source: str | None
) -> None:
    if participants is None:
        return
    missing = sorted(_people(recording, roles) - set(participants))
    if missing:
        recording.warnings.append(f"{source}: no row for person(s) {', '.join(missing)}: no measured body parameters")


def import_file(
    path: str | Path,
    output: str | Path,
    *,
    units: str | None = None,
    up_axis: str | None = None,
    markers_as: str = "mocap4r2",
    poses_as: str = "mocap4r2_rigidbodies",
    rate_hz: float = 120.0,
    take: str | None = None,
    subject: str = UNPREFIXED_SUBJECT,
    static: str | Path | None = None,
    find_static_beside: bool = True,
    participants: dict[str, dict] | None = None,
    participants_source: str | None = None,
    statics_done: dict[Path, ImportResult] | None = None,
) -> ImportResult:
    """Read ``path``, guess roles and the up axis, and write ``output`` (MCAP with the manifest as metadata).

    A Nexus CSV trial's static trial (``static``, or found beside it) is imported to
    ``<output folder>/static/<stem>.mcap`` and named in the manifest; ``statics_done`` (static path → its
    import) spares importing one static trial again for every trial of a folder.
    """
    from pipeline.io.mcap_writer import write_recording

    path, output = Path(path), Path(output)
    recording = read_recording(path, units=units, rate_hz=rate_hz)
    roles, up_axis = _prepare(recording, up_axis, subject)
    if not output.parent.is_dir():
        raise InputError(f"{output}: the folder {output.parent} does not exist")
    static_path = Path(static) if static is not None else None
    if (
        static_path is None
        and find_static_beside
        and recording.metadata.get("format") == "nexus_csv"
        and not path.stem.endswith(STATIC_SUFFIX)
    ):
        static_path = find_static(path, _people(recording, roles))
    static_result = None
    if static_path is not None:
        static_out = output.parent / STATIC_FOLDER / f"{static_path.stem}.mcap"
        static_result = (statics_done or {}).get(static_path)
        if static_result is None or static_result.output != static_out:
            static_out.parent.mkdir(exist_ok=True)
            static_result = import_file(
                static_path,
                static_out,
                units=units,
                up_axis=up_axis,
                markers_as=markers_as,
                poses_as=poses_as,
                rate_hz=rate_hz,
                subject=subject,
                find_static_beside=False,
                participants=participants,
                participants_source=participants_source,
            )
            if statics_done is not None:
                statics_done[static_path] = static_result
        static_people, trial_people = _people(static_result.recording, roles), _people(recording, roles)
        if static_people != trial_people:
            recording.warnings.append(
                f"static trial {static_path} is of {sorted(static_people)}, the trial of {sorted(trial_people)}"
            )
    _participants_of(recording, roles, participants, participants_source)
    manifest = take_manifest(
        recording,
        take or path.stem,
        up_axis,
        roles,
        poses_as,
        static=f"{STATIC_FOLDER}/{static_path.stem}.mcap" if static_path else None,
        participants=participants,
    )
    manifest_from_dict(manifest, f"{path}: manifest")  # what ingest will read back
    if recording.warnings:  # kept in the log's recording metadata, so a truncated source stays visible later
        recording.metadata["import_warnings"] = "\n".join(recording.warnings)
    write_recording(recording, output, markers_as=markers_as, poses_as=poses_as, manifest=manifest)
    return ImportResult(recording, manifest, output, static_result)


def import_nexus_folder(folder: Path, output: Path, **options) -> tuple[list[ImportResult], list[Path]]:
    """Every Nexus CSV trial of ``folder`` into ``output/<stem>.mcap`` (see the module docstring); returns
    the results and the CSV files left out (not Nexus exports)."""
    trials, other = nexus_csvs(folder)
    trials = [t for t in trials if not t.stem.endswith(STATIC_SUFFIX)]
    if not trials:
        raise InputError(f"{folder}: no Vicon Nexus CSV trials in this folder")
    if output.exists() and not output.is_dir():
        raise InputError(f"{output}: not a folder (a folder of Nexus CSVs imports into a folder)")
    output.mkdir(parents=True, exist_ok=True)
    statics: dict[Path, ImportResult] = {}
    return [import_file(t, output / f"{t.stem}.mcap", statics_done=statics, **options) for t in trials], other


def import_lab(
    path: Path, output: Path, *, take: str | None = None, **options
) -> tuple[list[ImportResult], list[Path]]:
    """``path`` imported to ``output``: a folder of Nexus CSV trials into the folder ``output``
    (:func:`import_nexus_folder`), anything else into the MCAP ``output`` (:func:`import_file`); the results and
    the CSV files left out."""
    if is_trial_folder(path):
        if take:
            raise InputError("--take: a folder of trials names each take by its file")
        return import_nexus_folder(path, output, **options)
    return [import_file(path, output, take=take, **options)], []
