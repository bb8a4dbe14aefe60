"""Shards of `lvfmu monte-carlo` as dask.distributed tasks, merged into one runs.csv / summary.json.

run(...) is the API; `python -m lvfmu_dask` / `lvfmu-dask` the command line (see README.md).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import time
import uuid
from pathlib import Path
from typing import Optional, Sequence

__all__ = ["run", "run_shard", "merge_rows", "MergeError"]


class MergeError(RuntimeError):
    """The shards' rows do not cover the samples 0..N-1 exactly once."""


def _lvfmu_path(lvfmu: Optional[str]) -> str:
    exe = lvfmu or os.environ.get("LVFMU") or shutil.which("lvfmu")
    if not exe:
        raise FileNotFoundError("the lvfmu binary: pass lvfmu=PATH, set LVFMU, or put it on PATH")
    return exe


def run_shard(lvfmu: str, set_name: str, samples: int, seed: int, k: int, n_shards: int,
              extra: Sequence[str] = (), attempt_dir: Optional[str] = None) -> str:
    """Runs shard k/K on this machine; returns the text of its runs.csv (header included).

    The shard runs single-threaded (one task = one core) in a private temporary directory; a
    failing lvfmu raises (the task is retried). `attempt_dir`: if given, one empty file per
    attempt is created there (for tests that check a retry happened).
    """
    if attempt_dir:
        Path(attempt_dir, f"shard-{k}-{os.getpid()}-{uuid.uuid4().hex}").touch()
    with tempfile.TemporaryDirectory(prefix=f"lvfmu-shard-{k}-") as tmp:
        cmd = [lvfmu, "monte-carlo", "--set", set_name, "--samples", str(samples), "--seed", str(seed),
               "--shard", f"{k}/{n_shards}", "--threads", "1", "--no-plots", "--out", tmp, *extra]
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            raise RuntimeError(f"lvfmu shard {k}/{n_shards} failed ({p.returncode}): {p.stderr.strip()}")
        return Path(tmp, "runs.csv").read_text()


def merge_rows(texts: Sequence[str], samples: int) -> str:
    """The shards' runs.csv texts → one runs.csv, rows sorted by sample index.

    Raises MergeError unless the headers agree and every index 0..samples-1 appears exactly once.
    """
    header = None
    rows = {}
    for t in texts:
        lines = t.splitlines()
        if not lines:
            raise MergeError("a shard returned an empty runs.csv")
        if header is None:
            header = lines[0]
        elif lines[0] != header:
            raise MergeError(f"shard headers differ: {lines[0]!r} vs {header!r}")
        for line in lines[1:]:
            i = int(line.split(",", 1)[0])
            if i in rows:
                raise MergeError(f"sample {i} appears twice")
            rows[i] = line
    missing = sorted(set(range(samples)) - set(rows))
    if missing:
        raise MergeError(f"{len(missing)} samples missing, first {missing[:5]}")
    extra = sorted(set(rows) - set(range(samples)))
    if extra:
        raise MergeError(f"samples outside 0..{samples - 1}: {extra[:5]}")
    return "\n".join([header or "", *(rows[i] for i in range(samples))]) + "\n"


def run(set_name: str, samples: int, out: str | os.PathLike, seed: int = 1, shards: Optional[int] = None,
        scheduler: Optional[str] = None, extra: Sequence[str] = (), lvfmu: Optional[str] = None,
        n_workers: Optional[int] = None, retries: int = 3, attempt_dir: Optional[str] = None,
        client=None, plots: bool = True) -> dict:
    """Runs `lvfmu monte-carlo --set SET --samples N --seed S [extra]` as `shards` dask tasks.

    `scheduler`: a tcp://host:8786 address; None starts a LocalCluster (`n_workers`, one thread
    each); or pass an existing `client`. Writes OUT/runs.csv (merged, sorted) and, through
    `lvfmu monte-carlo --summarize-only`, OUT/summary.json and OUT/figures/; returns
    {"shards", "wall_s", "summary"}.
    """
    from dask.distributed import Client, LocalCluster, wait
    import json

    exe = _lvfmu_path(lvfmu)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    own = []
    if client is None:
        if scheduler:
            client = Client(scheduler)
        else:
            cluster = LocalCluster(n_workers=n_workers or os.cpu_count() or 1, threads_per_worker=1,
                                   processes=True, dashboard_address=None)
            own.append(cluster)
            client = Client(cluster)
        own.insert(0, client)
    n_shards = shards or max(1, len(client.scheduler_info().get("workers", {})) * 4)
    n_shards = min(n_shards, samples)
    t0 = time.perf_counter()
    try:
        futures = [client.submit(run_shard, exe, set_name, samples, seed, k, n_shards, list(extra), attempt_dir,
                                 key=f"lvfmu-shard-{set_name}-{seed}-{k}-of-{n_shards}-{uuid.uuid4().hex[:8]}",
                                 retries=retries, pure=False)
                   for k in range(n_shards)]
        wait(futures)
        texts = client.gather(futures)
    finally:
        for o in own:
            o.close()
    merged = merge_rows(texts, samples)
    (out / "runs.csv").write_text(merged)
    cmd = [exe, "monte-carlo", "--set", set_name, "--samples", str(samples), "--seed", str(seed),
           "--summarize-only", "--out", str(out), *extra]
    if not plots:
        cmd.append("--no-plots")
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    meta = {"shards": n_shards, "wall_s": wall, "samples_per_s": samples / wall if wall > 0 else None,
            "scheduler": scheduler or "LocalCluster"}
    (out / "dask.json").write_text(json.dumps(meta, indent=2) + "\n")
    meta["summary"] = json.loads((out / "summary.json").read_text())
    return meta
