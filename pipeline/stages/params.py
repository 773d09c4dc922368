"""Stage parameters: each stage reads its own section of ``params.yaml`` (learn and evaluate also the shared
``planner`` section), with ``--set key=value`` overrides of any key it reads.

Defaults are those of pipeline.io.params_spec; the file and the overrides only change them, and an unknown
key is an error that names it, so a typo never passes silently.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from pipeline.errors import InputError
from pipeline.io import yaml_safe
from pipeline.io.params_spec import SPECS, check_section, check_value, section_of, sections_of
from pipeline.io.params_spec import defaults as defaults_of


def add_params_arguments(
    parser: argparse.ArgumentParser, defaults: dict[str, Any] | None = None, stage: str | None = None
) -> None:
    """``--params`` and ``--set``; with ``defaults``, the help lists every parameter and its default (with
    ``stage``, under the section of params.yaml that holds it)."""
    if defaults:
        parser.formatter_class = argparse.RawDescriptionHelpFormatter
        lines = []
        for section in sections_of(stage) if stage else [None]:
            keys = [k for k in defaults if section is None or section_of(stage, k) == section]
            where = f"section {section!r} of --params" if section else "this stage's section of --params"
            lines += [f"parameters (--set KEY=VALUE, or {where}):", *(f"  {k} = {defaults[k]!r}" for k in keys)]
        parser.epilog = "\n".join(lines)
    parser.add_argument(
        "--params",
        type=Path,
        default=None,
        help="parameters file (YAML); the stage reads its own section (default: defaults)",
    )
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override one parameter this stage reads (repeatable), e.g. --set k=300",
    )


def read_section(path: Path | None, section: str) -> dict[str, Any]:
    if path is None:
        return {}
    data = yaml_safe.load(path, "parameters file") or {}
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected a mapping of stage sections")
    unknown = sorted(str(k) for k in set(data) - set(SPECS))
    if unknown:  # a misspelt section would otherwise be ignored, its stage run at the defaults
        raise InputError(f"{path}: unknown section(s) {', '.join(unknown)}; known: {', '.join(SPECS)}")
    value = data.get(section, {}) or {}
    if not isinstance(value, dict):
        raise InputError(f"{path}: section {section!r} must be a mapping")
    return value


#: the section every parallel stage reads before its own: where its tasks run (pipeline.parallel)
PARALLEL = "parallel"


def _parallel_section(path: Path | None, defaults: dict[str, Any]) -> dict[str, Any]:
    """The file's ``parallel`` section, for a stage that has its keys (``executor``, ``scheduler``,
    ``partitioned``)."""
    values = read_section(path, PARALLEL)
    known = defaults_of(PARALLEL)
    unknown = sorted(set(values) - set(known))
    if unknown:
        raise InputError(
            f"{path}: unknown parameter(s) {', '.join(unknown)} in section {PARALLEL!r}; known: {', '.join(known)}"
        )
    # every value is checked, also by a stage that runs no tasks (predict): a wrong one is named by any stage
    checked = {k: check_value(PARALLEL, k, v, str(path)) for k, v in values.items()}
    return {k: v for k, v in checked.items() if k in defaults}


def resolve(defaults: dict[str, Any], path: Path | None, stage: str, overrides: list[str]) -> dict[str, Any]:
    """Defaults, updated by the file's ``parallel`` section (the keys the stage has), then by the sections
    that ``stage`` reads, then by ``KEY=VALUE`` overrides (values parsed as YAML); one flat mapping."""
    params = dict(defaults)
    params.update(_parallel_section(path, defaults) if stage != PARALLEL else {})
    owner = {k: section_of(stage, k) for k in defaults}
    updates = [(str(path), s, read_section(path, s)) for s in sections_of(stage)]
    for source, section, values in [*updates, ("--set", stage, _unqualified(_parse_overrides(overrides), stage))]:
        known = {k for k, s in owner.items() if source == "--set" or s == section}
        unknown = sorted(set(values) - known)
        if unknown:
            raise InputError(
                f"{source}: unknown parameter(s) {', '.join(unknown)} for {'stage' if section == stage else 'section'} "
                f"{section!r}; known: {', '.join(sorted(known)) or 'none, it has no parameters'}"
            )
        params.update({k: check_value(owner[k], k, v, source) for k, v in values.items()})
    checked: dict[str, Any] = {}
    for section in sections_of(stage):
        checked |= check_section(section, {k: v for k, v in params.items() if owner[k] == section})
    return {k: checked[k] for k in params}


def _unqualified(values: dict[str, Any], stage: str) -> dict[str, Any]:
    """``--set learn.holdout=…`` to learn is ``holdout``, as ``mocap-ioc run`` and params.yaml spell it."""
    out = {}
    for key, value in values.items():
        section, dot, name = key.partition(".")
        out[name if dot and section in sections_of(stage) else key] = value
    return out


def _parse_overrides(items: list[str]) -> dict[str, Any]:
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise InputError(f"--set {item!r}: expected KEY=VALUE")
        out[key.strip()] = yaml_safe.loads(value, f"--set {item!r}")
    return out


def params_from_args(args: argparse.Namespace, defaults: dict[str, Any], section: str) -> dict[str, Any]:
    return resolve(defaults, args.params, section, args.overrides)
