"""python/lvfmu_dask: a Monte Carlo split into shards on a dask.distributed LocalCluster of 2
workers merges into the single-process run, sample for sample; a worker killed mid-shard loses
no sample (the shard is retried, the merge has each sample exactly once)."""

import csv
import json
import os
import signal
import subprocess
import threading
import time

import psutil
import pytest
from dask.distributed import Client, LocalCluster

import lvfmu_dask
from conftest import LVFMU

SET, SEED = "I3", 11


def rows(path):
    """runs.csv rows by index, without the wall time (the one column that is not a function of the seed)."""
    with open(path, newline="") as f:
        return {int(r["index"]): {k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(f)}


def summary(path):
    s = json.loads(path.read_text())
    s.pop("timing", None)
    return s


def single(tmp_path, samples):
    out = tmp_path / "single"
    subprocess.run([str(LVFMU), "monte-carlo", "--set", SET, "--samples", str(samples), "--seed", str(SEED),
                    "--no-plots", "--out", str(out)], check=True, capture_output=True)
    return out


@pytest.fixture(scope="module")
def cluster():
    if not LVFMU.exists():
        pytest.fail(f"{LVFMU} not built (cargo build --release -p lvfmu)")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        yield c


def test_merged_shards_equal_the_single_process_run(tmp_path, cluster):
    n = 24
    with Client(cluster) as client:
        r = lvfmu_dask.run(SET, n, tmp_path / "dask", seed=SEED, shards=5, client=client, lvfmu=str(LVFMU),
                           plots=False)
    ref = single(tmp_path, n)
    merged = rows(tmp_path / "dask" / "runs.csv")
    assert sorted(merged) == list(range(n))
    assert merged == rows(ref / "runs.csv")
    assert summary(tmp_path / "dask" / "summary.json") == summary(ref / "summary.json")
    assert r["summary"]["samples"] == n and r["shards"] == 5


def test_merge_refuses_a_missing_or_duplicated_sample():
    head = "index,id,x"
    with pytest.raises(lvfmu_dask.MergeError, match="twice"):
        lvfmu_dask.merge_rows([f"{head}\n0,a,1\n1,b,2\n", f"{head}\n1,b,2\n"], 2)
    with pytest.raises(lvfmu_dask.MergeError, match="missing"):
        lvfmu_dask.merge_rows([f"{head}\n0,a,1\n"], 2)
    assert lvfmu_dask.merge_rows([f"{head}\n1,b,2\n", f"{head}\n0,a,1\n"], 2) == f"{head}\n0,a,1\n1,b,2\n"


def test_a_worker_killed_mid_shard_loses_no_sample(tmp_path, cluster):
    # Enough samples that a shard outlives the killer's polling (I3 runs the fast w form: ~5 ms a sample).
    n, shards = 600, 2
    attempts = tmp_path / "attempts"
    attempts.mkdir()
    killed = {}

    def killer(client):
        # Wait until a shard's lvfmu runs under a worker and has written some rows, then kill
        # that worker process (and its lvfmu, as when a machine dies).
        pids = client.run(os.getpid)
        t0 = time.time()
        while time.time() - t0 < 120 and not killed:
            for addr, pid in pids.items():
                try:
                    kids = [p for p in psutil.Process(pid).children(recursive=True) if "lvfmu" in p.name()]
                except psutil.NoSuchProcess:
                    continue
                for k in kids:
                    try:
                        out = k.cmdline()[k.cmdline().index("--out") + 1]
                        with open(os.path.join(out, "runs.csv")) as f:
                            done = sum(1 for _ in f) - 1
                    except (OSError, ValueError, psutil.Error):
                        continue
                    if done >= 3:
                        killed.update(worker=addr, rows_lost=done)
                        for p in kids:
                            p.kill()
                        os.kill(pid, signal.SIGKILL)
                        return
            time.sleep(0.02)

    with Client(cluster) as client:
        t = threading.Thread(target=killer, args=(client,))
        t.start()
        lvfmu_dask.run(SET, n, tmp_path / "dask", seed=SEED, shards=shards, client=client, lvfmu=str(LVFMU),
                       attempt_dir=str(attempts), plots=False)
        t.join()
    assert killed, "no worker was killed mid-shard (the shards finished too fast?)"
    tries = sorted(p.name.split("-")[1] for p in attempts.iterdir())
    assert len(tries) > shards, f"no shard was retried: {tries}"
    merged = rows(tmp_path / "dask" / "runs.csv")
    assert sorted(merged) == list(range(n))  # each sample exactly once
    assert merged == rows(single(tmp_path, n) / "runs.csv")
