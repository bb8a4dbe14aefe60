"""`lvfmu-dask --set I3 --samples N [--seed S] [--shards K] [--scheduler tcp://host:8786] --out DIR [-- lvfmu options]`."""

import argparse
import sys

from . import run


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="lvfmu-dask", description=__doc__)
    p.add_argument("--set", required=True, choices=["I1", "I2", "I3", "I4"])
    p.add_argument("--samples", type=int, required=True)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--shards", type=int, default=None, help="default: 4 per worker")
    p.add_argument("--scheduler", default=None, help="tcp://host:8786 (default: a LocalCluster)")
    p.add_argument("--workers", type=int, default=None, help="LocalCluster workers (default: every core)")
    p.add_argument("--lvfmu", default=None, help="the lvfmu binary (default: $LVFMU or PATH)")
    p.add_argument("--out", required=True)
    p.add_argument("extra", nargs="*", help="after --: options passed to every `lvfmu monte-carlo`")
    a = p.parse_args(argv)
    if a.samples < 1:
        p.error("--samples: expected at least 1")
    r = run(a.set, a.samples, a.out, seed=a.seed, shards=a.shards, scheduler=a.scheduler, extra=a.extra,
            lvfmu=a.lvfmu, n_workers=a.workers)
    s = r["summary"]
    print(f"{s['set']}: {s['converged']}/{s['samples']} converged, Wilson 95 % {s['wilson95']}, "
          f"{r['shards']} shards in {r['wall_s']:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
