"""Peak memory of the processes of ingest, retarget, segment and learn, holding their largest table whole or by take.

Synthetic tables with the fixtures' contracts, of ``--takes`` takes (default 20) and of one take, the same rows
per take: ``markers`` (``--marker-rows`` per take, default 250,000: ~35 s of two people's 40 markers at
100 Hz) and ``features`` (``--demos`` per take × K + 1 = 301 samples, default 50), each as one file sorted by
take (the features in sample's row groups of 32 demos, the markers in pyarrow's default of 2^20 rows) and
as a dataset by take; the joints also as one file of a row group per take, as retarget writes them. Each read
runs in a fresh process, whose peak resident set (VmHWM) is printed over that of a process that only imports
the store and pandas, with the process's time at ``--takes`` takes:

* retarget's parent, before: the whole markers table read, and each take's rows cut from it for its task (what
  ``retarget_takes`` did); now: the table hashed and its takes listed (``record_table``, ``column_values``);
  and one task now, which reads its own take (``read_take``);
* segment's process, before: the whole joints table (``--frames`` per take and person, default 30,000: 5 min at
  100 Hz, two people); now: one take's joints after another (what ``segment`` reads; its outputs, a few rows a
  demo, are not counted); and one take's joints alone (``read_take``);
* retarget's parent publishing its joints (the joints table's takes standing for the tasks' results, read one
  after another), before: every take's joints collected, sorted and published as one table (``write_outputs``);
  by take, in row groups of 2^20 rows across takes (``publish_by_take``, session 21: up to a row group held);
  now, a row group per take (``publish_group_per_take``, ``Publication.parts`` with ``group_by``: a take held);
  the same with the takes read by a local pool of 2 processes (``parallel_map``), the parent's peak only;
* ingest, on ``--takes`` copies of one MCAP log of ``--marker-rows`` rows (two people's 40 markers at 100 Hz),
  before: every log's tables held, then published (``ingest``, ``write_outputs``); now: the stage, each log's
  rows written to an Arrow IPC scratch file as it is read, mapped back and published one log after another
  (``publish_takes``);
* learn's parent (matching), before: the whole features table read into Φ and the training rows taken from it;
  now: the reach ids listed and the normaliser's moments summed take by take (``training_moments``);
* learn with method pi_irl (its defaults: a quarter of the reaches held out), before: the whole Φ, split in
  memory, the fit and the likelihoods on ΔΦ in memory; now: the stage, its training and held-out ΔΦ written take
  by take to two files and memory-mapped (``heldout_differences``). Printed with the peak of the anonymous
  resident set (RssAnon, polled every millisecond), since the mapped files' pages are the page cache's and
  VmHWM counts them too.

The ratio "N takes / 1 take" says whether the peak grows with the study; "by take / whole" what the per-take
reads save.

    uv run python benchmarks/bench_memory_by_take.py [--takes 20] [--marker-rows 250000] [--demos 50] [--frames 30000]
        [--only PREFIX]
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

#: one case in a fresh process: VmHWM, which exec resets (ru_maxrss would carry this process's peak over)
_CASE = """
import re, sys
import numpy as np
import pandas as pd
import pyarrow as pa
from pipeline.io import store
case, path = sys.argv[1:3]
if case == "retarget_whole":  # the parent before: every take's markers, and each task's rows cut from them
    markers = store.read_table(path, contract="markers").to_pandas()
    tasks = [markers[markers["take"] == take] for take in sorted(set(markers["take"]))]
elif case == "retarget_parent":  # the parent now: the hash for the provenance and the take list
    store.record_table(path)
    tasks = store.column_values(path)
elif case == "retarget_task":  # one task now: its own take
    tasks = store.read_take(path, store.column_values(path)[0], contract="markers").to_pandas()
elif case == "segment_whole":  # segment before: every take's joints
    joints = store.read_table(path).to_pandas()
elif case == "segment_by_take":  # segment now: one take's joints after another (its outputs are a few rows a demo)
    for take in store.column_values(path):
        joints = store.read_take(path, take).to_pandas()
        del joints
elif case == "segment_one_take":  # a reader of one take (the middle one) of the joints
    takes = store.column_values(path)
    joints = store.read_take(path, takes[len(takes) // 2], contract="joints").to_pandas()
elif case == "publish_whole":  # retarget's parent before: every take's joints collected, sorted, then published
    joints = [store.read_take(path, take).to_pandas() for take in store.column_values(path)]
    joints = pd.concat(joints, ignore_index=True).sort_values(["take", "subject", "frame"], ignore_index=True)
    store.publish(sys.argv[3], {"joints": joints}, params={}, inputs=[])
elif case == "publish_by_take":  # retarget's parent, session 21: each take's joints written as it arrives
    with store.publishing(sys.argv[3], {}, []) as pub:
        with pub.parts("joints", store.table_schema(path).empty_table()) as add:
            for take in store.column_values(path):
                add(store.read_take(path, take).to_pandas())
elif case == "publish_group_per_take":  # retarget's parent now: the same, a row group per take
    with store.publishing(sys.argv[3], {}, []) as pub:
        with pub.parts("joints", store.table_schema(path).empty_table(), group_by="take") as add:
            for take in store.column_values(path):
                add(store.read_take(path, take).to_pandas())
elif case in ("publish_pool_whole", "publish_pool_by_take"):  # the same, the takes from a pool of 2 processes
    from pipeline.parallel import Executor, parallel_map
    takes = [(take,) for take in store.column_values(path)]
    results = parallel_map(store.read_take, takes, Executor(workers=2), shared=(path,))
    if case == "publish_pool_whole":
        joints = pa.concat_tables(list(results)).to_pandas()
        store.publish(sys.argv[3], {"joints": joints}, params={}, inputs=[])
    else:
        with store.publishing(sys.argv[3], {}, []) as pub:
            with pub.parts("joints", store.table_schema(path).empty_table(), group_by="take") as add:
                for rows in results:
                    add(rows)
elif case in ("ingest_whole", "ingest_by_log"):  # before: every log held; now: on disk
    from pathlib import Path
    from pipeline.cli import main
    from pipeline.io.manifest import load_manifest
    from pipeline.io.log_ingest import ingest
    from pipeline.stages.ingest import write_outputs
    logs = sorted(str(p) for p in Path(path).glob("*.mcap"))
    manifest = str(Path(path) / "take.yaml")
    if case == "ingest_whole":
        result = ingest(logs, load_manifest(manifest))
        params = {"manifest": load_manifest(manifest).raw, "manifests": result.manifests}
        write_outputs(result, Path(sys.argv[3]), params=params, inputs=[*logs, manifest])
    else:
        assert main(["ingest", *logs, "--manifest", manifest, "-o", sys.argv[3], "--quiet"]) == 0
elif case == "learn_whole":  # learn before: the whole Φ, then its training rows
    from pipeline.ioc.sampling import features_array
    _, reach, phi = features_array(store.read_table(path, contract="features").to_pandas(), path)
    train = phi[~np.isin(reach, [-1])]  # nothing held out
elif case == "learn_by_take":  # learn now: the reach ids, then the moments take by take
    from pathlib import Path
    from pipeline.stages.learn import training_moments
    reaches = np.asarray(store.column_values(path, "reach_id"), dtype=np.int64)
    moments = training_moments(Path(path), np.array([-1]))
elif case == "pi_irl_whole":  # learn's pi_irl before: the whole Φ, split in memory, fitted on ΔΦ in memory
    from pipeline.ioc import feature_differences, negative_log_likelihood, pi_irl
    from pipeline.ioc.sampling import features_array
    from pipeline.stages.learn import DEFAULTS, split_reaches
    _, reach, phi = features_array(store.read_table(path, contract="features").to_pandas(), path)
    test = np.isin(reach, split_reaches(reach, DEFAULTS["holdout"], DEFAULTS["seed"]))
    result = pi_irl(phi[~test], lam=DEFAULTS["lam"], max_iter=DEFAULTS["max_iter"])
    w = result.temperature * result.weights_original
    nll = negative_log_likelihood(w, feature_differences(phi[test])), negative_log_likelihood(w, feature_differences(phi[~test]))
elif case == "pi_irl_by_take":  # learn's pi_irl now: the stage, ΔΦ written take by take and memory-mapped
    from pathlib import Path
    from pipeline.stages.learn import DEFAULTS, learn
    learn(Path(path), Path(sys.argv[3]), {**DEFAULTS, "method": "pi_irl"})
print(int(re.search(r"VmHWM:\\s+(\\d+) kB", open("/proc/self/status").read()).group(1)) / 1024)
"""


def _peak(case: str, path: Path | str) -> float:
    return _timed_peak(case, path)[0]


def _timed_peak(case: str, path: Path | str) -> tuple[float, float]:
    """VmHWM of the case's process, and its time."""
    out_dir = Path(path).parent / f"out_{case}"  # where a publishing case writes
    run = [sys.executable, "-c", _CASE, case, str(path), str(out_dir)]
    t0 = time.perf_counter()
    out = subprocess.run(run, capture_output=True, text=True, check=True)
    return float(out.stdout.split()[-1]), time.perf_counter() - t0


def _peaks(case: str, path: Path | str) -> tuple[float, float, float]:
    """VmHWM and the peak of RssAnon, polled every millisecond from here: a memory-mapped file's pages are in
    the resident set (RssFile) as they are read, but they are the page cache's, which the kernel drops under
    pressure and rereads; the process's own memory is its anonymous pages (RssAnon). And the process's time."""
    out_dir = Path(path).parent / f"out_{case}"
    t0 = time.perf_counter()
    child = subprocess.Popen(
        [sys.executable, "-c", _CASE, case, str(path), str(out_dir)], stdout=subprocess.PIPE, text=True
    )
    anon = 0
    while child.poll() is None:
        try:
            status = Path(f"/proc/{child.pid}/status").read_text()
        except OSError:  # ended between poll and read
            break
        anon = max(anon, int(status.split("RssAnon:")[1].split()[0]) if "RssAnon:" in status else 0)
        time.sleep(0.001)
    out, _ = child.communicate()
    if child.returncode:
        raise subprocess.CalledProcessError(child.returncode, case)
    return float(out.split()[-1]), anon / 1024, time.perf_counter() - t0


def _markers(takes: int, rows: int, rng: np.random.Generator) -> pd.DataFrame:
    names = [f"M{i:02d}" for i in range(40)]
    per_frame = 2 * len(names)
    frames = rows // per_frame
    frame = np.repeat(np.arange(frames, dtype=np.int64), per_frame)
    one = pd.DataFrame(
        {
            "time_ns": frame * 10_000_000,
            "frame": frame,
            "subject": np.tile(np.repeat(["alice", "bob"], len(names)), frames),
            "marker": np.tile(names * 2, frames),
        }
    )
    parts = []
    for t in range(takes):
        part = one.copy()
        part.insert(0, "take", f"take{t:03d}")
        for axis in "xyz":
            part[axis] = rng.standard_normal(len(part))
        part["occluded"] = False
        parts.append(part)
    return pd.concat(parts, ignore_index=True)


def _log(path: Path, rows: int) -> None:
    """An MCAP log of two people's 40 markers at 100 Hz, ``rows`` marker rows, 5 % occluded."""
    from pipeline.io.lab_recording import MarkerStream, Recording
    from pipeline.io.mcap_writer import write_recording

    rng = np.random.default_rng(0)
    frames = rows // 80
    t = np.arange(frames, dtype=np.int64) * 10_000_000
    streams = []
    for k, who in enumerate(("alice", "bob")):
        xyz = rng.normal(scale=0.3, size=(frames, 40, 3)) + [k, 0.0, 1.0]
        xyz[rng.random((frames, 40)) < 0.05] = np.nan
        streams.append(MarkerStream(who, [f"M{i:02d}" for i in range(40)], t, xyz))
    write_recording(Recording("bench", markers=streams), path, start_ns=1_700_000_000 * 10**9)


def _joints(takes: int, frames: int, rng: np.random.Generator) -> pd.DataFrame:
    from pipeline.io.store import load_contract

    n = 2 * frames
    parts = []
    for t in range(takes):
        part = {"take": f"take{t:03d}", "time_ns": np.tile(np.arange(frames, dtype=np.int64) * 10_000_000, 2)}
        part |= {"frame": np.tile(np.arange(frames, dtype=np.int64), 2), "subject": np.repeat(["alice", "bob"], frames)}
        for field in load_contract("joints")["fields"]:
            if field["name"] not in part:
                part[field["name"]] = np.ones(n, bool) if field["type"] == "bool" else rng.standard_normal(n)
        parts.append(pd.DataFrame(part))
    return pd.concat(parts, ignore_index=True)


def _features(takes: int, demos: int, k: int, rng: np.random.Generator):
    import pyarrow as pa

    from pipeline.features import FEATURE_NAMES
    from pipeline.stages.sample import _features_batch

    batches = []
    for t in range(takes):
        ids = np.arange(t * demos, (t + 1) * demos)
        phi = rng.standard_normal((demos, k + 1, len(FEATURE_NAMES)))
        batches.append(_features_batch(ids, ids // 5, np.full(demos, f"take{t:03d}"), phi))
    return pa.Table.from_batches(batches)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--takes", type=int, default=20)
    parser.add_argument("--marker-rows", type=int, default=250_000)
    parser.add_argument("--demos", type=int, default=50)
    parser.add_argument("--frames", type=int, default=30_000)
    parser.add_argument("--only", default="", metavar="PREFIX", help="only the cases named so (e.g. publish)")
    args = parser.parse_args(argv)

    import pyarrow.parquet as pq

    from pipeline.io import store

    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        paths = {}
        for n in (1, args.takes):
            for name, table in (
                ("markers", _markers(n, args.marker_rows, rng)),
                ("joints", _joints(n, args.frames, rng)),
                ("features", _features(n, args.demos, 300, rng)),
            ):
                file = store.write_table(table, tmp / f"{n}" / f"{name}.parquet", contract=name, params={}, inputs=[])
                if name == "features":  # as sample writes it: a row group per task of 32 demos
                    pq.write_table(pq.read_table(file), file, row_group_size=32 * 301)
                dataset = tmp / f"{n}" / "by_take" / f"{name}.parquet"
                store.write_dataset(table, dataset, contract=name, params={}, inputs=[])
                paths[name, n, "file"], paths[name, n, "dataset"] = file, dataset
                if name == "joints":  # as retarget writes them now: a row group per take
                    grouped = tmp / f"{n}" / "grouped" / f"{name}.parquet"
                    store.write_table(table, grouped, contract=name, params={}, inputs=[], group_by="take")
                    paths[name, n, "grouped"] = grouped
                del table
            if not args.only or "ingest".startswith(args.only):  # the same log as each take
                logs = tmp / f"{n}" / "logs"
                logs.mkdir()
                if n == 1:
                    _log(logs / "take000.mcap", args.marker_rows)
                else:
                    for t in range(n):
                        shutil.copy(tmp / "1" / "logs" / "take000.mcap", logs / f"take{t:03d}.mcap")
                (logs / "take.yaml").write_text(
                    "subjects:\n  - {name: alice, role: object}\n  - {name: bob, role: object}\n"
                )
                paths["logs", n, "file"] = logs
        base = _peak("none", tmp)
        size = {
            k: sum(f.stat().st_size for f in Path(p).rglob("*") if f.is_file())
            if Path(p).is_dir()
            else p.stat().st_size
            for k, p in paths.items()
        }
        print(
            f"peak resident set over a process that only imports the store and pandas ({base:.0f} MB); "
            f"{args.takes} takes of {args.marker_rows:,} marker rows and {args.demos} demos × 301 samples each"
        )
        if not args.only or any(c.startswith(args.only) for c in ("pi_irl_whole", "pi_irl_by_take")):
            _print_pi_irl(paths, size, args.takes)
        for name, cases in (
            ("markers", ("retarget_whole", "retarget_parent", "retarget_task")),
            ("joints", ("segment_whole", "segment_by_take", "segment_one_take")),
            ("joints", ("publish_whole", "publish_by_take", "publish_group_per_take")),
            ("joints", ("publish_pool_whole", "publish_pool_by_take")),
            ("features", ("learn_whole", "learn_by_take")),
            ("logs", ("ingest_whole", "ingest_by_log")),
        ):
            if args.only and not any(c.startswith(args.only) for c in cases):
                continue
            for layout in ("file", "grouped", "dataset"):
                if (name, args.takes, layout) not in paths or (layout == "grouped" and cases[0] != "segment_whole"):
                    continue
                big = size[name, args.takes, layout] / 2**20
                what = f"{name}, an MCAP log a take" if name == "logs" else f"{name} as one {layout}"
                if layout == "grouped":
                    what = f"{name} as one file, a row group per take"
                print(f"\n{what} ({big:.0f} MB on disk for {args.takes} takes)")
                peaks = {(c, n): _timed_peak(c, paths[name, n, layout]) for c in cases for n in (1, args.takes)}
                whole = peaks[cases[0], args.takes][0] - base
                for case in cases:
                    one, (many, seconds) = peaks[case, 1][0] - base, peaks[case, args.takes]
                    many -= base
                    print(
                        f"  {case:22s} 1 take {one:7.0f} MB   {args.takes} takes {many:7.0f} MB"
                        f"   -> {args.takes} / 1: {many / max(one, 1):5.2f}×   vs whole read: {many / whole:5.3f}×"
                        f"   ({args.takes} takes: {seconds:.1f} s)"
                    )


def _print_pi_irl(paths: dict, size: dict, takes: int) -> None:
    """learn's pi_irl, before and now: the peak resident set and the peak of the anonymous part of it."""
    base = _peaks("none", next(iter(paths.values())))
    print(
        f"\nlearn, method pi_irl (learn's defaults: a quarter of the reaches held out); over the import-only "
        f"process's VmHWM {base[0]:.0f} MB / RssAnon {base[1]:.0f} MB"
    )
    for layout in ("file", "dataset"):
        big = size["features", takes, layout] / 2**20
        print(f"features as one {layout} ({big:.0f} MB on disk for {takes} takes)")
        peaks = {
            (c, n): np.subtract(_peaks(c, paths["features", n, layout]), base)
            for c in ("pi_irl_whole", "pi_irl_by_take")
            for n in (1, takes)
        }
        for case in ("pi_irl_whole", "pi_irl_by_take"):
            (hwm1, anon1, _), (hwm, anon, seconds) = peaks[case, 1], peaks[case, takes]
            whole = peaks["pi_irl_whole", takes][1]
            print(
                f"  {case:16s} VmHWM 1 take {hwm1:6.0f} MB, {takes} takes {hwm:6.0f} MB;   RssAnon 1 take {anon1:6.0f} MB,"
                f" {takes} takes {anon:6.0f} MB -> {takes} / 1: {anon / max(anon1, 1):5.2f}×   vs whole: {anon / whole:5.3f}×;"
                f"   {takes} takes: {seconds:.1f} s over the import-only process"
            )


if __name__ == "__main__":
    main()
