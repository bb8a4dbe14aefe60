#!/usr/bin/env python3
"""Compare two `lvfmu case-study` output directories: report.json equal apart from timings
(keys ending in `_s` that measure wall time, and `fmu_dir`), and every CSV byte for byte.

    python3 tests/scripts/compare_case_study.py OLD_DIR NEW_DIR

Exit status 0 when they agree; otherwise the differing paths are printed and the status is 1.
"""
import json
import pathlib
import sys

# Wall-clock measurements and the machine-specific FMU directory: expected to differ.
TIMING_KEYS = {"wall_s", "build_s", "fmu_calls_s", "fmu_runs_s", "reference_runs_s", "simulate_wall_s", "fmu_dir"}


def diff(a, b, path, out):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k in TIMING_KEYS:
                continue
            if k not in a or k not in b:
                out.append(f"{path}.{k}: only in {'new' if k in b else 'old'}")
            else:
                diff(a[k], b[k], f"{path}.{k}", out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{path}: {len(a)} vs {len(b)} items")
        for i, (x, y) in enumerate(zip(a, b)):
            diff(x, y, f"{path}[{i}]", out)
    elif a != b:
        out.append(f"{path}: {a!r} vs {b!r}")


def main(old, new):
    old, new = pathlib.Path(old), pathlib.Path(new)
    out = []
    diff(json.loads((old / "report.json").read_text()), json.loads((new / "report.json").read_text()), "", out)
    old_csv = {p.name for p in (old / "csv").glob("*.csv")}
    new_csv = {p.name for p in (new / "csv").glob("*.csv")}
    for name in sorted(old_csv ^ new_csv):
        out.append(f"csv/{name}: only in {'new' if name in new_csv else 'old'}")
    for name in sorted(old_csv & new_csv):
        if (old / "csv" / name).read_bytes() != (new / "csv" / name).read_bytes():
            out.append(f"csv/{name}: contents differ")
    for line in out[:50]:
        print(line)
    n_keys = sum(1 for _ in iter_leaves(json.loads((old / "report.json").read_text())))
    print(f"compare_case_study: {len(out)} differences ({n_keys} report.json values, {len(old_csv)} CSVs compared)")
    return 1 if out else 0


def iter_leaves(x):
    if isinstance(x, dict):
        for k, v in x.items():
            if k not in TIMING_KEYS:
                yield from iter_leaves(v)
    elif isinstance(x, list):
        for v in x:
            yield from iter_leaves(v)
    else:
        yield x


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2]))
