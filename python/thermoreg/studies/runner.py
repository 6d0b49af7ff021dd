"""Running a study on Dask, with the results streamed to Parquet and resume.

The table is a folder ``OUT/runs/`` of Parquet part files, each written whole under a
temporary name and renamed (atomic on POSIX), so a study killed at any instant leaves only
complete parts. A part is written every ``flush_every`` seconds (or every 256 rows) while runs
finish. ``OUT/study.json`` records the spec's digest: a later call with the same spec reads
the parts, and submits only the runs that are not in them (resume); a different spec is
refused rather than mixed in. At the end the parts are merged, sorted by run id, into
``OUT/results.parquet``.
"""

from __future__ import annotations

import json
import os
import sys
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from .metrics import columns, run_one
from .spec import Spec, expand


@dataclass
class StudyResult:
    table: pd.DataFrame
    #: Runs executed by this call (the others were read back from an earlier, interrupted one).
    ran: int
    failed: int
    wall_time: float
    path: Path


def _schema(spec: Spec) -> pa.Schema:
    fields = [pa.field("run_id", pa.int64())]
    fields += [pa.field(p.name, pa.float64()) for p in spec.parameters]
    fields += [pa.field(c, pa.float64()) for c in columns(spec)]
    fields += [pa.field("status", pa.string()), pa.field("error", pa.string()),
               pa.field("wall_time", pa.float64())]
    return pa.schema(fields)


def read_parts(out: Path, spec: Spec) -> pd.DataFrame:
    """Every row written so far (the first copy of a run id, should a run be in two parts)."""
    parts = sorted((out / "runs").glob("part-*.parquet"))
    # The merged table of an earlier call counts too (the parts may have been deleted, or
    # not copied with it).
    if (out / "results.parquet").exists():
        parts.insert(0, out / "results.parquet")
    if not parts:
        return _schema(spec).empty_table().to_pandas()
    table = pd.concat([pq.read_table(p, schema=_schema(spec)).to_pandas() for p in parts],
                      ignore_index=True)
    return table.drop_duplicates("run_id", keep="first").sort_values("run_id").reset_index(drop=True)


class _PartWriter:
    def __init__(self, out: Path, spec: Spec, flush_every: float):
        self.dir = out / "runs"
        self.dir.mkdir(parents=True, exist_ok=True)
        self.schema = _schema(spec)
        self.rows: list = []
        self.flush_every = flush_every
        self.last = time.monotonic()

    def add(self, row: dict):
        self.rows.append(row)
        if len(self.rows) >= 256 or time.monotonic() - self.last >= self.flush_every:
            self.flush()

    def flush(self):
        self.last = time.monotonic()
        if not self.rows:
            return
        table = pa.Table.from_pylist(self.rows, schema=self.schema)
        name = f"part-{time.time_ns():020d}-{uuid.uuid4().hex[:8]}.parquet"
        tmp = self.dir / f".{name}.tmp"
        pq.write_table(table, tmp)
        os.replace(tmp, self.dir / name)
        self.rows = []


def _check_out(out: Path, spec: Spec):
    meta = out / "study.json"
    digest = spec.digest()
    if meta.exists():
        recorded = json.loads(meta.read_text())
        if recorded.get("digest") != digest:
            raise RuntimeError(
                f"{out} holds the table of another spec (digest {recorded.get('digest')}, "
                f"{recorded.get('spec')}); this spec is {digest}: use another --out or delete it")
    else:
        out.mkdir(parents=True, exist_ok=True)
        meta.write_text(json.dumps({"digest": digest, "spec": spec.file, "name": spec.name}, indent=1))


def _progress(total: int, initial: int, show: bool):
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="run", disable=not show, file=sys.stderr,
                dynamic_ncols=True, smoothing=0.1)


def run_study(
    spec: Spec,
    out,
    client=None,
    *,
    scheduler: Optional[str] = None,
    workers: Optional[int] = None,
    in_process: bool = False,
    progress: Optional[bool] = None,
    flush_every: float = 2.0,
    limit: Optional[int] = None,
) -> StudyResult:
    """Runs the missing runs of `spec` and writes the table under `out`.

    Where: `in_process=True` runs them one by one in this process (no Dask); `client` uses a
    given ``dask.distributed.Client``; `scheduler` ("tcp://HOST:PORT") connects to an existing
    cluster; otherwise a ``LocalCluster`` of `workers` worker processes (default: one per core)
    is started for the call. `limit` runs at most that many of the missing runs (to split a
    study into sessions). Returns the whole table, sorted by run id.
    """
    out = Path(out)
    _check_out(out, spec)
    runs = expand(spec)
    done = set(read_parts(out, spec)["run_id"].tolist())
    todo = [(i, v) for i, v in enumerate(runs) if i not in done]
    if limit is not None:
        todo = todo[:limit]
    show = sys.stderr.isatty() if progress is None else progress
    writer = _PartWriter(out, spec, flush_every)
    bar = _progress(len(runs), len(done), show)
    started = time.perf_counter()
    failed = 0

    def finished(row):
        nonlocal failed
        writer.add(row)
        failed += row["status"] != "ok"
        bar.update(1)
        bar.set_postfix(failed=failed, refresh=False)

    try:
        if todo and in_process:
            for i, values in todo:
                finished(run_one(spec, i, values))
        elif todo:
            _run_on_dask(spec, todo, finished, client, scheduler, workers)
    finally:
        writer.flush()
        bar.close()
    table = read_parts(out, spec)
    table.to_parquet(out / "results.parquet", index=False)
    return StudyResult(table=table, ran=len(todo), failed=failed,
                       wall_time=time.perf_counter() - started, path=out / "results.parquet")


def _run_on_dask(spec, todo, finished, client, scheduler, workers):
    from dask.distributed import Client, LocalCluster, as_completed

    owned = []
    try:
        if client is None:
            if scheduler:
                client = Client(scheduler)
            else:
                # Worker processes, one thread each: a run holds one core (the master
                # releases the GIL, but a process per core also isolates a crashing FMU).
                cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1,
                                       threads_per_worker=1, processes=True,
                                       dashboard_address=None)
                owned.append(cluster)
                client = Client(cluster)
            owned.insert(0, client)
        digest = spec.digest()
        # The spec (a few kB) travels with each task rather than scattered once: a task then
        # needs nothing but itself on whichever worker it lands, also after a worker is lost.
        futures = [
            client.submit(run_one, spec, i, values, key=f"run-{digest}-{i}", pure=False,
                          retries=2)
            for i, values in todo
        ]
        for future in as_completed(futures):
            finished(future.result())
            future.release()
    finally:
        for thing in owned:
            thing.close()
